"""docs/testing.md's coverage section from a coverage JSON report, so the figures are never typed by hand.

    PYTEST_ADDOPTS="--cov=fuzzy_mujoco --cov-branch --cov-report=json:cov.json" python -m pytest -q
    python scripts/coverage_table.py cov.json [--when "17 Dec 2026, 19:00 UTC"] [--note "1131 passed"]

Prints the total line and a three-column table of every module but the ``__init__.py`` files (Markdown).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path


def rows(report: dict) -> list[tuple[str, float]]:
    """(module path below the package, percent covered) of every non-``__init__`` file, sorted."""
    out = []
    for path, data in report["files"].items():
        rel = Path(path).as_posix().split("fuzzy_mujoco/", 1)[-1]
        if Path(rel).name != "__init__.py":
            out.append((rel, float(data["summary"]["percent_covered"])))
    return sorted(out)


def table(items: list[tuple[str, float]], columns: int = 3) -> list[str]:
    """The modules in ``columns`` column pairs, filled down each column first."""
    n = -(-len(items) // columns)
    lines = ["| " + " | ".join(["module", "cover"] * columns) + " |", "|" + " --- |" * (2 * columns)]
    for i in range(n):
        cells = []
        for c in range(columns):
            k = c * n + i
            cells += [f"`{items[k][0]}`", f"{items[k][1]:.1f}%"] if k < len(items) else ["", ""]
        lines.append("| " + " | ".join(cells) + " |")
    return lines


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("report", help="coverage JSON (--cov-report=json:FILE)")
    ap.add_argument("--when", default="", help="when it was measured, for the total line")
    ap.add_argument("--note", default="", help="the run's outcome, for the total line (e.g. '1131 passed')")
    args = ap.parse_args()
    report = json.loads(Path(args.report).read_text(encoding="utf-8"))
    t = report["totals"]
    head = (
        f"Total: {t['percent_covered']:.1f}% of {t['num_statements']} statements and {t['num_branches']} branches "
        f"({t['missing_lines']} statements missed, {t['num_partial_branches']} partial branches)"
    )
    extra = "; ".join(x for x in (args.when, args.note) if x)
    print(head + (f", measured {extra}" if extra else "") + ". The table leaves out the `__init__.py` files.")
    print()
    print("\n".join(table(rows(report))))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
