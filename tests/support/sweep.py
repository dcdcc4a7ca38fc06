"""What the sweep tests share: a sweep folder's table read back, and the same without its wall times."""

from __future__ import annotations

import csv
from pathlib import Path


def rows(folder: Path) -> list[dict[str, str]]:
    """results.csv of a sweep folder, one dict per row."""
    with open(Path(folder) / "results.csv", newline="") as f:
        return list(csv.DictReader(f))


def rows_without_wall_time(folder: Path) -> list[dict[str, str]]:
    """The table without the wall-time column: what must not depend on how the sweep ran."""
    out = rows(folder)
    for r in out:
        r.pop("wall_time_s")
    return out
