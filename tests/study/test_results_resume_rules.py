"""``--resume``'s checks of results.csv (study/resume.py), at their edges: a bad line in the middle does not
hide the good rows after it, a line of a megabyte is the most read back, the wall time is a finite number
of seconds (or empty), and each reason quotes a bounded piece of the bad cell so the notice stays one line.
"""

from __future__ import annotations

import csv
import io

import pytest

from fuzzy_mujoco.study.resume import check_header, check_row, check_table
from tests.study.conftest import HEADER, SWEPT

K1 = [0.1, 0.2, 0.3]


def _row(run: int, **cells: str) -> dict[str, str]:
    base = {"run": str(run), "controller.k1": repr(K1[run]), "status": "completed", "t_end": "20.0",
            "rms_error.0": "0.01", "wall_time_s": "1.5", "message": ""}
    return {**base, **cells}


def _csv(header: list[str], rows: list[dict[str, str]]) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([r[c] for c in header])
    return buf.getvalue().encode()


def test_a_bad_line_in_the_middle_is_reported_and_the_good_rows_after_it_are_kept(plan, tmp_path):
    path = tmp_path / "results.csv"
    bad = b"1,0.2,completed\n"  # 3 cells for 7 columns
    text = _csv(HEADER, [_row(0)])
    path.write_bytes(text + bad + _csv(HEADER, [_row(1, wall_time_s="true"), _row(2)]).split(b"\n", 1)[1])
    header, rows, problems = check_table(path, plan, SWEPT, {"rms_error.0"})
    assert header == HEADER and [r["run"] for r in rows] == ["0", "2"]  # line 5 is read after lines 3 and 4
    assert problems == ["line 3 has 3 cells, the header 7", "line 4: run 1: wall_time_s 'true' is not a number"]


@pytest.mark.parametrize("text", ["true", "false", "nan", "inf", "-inf", "1.5s"])
def test_a_wall_time_is_a_finite_number_of_seconds_or_empty(plan, text):
    assert check_row(_row(0, wall_time_s=text), plan, SWEPT) == f"run 0: wall_time_s {text!r} is not a number"
    assert check_row(_row(0, wall_time_s="0.25"), plan, SWEPT) is None
    assert check_row(_row(0, wall_time_s="3"), plan, SWEPT) is None
    assert check_row(_row(0, wall_time_s=""), plan, SWEPT) is None  # a crash row's


def test_each_reason_quotes_a_bounded_piece_of_the_bad_cell(plan):
    long = "0123456789" * 10  # 100 characters
    assert check_row({**_row(0), "run": "x" + long}, plan, SWEPT) == f"run {('x' + long)[:20]!r} is not a run number"
    assert check_row(_row(0, status=long), plan, SWEPT) == (
        f"run 0: status {long[:20]!r} is not one of completed, diverged, failed"
    )
    assert check_row(_row(0, t_end="t" + long), plan, SWEPT) == f"run 0: t_end {('t' + long)[:20]!r} is not a number"
    assert check_row(_row(0, wall_time_s="w" + long), plan, SWEPT) == (
        f"run 0: wall_time_s {('w' + long)[:20]!r} is not a number"
    )
    assert check_row(_row(0, **{"controller.k1": long}), plan, SWEPT) == (
        f"run 0: controller.k1 = {long[:40]!r}, but the sweep gives it '0.1'"
    )
    foreign = "f" + long
    assert check_header([*HEADER, foreign], SWEPT, set()) == (
        f"the header has a column no run of this sweep writes: {foreign[:80]!r}"
    )


WIDE = ["run", "controller.k1", "status", "t_end", *[f"rms_error.{i}" for i in range(12)], "wall_time_s", "message"]


def _line_of(size: int) -> bytes:
    """A good row of run 0 under WIDE whose line (with its newline) is ``size`` bytes."""
    head = b"0,0.1,completed,20.0,"
    tail = b",1.5,\n"
    pad = size - len(head) - len(tail) - 11  # 11 commas between the 12 metric cells
    cells = [b"9" * (pad // 12 + (1 if i < pad % 12 else 0)) for i in range(12)]
    line = head + b",".join(cells) + tail
    assert len(line) == size
    return line


@pytest.mark.parametrize("size, kept", [(1_000_000, True), (1_000_001, False)])
def test_a_line_of_a_megabyte_is_the_longest_read_back(plan, tmp_path, size, kept):
    path = tmp_path / "results.csv"
    row1 = _csv(WIDE, [{**_row(1), **dict.fromkeys(WIDE[4:16], "1")}]).split(b"\n", 1)[1]
    path.write_bytes(_csv(WIDE, []) + _line_of(size) + row1)
    _, rows, problems = check_table(path, plan, SWEPT, set(WIDE[4:16]))
    assert [r["run"] for r in rows] == (["0", "1"] if kept else ["1"])
    assert problems == ([] if kept else ["line 2 is longer than 1000000 bytes"])


def test_no_part_of_an_overlong_line_is_read_as_a_row(plan, tmp_path):
    path = tmp_path / "results.csv"
    hidden = _csv(HEADER, [_row(1)]).split(b"\n", 1)[1]  # a good row of run 1 after a megabyte of padding
    path.write_bytes(_csv(HEADER, [_row(0)]) + b"9" * 1_000_001 + hidden + _csv(HEADER, [_row(2)]).split(b"\n", 1)[1])
    _, rows, problems = check_table(path, plan, SWEPT, {"rms_error.0"})
    assert [r["run"] for r in rows] == ["0", "2"]  # run 1 runs again
    assert problems == ["line 3 is longer than 1000000 bytes"]
