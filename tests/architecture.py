"""Static measurements of lapsim's layering (run as a script for a report; tests/test_architecture.py enforces).

* **Import graph.**  Every ``import`` / ``from ... import`` of a lapsim module, resolved to the module file it
  executes (``from lapsim.a import b`` is an edge to ``lapsim.a.b`` when that is a module, else to ``lapsim.a``;
  ``cython.cimports.lapsim.x`` is ``lapsim.x``).  An import is *module-level* when it runs on import: anywhere
  outside a ``def`` / ``lambda`` (class bodies, ``if`` / ``try`` at module level included;
  ``if TYPE_CHECKING:`` blocks excluded, they never run).  Imports inside functions are *function-local*.  An
  edge from a module to one of its own parent packages is left out: Python runs the parents first anyway.
  Cycles are the strongly connected components of more than one module (Tarjan).
* **Private names.**  A name with one leading underscore (not a dunder) defined by another lapsim module and used
  here: ``from lapsim.x import _y`` (also cimports), or ``x._y`` where ``x`` is a lapsim module imported by this
  one.  *Cross-package* when the two modules are in different subpackages (``lapsim.tires`` vs
  ``lapsim.solvers``; top-level modules such as ``lapsim.jit`` are each their own package).

Usage: ``python tests/architecture.py [--local]`` (``--local``: count function-local imports in the cycles too).
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def modules(root: Path = ROOT) -> dict[str, Path]:
    """Dotted name -> source file of every lapsim module under ``root`` (``.py``; a ``.pxd`` goes with its
    ``.py``)."""
    out = {}
    for p in sorted((root / "lapsim").rglob("*.py")):
        rel = p.relative_to(root).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = p
    return out


def _is_package(name: str, mods: dict[str, Path]) -> bool:
    return mods[name].name == "__init__.py"


def _resolve_from(node: ast.ImportFrom, here: str, mods) -> str | None:
    """The absolute module a ``from X import ...`` names (None: not lapsim)."""
    if node.level:
        base = here.split(".") if _is_package(here, mods) else here.split(".")[:-1]
        base = base[: len(base) - (node.level - 1)]
        name = ".".join(base + ([node.module] if node.module else []))
    else:
        name = node.module or ""
    if name.startswith("cython.cimports."):
        name = name[len("cython.cimports."):]
    return name if (name == "lapsim" or name.startswith("lapsim.")) else None


def _is_type_checking(test: ast.expr) -> bool:
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _walk_imports(tree):
    """(import node, module_level) for every import in the tree."""
    out = []

    def visit(node, level):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.If) and _is_type_checking(child.test):
                for c in child.orelse:
                    visit_one(c, level)
                continue
            visit_one(child, level)

    def visit_one(child, level):
        if isinstance(child, (ast.Import, ast.ImportFrom)):
            out.append((child, level))
        inner = level and not isinstance(child, (ast.FunctionDef, ast.AsyncFunctionDef, ast.Lambda))
        visit(child, inner)

    visit(tree, True)
    return out


def package_of(name: str) -> str:
    """The subpackage a module belongs to (``lapsim.tires`` for ``lapsim.tires.mf52``)."""
    parts = name.split(".")
    return ".".join(parts[:2])


def analyse(root: Path = ROOT):
    """(edges_module_level, edges_local, private_uses) of the lapsim package under ``root``; edges: {module:
    {imported module}}, private_uses: sorted list of (module, line, target module, name)."""
    mods = modules(root)
    mod_edges: dict[str, set] = {m: set() for m in mods}
    local_edges: dict[str, set] = {m: set() for m in mods}
    private = []
    for here, path in mods.items():
        tree = ast.parse(path.read_text(), str(path))
        aliases = {}   # local name -> lapsim module it is bound to
        for node, top in _walk_imports(tree):
            edges = mod_edges if top else local_edges
            targets = []
            if isinstance(node, ast.Import):
                for a in node.names:
                    name = a.name
                    if name.startswith("cython.cimports."):
                        name = name[len("cython.cimports."):]
                    if name == "lapsim" or name.startswith("lapsim."):
                        if name in mods:
                            targets.append(name)
                            if a.asname:
                                aliases[a.asname] = name
            else:
                base = _resolve_from(node, here, mods)
                if base is None:
                    continue
                for a in node.names:
                    sub = f"{base}.{a.name}"
                    if sub in mods:
                        targets.append(sub)
                        aliases[a.asname or a.name] = sub
                    else:
                        if base in mods:
                            targets.append(base)
                        if _private(a.name) and base != here:
                            private.append((here, node.lineno, base, a.name))
            for t in targets:
                if t != here and not here.startswith(t + "."):
                    edges[here].add(t)
        for node in ast.walk(tree):
            if (isinstance(node, ast.Attribute) and _private(node.attr) and isinstance(node.value, ast.Name)
                    and node.value.id in aliases and aliases[node.value.id] != here):
                private.append((here, node.lineno, aliases[node.value.id], node.attr))
    return mod_edges, local_edges, sorted(set(private))


def foreign_attributes(root: Path = ROOT):
    """Heuristic count of private attributes of *objects* made elsewhere: ``x._y`` with ``x`` not ``self`` /
    ``cls`` / a module, where this module neither defines ``_y`` (``def _y``, ``_y = ...``, ``self._y = ...``,
    a class attribute) nor names it in its own methods' ``self._y``.  Returns a list of (module, line, expr,
    defining modules): the modules that do define ``_y`` (the use is cross-package when none is in this
    module's package)."""
    out = []
    owners: dict[str, set] = {}
    trees = {here: ast.parse(path.read_text(), str(path)) for here, path in modules(root).items()}
    for here, tree in trees.items():
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef)) and _private(node.name):
                owners.setdefault(node.name, set()).add(here)
            elif (isinstance(node, ast.Attribute) and isinstance(node.ctx, ast.Store) and _private(node.attr)):
                owners.setdefault(node.attr, set()).add(here)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store) and _private(node.id):
                owners.setdefault(node.id, set()).add(here)
    for here, tree in trees.items():
        own = set()
        for node in ast.walk(tree):
            if isinstance(node, (ast.FunctionDef, ast.AsyncFunctionDef, ast.ClassDef)):
                own.add(node.name)
            elif isinstance(node, ast.Name) and isinstance(node.ctx, ast.Store):
                own.add(node.id)
            elif (isinstance(node, ast.Attribute) and isinstance(node.value, ast.Name)
                  and node.value.id in ("self", "cls")):
                own.add(node.attr)
            elif isinstance(node, ast.alias):
                own.add(node.asname or node.name.split(".")[-1])
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and _private(node.attr) and node.attr not in own:
                base = node.value
                if isinstance(base, ast.Name) and base.id in ("self", "cls", "np", "sys", "os", "cython"):
                    continue
                out.append((here, node.lineno, ast.unparse(node), sorted(owners.get(node.attr, ()))))
    return out


def _private(name: str) -> bool:
    return name.startswith("_") and not name.startswith("__")


def cycles(edges: dict[str, set]) -> list[list[str]]:
    """Strongly connected components with more than one module (Tarjan, iterative), each sorted."""
    index, low, on, stack, out = {}, {}, set(), [], []
    counter = [0]
    for root in sorted(edges):
        if root in index:
            continue
        work = [(root, iter(sorted(edges[root])))]
        index[root] = low[root] = counter[0]
        counter[0] += 1
        stack.append(root)
        on.add(root)
        while work:
            v, it = work[-1]
            for w in it:
                if w not in edges:
                    continue
                if w not in index:
                    index[w] = low[w] = counter[0]
                    counter[0] += 1
                    stack.append(w)
                    on.add(w)
                    work.append((w, iter(sorted(edges[w]))))
                    break
                if w in on:
                    low[v] = min(low[v], index[w])
            else:
                work.pop()
                if work:
                    low[work[-1][0]] = min(low[work[-1][0]], low[v])
                if low[v] == index[v]:
                    comp = []
                    while True:
                        w = stack.pop()
                        on.discard(w)
                        comp.append(w)
                        if w == v:
                            break
                    if len(comp) > 1:
                        out.append(sorted(comp))
    return sorted(out)


def main(argv) -> int:
    mod_edges, local_edges, private = analyse()
    both = {m: mod_edges[m] | local_edges[m] for m in mod_edges}
    cyc = cycles(mod_edges)
    print(f"import cycles, module-level imports: {len(cyc)}")
    for c in cyc:
        print("  " + " <-> ".join(c))
    cyc_all = cycles(both)
    print(f"import cycles, module-level + function-local imports: {len(cyc_all)}")
    if "--local" in argv:
        for c in cyc_all:
            print("  " + " <-> ".join(c))
    cross = [p for p in private if package_of(p[0]) != package_of(p[2])]
    print(f"uses of another module's private names: {len(private)} ({len(cross)} across packages)")
    for here, line, target, name in private:
        mark = "X" if package_of(here) != package_of(target) else " "
        print(f"  {mark} {here}:{line}: {target}.{name}")
    attrs = foreign_attributes()
    cross_a = [a for a in attrs if a[3] and all(package_of(m) != package_of(a[0]) for m in a[3])]
    print(f"private attributes of objects made by another module (heuristic): {len(attrs)} "
          f"({len(cross_a)} defined only in other packages)")
    for here, line, expr, where in attrs:
        mark = "X" if (here, line, expr, where) in cross_a else " "
        print(f"  {mark} {here}:{line}: {expr}  (defined in {', '.join(where) or '?'})")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
