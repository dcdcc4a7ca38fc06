"""results.csv as a file (study/results.py): appended in place, in UTF-8 whatever the locale, with ``\\n``
line ends, never through a symlink, even one planted after the check; read back cell for cell
(``read_table``, ``load_sweep``: text stays text, equal runs keep the file's order) and the one-line
notice of a damaged file.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import pytest

from fuzzy_mujoco.study.results import ResultsTable, load_sweep, read_rows, read_table
from tests.study.conftest import HEADER, SWEPT

ROW = {"run": "0", "controller.k1": "0.1", "status": "completed", "t_end": "0.05", "rms_error.0": "0.25",
       "wall_time_s": "0.5", "message": ""}


def _row(run: int, **cells: str) -> dict[str, str]:
    return {**ROW, "run": str(run), "controller.k1": repr([0.1, 0.2, 0.3][run]), **cells}


def test_rows_are_appended_to_the_same_file_not_rewritten_and_end_with_newline(tmp_path):
    table = ResultsTable(tmp_path, SWEPT)
    table.append(_row(0))
    inode = os.stat(table.path).st_ino
    table.append(_row(1))
    table.append(_row(2))
    assert os.stat(table.path).st_ino == inode  # one O_APPEND file: no whole-file rewrite per row
    table.close()
    data = table.path.read_bytes()
    assert b"\r" not in data and data.count(b"\n") == 4 and data.endswith(b"\n")
    assert [r["run"] for r in read_rows(table.path)[1]] == ["0", "1", "2"]
    table.finalise()
    data = table.path.read_bytes()
    assert b"\r" not in data and data.count(b"\n") == 4 and data.endswith(b"\n")


def test_an_append_goes_at_the_end_of_the_file_even_after_another_writer(tmp_path):
    table = ResultsTable(tmp_path, SWEPT)
    table.append(_row(0))
    with open(table.path, "ab") as other:  # O_APPEND: the table's next row lands after these bytes
        other.write(b"1,0.2,completed,0.05,0.5,0.5,\n")
    table.append(_row(2))
    table.close()
    assert [r["run"] for r in read_rows(table.path)[1]] == ["0", "1", "2"]


def test_a_symlink_planted_after_the_check_is_not_followed(tmp_path, monkeypatch):
    table = ResultsTable(tmp_path, SWEPT)
    table.append(_row(0))
    table.close()
    victim = tmp_path / "victim.csv"
    victim.write_text("keep me\n")
    table.path.unlink()
    table.path.symlink_to(victim)
    monkeypatch.setattr(Path, "is_symlink", lambda self: False)  # the race: the link appears after the check
    with pytest.raises(OSError):
        table.append(_row(1))  # O_NOFOLLOW
    assert victim.read_text() == "keep me\n"


CHILD = r"""
import json, sys
from fuzzy_mujoco.study.results import ResultsTable, read_rows, read_table
table = ResultsTable(sys.argv[1], ["controller.k1"])
row = {"run": "0", "controller.k1": "0.1", "status": "failed", "t_end": "0.0", "wall_time_s": "",
       "message": "plugin \u03b6-term: \u03b8 \u2192 \u221e"}
table.append(row)
table.close()
print(json.dumps([read_rows(table.path)[1], read_table(sys.argv[1])]))
"""


def test_the_table_is_utf8_whatever_the_locale(tmp_path):
    env = {**os.environ, "LC_ALL": "C", "PYTHONUTF8": "0", "PYTHONIOENCODING": "utf-8"}  # an ASCII locale
    proc = subprocess.run([sys.executable, "-c", CHILD, str(tmp_path)], capture_output=True, text=True, env=env,
                          timeout=60)
    assert proc.returncode == 0, proc.stderr
    message = "plugin \u03b6-term: \u03b8 \u2192 \u221e"
    rows, parsed = json.loads(proc.stdout)
    assert rows[0]["message"] == message and parsed[0]["message"] == message
    assert message.encode("utf-8") in (tmp_path / "results.csv").read_bytes()


def test_a_quoted_cell_with_a_line_break_reads_back_as_written(tmp_path):
    (tmp_path / "results.csv").write_bytes(b'run,status,message\n0,completed,"a\r\nb"\n1,failed,\n')
    header, rows = read_rows(tmp_path / "results.csv")
    assert header == ["run", "status", "message"]
    assert [r["message"] for r in rows] == ["a\r\nb", ""]


def test_read_table_parses_each_cell_and_skips_rows_without_a_run(tmp_path):
    (tmp_path / "results.csv").write_text(
        "run,controller.k1,status,t_end,tracking,wall_time_s,message\n"
        "0,0.1,completed,20.0,true,1.5,\n"
        "x,0.2,completed,20.0,false,1.5,\n"
        "2,0.3,diverged,3.25,false,,diverged at t = 3.25\n"
    )
    assert read_table(tmp_path) == [
        {"run": 0, "controller.k1": 0.1, "status": "completed", "t_end": 20.0, "tracking": True,
         "wall_time_s": 1.5, "message": None},
        {"run": 2, "controller.k1": 0.3, "status": "diverged", "t_end": 3.25, "tracking": False,
         "wall_time_s": None, "message": "diverged at t = 3.25"},
    ]


def test_a_file_without_a_run_column_has_no_rows(tmp_path):
    (tmp_path / "results.csv").write_text("status,t_end\ncompleted,1.0\n")
    assert read_rows(tmp_path / "results.csv") == (["status", "t_end"], [])
    assert read_table(tmp_path) == []


def test_load_sweep_keeps_text_cells_as_text_and_equal_runs_in_file_order(tmp_path):
    pd = pytest.importorskip("pandas")
    lines = ["run,label,status,message"]
    order = [(7 * i) % 5 for i in range(40)]  # runs 0-4, eight rows each, interleaved
    lines += [f"{r},{('NA', 'null', 'None', 'nan')[i % 4]}-{i},completed,{('NA', 'n/a', 'NULL')[i % 3]}"
              for i, r in enumerate(order)]
    (tmp_path / "results.csv").write_text("\n".join(lines) + "\n")
    df = load_sweep(tmp_path)
    assert df["run"].tolist() == sorted(order)
    expected = sorted(range(40), key=lambda i: order[i])  # a stable sort: file order within a run
    assert df["label"].tolist() == [f"{('NA', 'null', 'None', 'nan')[i % 4]}-{i}" for i in expected]
    assert df["message"].tolist() == [("NA", "n/a", "NULL")[i % 3] for i in expected]  # not NaN
    assert not df["message"].isna().any() and isinstance(df, pd.DataFrame)


def test_a_damaged_file_with_one_problem_says_so_in_one_line(plan, tmp_path):
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(HEADER)
    w.writerow([_row(0)[c] for c in HEADER])
    w.writerow([_row(1, status="running")[c] for c in HEADER])
    (tmp_path / "results.csv").write_text(buf.getvalue())
    notices: list[str] = []
    ResultsTable(tmp_path, SWEPT, plan=plan, known={"rms_error.0"}, notice=notices.append).close()
    assert notices == [
        f"{tmp_path / 'results.csv'}: line 3: run 1: status 'running' is not one of completed, diverged, failed; "
        "those runs will run again, the file as it was is kept as results.csv.damaged"
    ]
    w.writerow([_row(2, status="running")[c] for c in HEADER])
    (tmp_path / "results.csv").write_text(buf.getvalue())
    notices.clear()
    ResultsTable(tmp_path, SWEPT, plan=plan, known={"rms_error.0"}, notice=notices.append).close()
    assert len(notices) == 1 and ": line 3: run 1: status 'running' is not one of" in notices[0]
    assert "(and 1 more problems); those runs will run again" in notices[0]
    (tmp_path / "results.csv").write_text(buf.getvalue())
    with pytest.warns(UserWarning, match=r"results\.csv: line 3: run 1: status 'running' .* 1 more problems"):
        ResultsTable(tmp_path, SWEPT, plan=plan, known={"rms_error.0"}).close()  # no notice: a warning


def _plain_row(run: int, **extra: str) -> dict[str, str]:
    return {"run": str(run), "k": f"{run / 7!r}", "status": "completed", "t_end": "1.0", "iae.1": "0.5",
            "message": 'a "quoted", comma', **extra}  # fmt: skip


@pytest.mark.parametrize("order", [[0, 1, 2, 3, 4], [0, 2, 1, 4, 3], [3, 0, 1, 2, 4]])
def test_finalise_writes_the_file_a_full_rewrite_writes_whatever_the_order(tmp_path, order):
    """Rows in run order are kept as appended (no second write); any other order is rewritten; the bytes
    are those of a rewrite from the file in both cases (a wider header midway included)."""
    from fuzzy_mujoco.study import results

    table = results.ResultsTable(tmp_path, ["k"])
    for run in order:
        table.append(_plain_row(run, **({"zeta_final": "0.25"} if run == 2 else {})))  # a new column at run 2
    table.close()
    rewritten = results._csv_text(table.header, ({c: r.get(c) or "" for c in table.header} for r in table.rows()))
    table.finalise()
    assert (tmp_path / "results.csv").read_text() == rewritten
    assert [int(r["run"]) for r in table.rows()] == [0, 1, 2, 3, 4]
    assert table._sorted == (order == sorted(order))
