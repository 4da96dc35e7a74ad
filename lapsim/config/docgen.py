"""Generate the key reference of ``docs/car-file.md`` from the schema.

``python -m lapsim.config.docgen`` rewrites the text between the markers ``<!-- keys:begin -->`` and
``<!-- keys:end -->``; a test fails when the file is out of date, so every key is documented.
"""

from __future__ import annotations

from pathlib import Path

from lapsim.docmarkers import regenerate, replace_between

from lapsim.config.schema import REQUIRED, SCHEMA, tables

BEGIN, END = "<!-- keys:begin -->", "<!-- keys:end -->"
DOC = Path(__file__).resolve().parents[2] / "docs" / "car-file.md"


def _default(key) -> str:
    if key.default is REQUIRED:
        return "**required**"
    if key.default is None:
        return "absent"
    if isinstance(key.default, bool):
        return "true" if key.default else "false"
    if isinstance(key.default, str):
        return f'"{key.default}"' if key.default else '""'
    if isinstance(key.default, float):
        return f"{key.default:g}"
    return str(key.default)


def reference() -> str:
    """Markdown tables of every key, one table per car-file table."""
    lines = []
    for table, keys in tables(SCHEMA).items():
        if (table.startswith("tires.") and table != "tires") or not keys or table == "suspension.rear.hardpoints":
            continue
        lines.append(f"### `[{table}]`" if table else "### top level")
        if table == "suspension.front.hardpoints":
            lines.append("")
            lines.append("Optional (both axles' tables are). `[suspension.rear.hardpoints]` takes the same keys for "
                         "the rear axle. Given, `lapsim kinematics` solves the corner (docs/kinematics.md), and the "
                         "roll centre, roll camber and motion ratios it derives replace `roll_center_<axle>`, "
                         "`roll_camber_<axle>`, `motion_ratio_<axle>` and (with the drop-link points) "
                         "`arb_motion_ratio_<axle>` in every solver; typing one of those beside the table is refused "
                         "(exit 2). Every point is required except `arb_bellcrank`/`arb_arm`.")
        if table == "tires":
            lines.append("")
            lines.append("`[tires.front]` and `[tires.rear]` take any of these keys and override `[tires]` "
                         "for that axle.")
        lines.append("")
        lines.append("| key | unit | default | allowed | meaning |")
        lines.append("|---|---|---|---|---|")
        for name, key in keys.items():
            doc = key.doc.replace("|", "\\|")
            rng = key.range_text().replace("|", "\\|")
            lines.append(f"| `{name}` | {key.unit or '-'} | {_default(key)} | {rng} | {doc} |")
        lines.append("")
    return "\n".join(lines)


def render(text: str) -> str:
    return replace_between(text, BEGIN, END, reference() + "\n")


def main() -> int:
    return regenerate(DOC, render)


if __name__ == "__main__":
    raise SystemExit(main())
