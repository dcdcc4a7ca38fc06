"""``--resume`` reads a results.csv line in pieces of at most a megabyte (study/resume.py): a hostile line of
40 MB costs the check a megabyte or two of memory, never the whole line, and no part of it is a row."""

from __future__ import annotations

import tracemalloc

from fuzzy_mujoco.study.resume import MAX_LINE, check_table
from tests.study.conftest import HEADER, SWEPT
from tests.study.test_results_resume_rules import _csv, _row

BIG = 40 * MAX_LINE  # bytes of the hostile line


def _peak_bytes_of_check(path, plan) -> tuple[int, list[dict[str, str]], list[str]]:
    tracemalloc.start()
    try:
        _, rows, problems = check_table(path, plan, SWEPT, {"rms_error.0"})
        return tracemalloc.get_traced_memory()[1], rows, problems
    finally:
        tracemalloc.stop()


def test_an_overlong_line_is_read_in_pieces_not_whole(plan, tmp_path):
    path = tmp_path / "results.csv"
    tail = _csv(HEADER, [_row(2)]).split(b"\n", 1)[1]
    path.write_bytes(_csv(HEADER, [_row(0)]) + b"9" * BIG + b"\n" + tail)
    peak, rows, problems = _peak_bytes_of_check(path, plan)
    assert [r["run"] for r in rows] == ["0", "2"]
    assert problems == ["line 3 is longer than 1000000 bytes"]
    # a piece is MAX_LINE + 1 bytes and a few are alive at once (about 4 MB); the line read whole
    # (an unbounded readline) peaks at 40 MB
    assert peak < 10 * MAX_LINE, f"the check held {peak / 1e6:.1f} MB of a {BIG / 1e6:.0f} MB line"


def test_an_overlong_header_is_read_in_one_piece_not_whole(plan, tmp_path):
    path = tmp_path / "results.csv"
    path.write_bytes(b"run," + b"x" * BIG + b"\n" + _csv(HEADER, [_row(0)]).split(b"\n", 1)[1])
    peak, rows, problems = _peak_bytes_of_check(path, plan)
    assert rows == [] and len(problems) == 1 and "header" in problems[0]
    assert peak < 10 * MAX_LINE, f"the check held {peak / 1e6:.1f} MB of a {BIG / 1e6:.0f} MB header"
