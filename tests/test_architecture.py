"""The layering stays untangled (issue 16 item 5): no import cycles among lapsim's modules at module level and
no use of another package's private names.  The analysis is ``tests/architecture.py`` (run it for the report,
with the function-local imports and the heuristic count of foreign private attributes)."""

from __future__ import annotations

import textwrap

import pytest
from architecture import analyse, cycles, package_of


@pytest.fixture(scope="module")
def lapsim_graph():
    return analyse()


def test_no_module_level_import_cycles(lapsim_graph):
    mod_edges, _local, _private = lapsim_graph
    assert cycles(mod_edges) == []


def test_no_private_names_of_another_package(lapsim_graph):
    _mod, _local, private = lapsim_graph
    cross = [f"{here}:{line}: {target}.{name}" for here, line, target, name in private
             if package_of(here) != package_of(target)]
    assert cross == []


def test_the_analysis_finds_a_cycle_and_a_private_import(tmp_path):
    """The checks above can fail: a made-up package with both faults."""
    files = {
        "lapsim/__init__.py": "",
        "lapsim/a/__init__.py": "",
        "lapsim/a/one.py": "from lapsim.b.two import helper\n\ndef f():\n    from lapsim.b import two\n",
        "lapsim/b/__init__.py": "",
        "lapsim/b/two.py": """
            import lapsim.a.one as one
            from lapsim.a.one import _hidden
            from typing import TYPE_CHECKING
            if TYPE_CHECKING:
                from lapsim.c import three
            def helper():
                return one._private_too
            """,
        "lapsim/c.py": "from lapsim.b import two\n",
    }
    for rel, text in files.items():
        path = tmp_path / rel
        path.parent.mkdir(parents=True, exist_ok=True)
        path.write_text(textwrap.dedent(text))
    mod_edges, local_edges, private = analyse(tmp_path)
    assert cycles(mod_edges) == [["lapsim.a.one", "lapsim.b.two"]]      # c -> two only: not in the cycle
    assert "lapsim.c" not in mod_edges["lapsim.b.two"]                  # (a TYPE_CHECKING import never runs)
    assert local_edges["lapsim.a.one"] == {"lapsim.b.two"}
    assert [(h, t, n) for h, _line, t, n in private] == [("lapsim.b.two", "lapsim.a.one", "_hidden"),
                                                         ("lapsim.b.two", "lapsim.a.one", "_private_too")]
    assert package_of("lapsim.b.two") != package_of("lapsim.a.one")
