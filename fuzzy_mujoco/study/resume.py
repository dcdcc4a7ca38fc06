"""``--resume`` reads ``results.csv`` as untrusted input: which of its rows a sweep may keep.

A row is kept only if every check passes; any other row's run is run again. The checks:

- **The header**: valid UTF-8 CSV of at most :data:`MAX_LINE` bytes, no
  column twice, ``run`` first, every swept key and ``status``, ``t_end``, ``wall_time_s``, ``message``
  present, and every other column a metric a run of this sweep writes (the probe run's columns, or one
  of :data:`~fuzzy_mujoco.study.worker.METRIC_ORDER`). A header that fails makes every row untrusted.
- **Each line**: valid UTF-8, at most ``MAX_LINE`` bytes (the whole of a longer line is skipped), one CSV
  record with one cell per column, each cell at most :data:`MAX_CELL` characters. The file holds at most
  ``2 × runs + 16`` lines.
- **Each row**: ``run`` a plain integer of the plan (0 ≤ run < runs), no other row of the same run, a
  final status (completed, diverged, failed), every swept cell equal to what the plan gives that run
  (as :func:`~fuzzy_mujoco.study.worker.cell` writes it), ``t_end`` and ``wall_time_s`` finite numbers (a
  crash row's wall time is empty). Metric cells are only bounded: a metric may be text (``G_definite``).

A last line without its newline is a row torn by a kill mid-write: it is dropped without a word (that is
how a killed sweep leaves its file). Any other failure is reported: the driver keeps the file as it was
beside the new one (``results.csv.damaged``) with a one-line notice.
"""

from __future__ import annotations

import csv
import math
from pathlib import Path
from typing import Any

from fuzzy_mujoco.study.worker import FINISHED, LEAD, METRIC_ORDER, TRAIL, cell

MAX_CELL = 100_000  # characters of one CSV cell read back (csv's own limit is 131072)
MAX_LINE = 1_000_000  # bytes of one line of results.csv read back; a longer one is damage


def _record(raw: bytes, what: str, width: int | None) -> tuple[list[str] | None, str | None]:
    """One CSV record from one line of bytes, or (None, the reason)."""

    if len(raw) > MAX_LINE:
        return None, f"{what} is longer than {MAX_LINE} bytes"
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError:
        return None, f"{what} is not UTF-8"
    try:
        records = list(csv.reader([text.rstrip("\r\n")]))
    except csv.Error as exc:
        if "field limit" in str(exc):  # csv's own limit (131072) is above MAX_CELL
            return None, f"{what} has a cell longer than {MAX_CELL} characters"
        return None, f"{what} is not a CSV record ({exc})"
    if len(records) != 1:
        return None, f"{what} is not one CSV record"
    cells = records[0]
    if width is not None and len(cells) != width:
        return None, f"{what} has {len(cells)} cells, the header {width}"
    if any(len(c) > MAX_CELL for c in cells):
        return None, f"{what} has a cell longer than {MAX_CELL} characters"
    return cells, None


def _metric_ok(column: str, known: set[str]) -> bool:
    if column in known:
        return True
    name, _, idx = column.rpartition(".")
    return (name in METRIC_ORDER and idx.isdigit()) or column in METRIC_ORDER


def check_header(header: list[str], swept: list[str], known: set[str]) -> str | None:
    """None if ``header`` is one this sweep writes, else the reason."""
    if len(set(header)) != len(header):
        return "the header names a column twice"
    if not header or header[0] != "run":
        return "the header does not start with 'run'"
    missing = [c for c in (*swept, *LEAD, *TRAIL) if c not in header]
    if missing:
        return f"the header lacks the column {missing[0]!r}"
    foreign = [c for c in header if c not in ("run", *swept, *LEAD, *TRAIL) and not _metric_ok(c, known)]
    if foreign:
        return f"the header has a column no run of this sweep writes: {foreign[0][:80]!r}"
    return None


def _wall_time(text: str) -> bool:
    """A wall time cell: a finite number of seconds, or empty (a crash row has none)."""
    if text == "":
        return True
    try:
        return math.isfinite(float(text))
    except ValueError:
        return False


def check_row(row: dict[str, str], plan: Any, swept: list[str]) -> str | None:
    """None if ``row`` may be kept for its run, else the reason."""
    run_text = row["run"]
    if not run_text.isdigit() or str(int(run_text)) != run_text:
        return f"run {run_text[:20]!r} is not a run number"
    run = int(run_text)
    if run >= len(plan):
        return f"run {run} is not in this {len(plan)}-run sweep"
    if row["status"] not in FINISHED:
        return f"run {run}: status {row['status'][:20]!r} is not one of {', '.join(FINISHED)}"
    values = plan.values(run)
    for key in swept:
        if row[key] != cell(values[key]):
            return f"run {run}: {key} = {row[key][:40]!r}, but the sweep gives it {cell(values[key])[:40]!r}"
    try:
        if not math.isfinite(float(row["t_end"])):
            raise ValueError
    except ValueError:
        return f"run {run}: t_end {row['t_end'][:20]!r} is not a number"
    if not _wall_time(row["wall_time_s"]):
        return f"run {run}: wall_time_s {row['wall_time_s'][:20]!r} is not a number"
    return None


def check_table(
    path: Path, plan: Any, swept: list[str], known: set[str]
) -> tuple[list[str], list[dict[str, str]], list[str]]:
    """(header, the rows that may be kept, the problems found) of the ``results.csv`` at ``path``.

    A missing file is ``([], [], [])``. Rows of a run that appears twice are all dropped (the driver
    never writes a run twice).
    """

    if not path.is_file():
        return [], [], []
    problems: list[str] = []
    rows: dict[int, dict[str, str]] = {}
    twice: set[int] = set()
    limit = 2 * len(plan) + 16
    with open(path, "rb") as f:
        header, why = _record(f.readline(MAX_LINE + 1), "the header", None)
        if header is None or why:
            return [], [], [why or "the header is unreadable"]
        why = check_header(header, swept, known)
        if why:
            return [], [], [why]
        for number, raw in enumerate(iter(lambda: f.readline(MAX_LINE + 1), b""), start=2):
            if number > limit:
                problems.append(f"it has more than {limit} lines for {len(plan)} runs")
                break
            if not raw.endswith(b"\n") and len(raw) <= MAX_LINE:
                break  # a last line torn by a kill mid-write: dropped, and no damage
            if len(raw) > MAX_LINE:  # the rest of an overlong line is skipped: no part of it is a row
                while raw and not raw.endswith(b"\n"):
                    raw = f.readline(MAX_LINE + 1)
                problems.append(f"line {number} is longer than {MAX_LINE} bytes")
                continue
            cells, why = _record(raw, f"line {number}", len(header))
            if cells is None:
                problems.append(why or f"line {number} is unreadable")
                continue
            row = dict(zip(header, cells))
            why = check_row(row, plan, swept)
            if why:
                problems.append(f"line {number}: {why}")
                continue
            run = int(row["run"])
            if run in rows:
                twice.add(run)
                problems.append(f"line {number}: run {run} appears twice")
            rows[run] = row
    for run in twice:
        del rows[run]
    return header, list(rows.values()), problems
