"""The sweep table's readers and checks, one rule at a time (the rules of study/results.py, study/resume.py).

Each case states the rule from the module's docstring and checks it on a row or a file built in the test.
"""

from __future__ import annotations

import math

import pytest

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.study.results import parse_cell, read_table
from tests.study.conftest import HEADER, SWEPT  # the shared grid; its plan is conftest's fixture


@pytest.mark.parametrize(
    "text, value",
    [
        ("", None),
        ("true", True),
        ("false", False),
        ("0", 0),
        ("-12", -12),
        ("1.5", 1.5),
        ("1e-3", 1e-3),
        ("inf", math.inf),
        ("True", "True"),
        ("nan-ish", "nan-ish"),
        ("G_definite", "G_definite"),
    ],
)
def test_a_cell_reads_back_as_the_value_the_worker_wrote(text, value):
    got = parse_cell(text)
    assert got == value and type(got) is type(value)


def test_a_folder_without_results_csv_is_not_a_sweep(tmp_path):
    with pytest.raises(FuzzyMujocoError, match=r": no results\.csv; not a sweep folder$"):
        read_table(tmp_path)


# ---- resume: results.csv read back as untrusted input (study/resume.py's rules) -------------------------


def _row(run: int, **cells: str) -> dict[str, str]:
    base = {
        "run": str(run),
        "controller.k1": repr([0.1, 0.2, 0.3][run]) if run < 3 else "0.1",
        "status": "completed",
        "t_end": "20.0",
        "rms_error.0": "0.03",
        "wall_time_s": "1.5",
        "message": "",
    }
    return {**base, **cells}


def test_a_header_this_sweep_writes_is_accepted_and_each_rule_names_its_failure():
    from fuzzy_mujoco.study.resume import check_header

    known = {"rms_error.0"}
    assert check_header(HEADER, SWEPT, known) is None
    assert check_header([*HEADER, "rms_error_tail.1", "iae"], SWEPT, known) is None  # METRIC_ORDER names
    assert check_header([*HEADER, "run"], SWEPT, known) == "the header names a column twice"
    assert check_header(HEADER[1:] + ["run"], SWEPT, known) == "the header does not start with 'run'"
    assert check_header([], SWEPT, known) == "the header does not start with 'run'"
    for lost in ("controller.k1", "status", "t_end", "wall_time_s", "message"):
        assert check_header([c for c in HEADER if c != lost], SWEPT, known) == f"the header lacks the column {lost!r}"
    for foreign in ("rms_error.x", "shell", "rms_errorx.0", "status.0"):
        assert check_header([*HEADER, foreign], SWEPT, known) == (
            f"the header has a column no run of this sweep writes: {foreign!r}"
        )


def test_a_row_is_kept_only_with_a_plain_run_of_the_plan_a_final_status_and_its_planned_values(plan):
    from fuzzy_mujoco.study.resume import check_row

    for run in range(3):
        assert check_row(_row(run), plan, SWEPT) is None
    for status in ("completed", "diverged", "failed"):
        assert check_row(_row(0, status=status), plan, SWEPT) is None
    assert check_row(_row(0, wall_time_s=""), plan, SWEPT) is None  # a crash row has no wall time
    cases = {
        "01": "run '01' is not a run number",
        "-1": "run '-1' is not a run number",
        "x": "run 'x' is not a run number",
        "3": "run 3 is not in this 3-run sweep",
        "999": "run 999 is not in this 3-run sweep",
    }
    for run_text, why in cases.items():
        assert check_row({**_row(0), "run": run_text}, plan, SWEPT) == why
    assert check_row(_row(1, status="running"), plan, SWEPT) == (
        "run 1: status 'running' is not one of completed, diverged, failed"
    )
    assert check_row(_row(1, **{"controller.k1": "0.25"}), plan, SWEPT) == (
        "run 1: controller.k1 = '0.25', but the sweep gives it '0.2'"
    )
    for bad in ("nan", "inf", "-inf", "x", ""):
        assert check_row(_row(2, t_end=bad), plan, SWEPT) == f"run 2: t_end {bad!r} is not a number"
    assert check_row(_row(2, wall_time_s="soon"), plan, SWEPT) == "run 2: wall_time_s 'soon' is not a number"


def test_a_line_is_one_utf8_csv_record_of_the_headers_width_with_bounded_cells():
    from fuzzy_mujoco.study.resume import MAX_CELL, MAX_LINE, _record

    assert _record(b"a,b,c\n", "line 2", 3) == (["a", "b", "c"], None)
    assert _record(b"a,b\n", "line 2", 3) == (None, "line 2 has 2 cells, the header 3")
    assert _record(b"a,\xff\n", "line 2", 2) == (None, "line 2 is not UTF-8")
    assert _record(b"x" * (MAX_LINE + 1), "line 2", 1) == (None, f"line 2 is longer than {MAX_LINE} bytes")
    assert _record(b"x" * MAX_CELL + b"\n", "line 2", 1) == (["x" * MAX_CELL], None)
    assert _record(b"x" * (MAX_CELL + 1) + b"\n", "line 2", 1) == (
        None,
        f"line 2 has a cell longer than {MAX_CELL} characters",
    )
    cells, why = _record(b"a\rb,c\n", "line 2", None)  # a bare CR inside an unquoted field
    assert cells is None and why.startswith("line 2 is not a CSV record (")


def _write(path, header, rows, tail=b""):
    import csv
    import io

    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(header)
    for r in rows:
        w.writerow([r[c] for c in header])
    path.write_bytes(buf.getvalue().encode() + tail)


def test_check_table_keeps_good_rows_drops_twice_written_runs_and_a_torn_last_line(plan, tmp_path):
    from fuzzy_mujoco.study.resume import check_table

    path = tmp_path / "results.csv"
    assert check_table(path, plan, SWEPT, {"rms_error.0"}) == ([], [], [])  # no file: nothing to trust
    _write(path, HEADER, [_row(0), _row(1), _row(1)], tail=b"2,0.3,compl")
    header, rows, problems = check_table(path, plan, SWEPT, {"rms_error.0"})
    assert header == HEADER and [r["run"] for r in rows] == ["0"]
    assert problems == ["line 4: run 1 appears twice"]  # the torn line 5 is dropped without a word
    _write(path, HEADER, [_row(0), _row(5)])
    assert check_table(path, plan, SWEPT, {"rms_error.0"})[2] == ["line 3: run 5 is not in this 3-run sweep"]


def test_check_table_bounds_the_lines_by_the_plan_and_a_bad_header_trusts_no_row(plan, tmp_path):
    from fuzzy_mujoco.study.resume import check_table

    path = tmp_path / "results.csv"
    limit = 2 * len(plan) + 16
    _write(path, HEADER, [_row(0)] + [_row(1, status="running")] * (limit - 1))
    _, rows, problems = check_table(path, plan, SWEPT, {"rms_error.0"})
    assert problems[-1] == f"it has more than {limit} lines for 3 runs" and len(problems) == limit - 1
    assert [r["run"] for r in rows] == ["0"]
    _write(path, ["run", "controller.k1", "status", "t_end", "wall_time_s"], [])
    assert check_table(path, plan, SWEPT, set()) == ([], [], ["the header lacks the column 'message'"])
    path.write_bytes(b"run,\xff\n")
    assert check_table(path, plan, SWEPT, set()) == ([], [], ["the header is not UTF-8"])


# ---- results: the table a sweep appends to and finalises (study/results.py) -----------------------------


def test_the_table_appends_widens_its_header_ignores_a_run_twice_and_finalises_sorted(tmp_path):
    from fuzzy_mujoco.study.results import ResultsTable, read_rows

    table = ResultsTable(tmp_path, SWEPT)
    assert table.done == set() and table.header == []
    r2, r0 = _row(2), {k: v for k, v in _row(0).items() if k != "rms_error.0"}
    table.append(r2)
    table.append(r0)
    table.append({**r2, "t_end": "1.0"})  # run 2 again: the first row stays
    table.append({**_row(1), "iae.0": "0.5"})  # a new metric column: the header widens
    assert table.done == {0, 1, 2}
    table.finalise()
    header, rows = read_rows(tmp_path / "results.csv")
    assert header[:4] == ["run", "controller.k1", "status", "t_end"] and header[-2:] == ["wall_time_s", "message"]
    assert set(header) == set(HEADER) | {"iae.0"}
    assert [r["run"] for r in rows] == ["0", "1", "2"]
    assert rows[2]["t_end"] == "20.0" and rows[0]["rms_error.0"] == "" and rows[1]["iae.0"] == "0.5"
    assert [r["run"] for r in ResultsTable(tmp_path, SWEPT).rows()] == ["0", "1", "2"]


def test_an_empty_sweep_finalises_to_a_header_only_table(tmp_path):
    from fuzzy_mujoco.study.results import ResultsTable, read_rows

    ResultsTable(tmp_path, SWEPT).finalise()
    header, rows = read_rows(tmp_path / "results.csv")
    assert header[:2] == ["run", "controller.k1"] and rows == []


# ---- spec and expand: bounds, --set for the spec, the base, list entries swept by index -------------------


def test_samples_n_is_bounded_by_max_runs_inclusive():
    from fuzzy_mujoco.errors import ConfigError
    from fuzzy_mujoco.study.spec import MAX_RUNS, check_spec

    base = {"base": "paper/ex1_controller1"}
    assert check_spec({**base, "samples": {"n": MAX_RUNS, "seed": 1}}).n_runs == MAX_RUNS
    assert check_spec({**base, "samples": {"n": 1}}).n_runs == 1
    for bad in (MAX_RUNS + 1, 0, True, 2.0):
        with pytest.raises(ConfigError, match=rf"samples\.n.*expected an integer from 1 to {MAX_RUNS}"):
            check_spec({**base, "samples": {"n": bad}})


@pytest.mark.parametrize(
    "text, expected",
    [
        ("seed=5", {"seed": 5}),
        ("rank_by=iae", {"rank_by": "iae"}),
        ("per_run_folders=true", {"per_run_folders": True}),
        ("samples.n=4", {"samples": {"n": 4}}),
        ("grid.controller.k1=[0.1, 0.2]", {"grid": {"controller.k1": [0.1, 0.2]}}),
    ],
)
def test_set_changes_the_spec_for_its_own_keys(text, expected):
    from fuzzy_mujoco.study.spec import set_spec_key

    raw: dict = {}
    assert set_spec_key(raw, text) is True
    assert raw == expected


@pytest.mark.parametrize("text", ["sim.duration=1.0", "seed", "grid", "controller.k1=0.3"])
def test_set_leaves_the_spec_alone_for_a_config_key_or_no_value(text):
    from fuzzy_mujoco.study.spec import set_spec_key

    raw: dict = {}
    assert set_spec_key(raw, text) is False and raw == {}


def test_a_base_is_a_packaged_name_with_or_without_yaml():
    from fuzzy_mujoco.study.driver import load_spec
    from fuzzy_mujoco.study.expand import Plan

    a = Plan(load_spec({"base": "paper/ex1_controller1", "grid": {"controller.k1": [0.3]}})).config(0)
    b = Plan(load_spec({"base": "paper/ex1_controller1.yaml", "grid": {"controller.k1": [0.3]}})).config(0)
    assert a == b and a["controller"]["k1"] == [0.3, 0.3]


def test_a_list_entry_swept_by_index_starts_from_the_default_list_copied_per_run():
    from fuzzy_mujoco.plants.arm import ArmPlant
    from fuzzy_mujoco.study.driver import load_spec
    from fuzzy_mujoco.study.expand import Plan

    # the base names no x0: entry 0 of the plant's default x0 is swept, the other entries are the default's
    plan = Plan(load_spec({"base": {"plant": {"type": "arm"}}, "grid": {"plant.x0[0]": [0.1, -0.2]}}))
    default = list(ArmPlant.X0_DEFAULT)
    assert [plan.config(i)["plant"]["x0"] for i in range(2)] == [[0.1, *default[1:]], [-0.2, *default[1:]]]
    assert list(ArmPlant.X0_DEFAULT) == default  # the default itself is untouched


@pytest.mark.parametrize(
    "base_series, swept, expected",
    [
        ("full", None, [True, True]),
        ("off", None, [False, False]),
        (None, None, [False, False]),
        ("off", ["full", "off"], [True, False]),
        ("full", ["off", "every:10"], [False, True]),
    ],
)
def test_a_run_asks_for_series_when_its_output_timeseries_is_not_off(base_series, swept, expected):
    from fuzzy_mujoco.study.driver import load_spec
    from fuzzy_mujoco.study.expand import Plan

    base: dict = {"plant": {"type": "arm"}}
    if base_series is not None:
        base["output"] = {"timeseries": base_series}
    grid = {"output.timeseries": swept} if swept else {"controller.k1": [0.1, 0.2]}
    plan = Plan(load_spec({"base": base, "grid": grid}))
    assert [plan.asks_series(i) for i in range(2)] == expected


def test_a_plan_keeps_each_base_it_read_and_reads_a_kept_one_instead_of_the_file(tmp_path):
    from fuzzy_mujoco.study.driver import load_spec
    from fuzzy_mujoco.study.expand import Plan

    cfg = tmp_path / "base.yaml"
    cfg.write_text("controller:\n  k1: 0.7\n")
    spec = load_spec({"base": str(cfg), "grid": {"controller.k0": [0.1]}})
    plan = Plan(spec)
    assert spec.bases[str(cfg)] == {"controller": {"k1": 0.7}}  # what sweep.yaml stores
    assert plan.config(0)["controller"]["k1"] == [0.7, 0.7]
    cfg.write_text("controller:\n  k1: 0.9\n")  # the file changed after the sweep started: the kept copy wins
    again = Plan(spec)
    assert again.config(0)["controller"]["k1"] == [0.7, 0.7]


@pytest.mark.parametrize("kind, args", [("normal", [1.0, 0.5]), ("loguniform", [0.01, 10.0]), ("uniform", [-1.0, 2.0])])
def test_each_distribution_draws_from_the_documented_seed_sequence(kind, args):
    import zlib

    import numpy as np

    from fuzzy_mujoco.study.expand import draw

    rng = np.random.default_rng(np.random.SeedSequence([7, 3, zlib.crc32(b"plant.params.me")]))
    expected = {
        "normal": lambda: rng.normal(args[0], args[1]),
        "loguniform": lambda: math.exp(rng.uniform(math.log(args[0]), math.log(args[1]))),
        "uniform": lambda: rng.uniform(args[0], args[1]),
    }[kind]()
    assert draw(kind, args, 7, 3, "plant.params.me") == float(expected)
