"""``--resume`` through ``ResultsTable``: a row of the wrong width is never trusted, and a kept file whose
header is in another order than the canonical one is rewritten before any row is appended (so every
appended row's cells sit under their own columns)."""

from __future__ import annotations

import csv
import io

import pytest

from fuzzy_mujoco.study.results import ResultsTable, read_rows
from tests.study.conftest import HEADER, SWEPT  # the shared grid; its plan is conftest's fixture

KNOWN = {"rms_error.0"}


def _row(run: int, **cells: str) -> dict[str, str]:
    base = {
        "run": str(run),
        "controller.k1": repr([0.1, 0.2, 0.3][run]),
        "status": "completed",
        "t_end": "20.0",
        "rms_error.0": f"0.0{run + 1}",
        "wall_time_s": f"1.{run}",
        "message": "",
    }
    return {**base, **cells}


def _text(header, rows) -> str:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([r[c] for c in header])
    return buf.getvalue()


def test_a_row_with_a_cell_missing_is_rerun_and_the_file_kept_as_damaged(plan, tmp_path):
    text = _text(HEADER, [_row(0), _row(1)])
    short = ",".join([_row(2)[c] for c in HEADER[:-1]])  # "message" left out: 6 cells for 7 columns
    (tmp_path / "results.csv").write_text(text + short + "\n")
    notices: list[str] = []
    table = ResultsTable(tmp_path, SWEPT, plan=plan, known=KNOWN, notice=notices.append)
    assert table.done == {0, 1}  # run 2 runs again
    assert len(notices) == 1 and "line 4 has 6 cells, the header 7" in notices[0]
    assert (tmp_path / "results.csv.damaged").read_text() == text + short + "\n"
    assert [r["run"] for r in read_rows(tmp_path / "results.csv")[1]] == ["0", "1"]


def test_a_kept_file_in_another_column_order_is_rewritten_before_rows_are_appended(plan, tmp_path):
    shuffled = ["run", "controller.k1", "status", "t_end", "rms_error.0", "message", "wall_time_s"]
    (tmp_path / "results.csv").write_text(_text(shuffled, [_row(0), _row(1)]))
    notices: list[str] = []
    table = ResultsTable(tmp_path, SWEPT, plan=plan, known=KNOWN, notice=notices.append)
    assert table.done == {0, 1} and notices == []  # nothing damaged: every row is kept
    table.append(_row(2))
    table.finalise()
    header, rows = read_rows(tmp_path / "results.csv")
    assert header == HEADER  # the canonical order: wall_time_s before message
    assert rows == [_row(0), _row(1), _row(2)]  # each cell under its own column, the appended row too


def test_reading_a_finished_table_back_leaves_the_file_as_it_is(tmp_path):
    """The CLI's summary reads the table back with no swept keys (``--rank-by`` another metric); that must
    not rewrite results.csv (it had moved the swept column among the metrics, and left the Parquet stale)."""
    table = ResultsTable(tmp_path, SWEPT)
    for run in range(3):
        table.append(_row(run))
    table.finalise()
    before = (tmp_path / "results.csv").read_bytes()
    rows = ResultsTable(tmp_path, []).rows()
    assert [r["run"] for r in rows] == ["0", "1", "2"] and rows[1]["controller.k1"] == "0.2"
    assert (tmp_path / "results.csv").read_bytes() == before
    assert before.splitlines()[0].decode() == ",".join(HEADER)


def test_a_resumed_file_with_every_row_kept_in_the_canonical_order_is_not_rewritten(plan, tmp_path):
    path = tmp_path / "results.csv"
    path.write_text(_text(HEADER, [_row(0), _row(2)]))
    stat = path.stat()
    table = ResultsTable(tmp_path, SWEPT, plan=plan, known=KNOWN, notice=lambda text: pytest.fail(text))
    assert table.done == {0, 2} and path.stat().st_ino == stat.st_ino  # appended to in place, not replaced
