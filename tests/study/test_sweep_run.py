"""Running sweeps: the table's columns, identical tables on every backend, failure rows, interrupt and resume."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.study.driver import run_sweep, sweep
from fuzzy_mujoco.study.results import load_sweep
from fuzzy_mujoco.study.worker import Runner
from tests.support.sweep import rows, rows_without_wall_time

# 2 sigmas (one so small the adaptation goes slack) × a divergence bound that one run leaves × 3 payloads
SPEC = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=1.0"],
        "grid": {"controller.adaptation.sigma": [0.005, 0.5], "sim.divergence_bound": [1.0e6, 0.27]},
        "samples": {"n": 3, "seed": 4, "plant.params.me": {"uniform": [1.0, 4.0]}}}


_rows = rows


_strip_wall = rows_without_wall_time


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "s"
    outcome = run_sweep(SPEC, out=out, workers=1)
    return out, outcome


def test_the_table_has_one_row_per_run_with_the_documented_columns(reference):
    out, _ = reference
    rows = _rows(out)
    assert [int(r["run"]) for r in rows] == list(range(12))
    header = list(rows[0])
    swept = ["controller.adaptation.sigma", "sim.divergence_bound", "plant.params.me"]
    assert header[:6] == ["run", *swept, "status", "t_end"]
    assert header[6:10] == ["rms_error.1", "rms_error.2", "rms_error_tail.1", "rms_error_tail.2"]
    assert header[-2:] == ["wall_time_s", "message"]
    # each row is exactly the run of its config: the same metrics as fuzzy_mujoco.sim.engine.run
    for r in rows[:3] + rows[6:7]:
        sets = ["sim.duration=1.0", f"controller.adaptation.sigma={r['controller.adaptation.sigma']}",
                f"sim.divergence_bound={r['sim.divergence_bound']}", f"plant.params.me={r['plant.params.me']}"]
        m = run(load_config(None, sets)).metrics
        assert r["status"] == m["status"] and float(r["t_end"]) == m["t_end"]
        if m["status"] == "completed":
            assert [float(r["rms_error_tail.1"]), float(r["rms_error_tail.2"])] == m["rms_error_tail"]
            assert float(r["theta_norm_final.2"]) == m["theta_norm_final"][1]
    assert yaml.safe_load((out / "sweep.yaml").read_text())["samples"]["n"] == 3


def test_a_diverging_run_is_a_row_and_the_sweep_goes_on(reference):
    out, outcome = reference
    rows = _rows(out)
    bad = [r for r in rows if r["sim.divergence_bound"] == "0.27"]
    assert bad and all(r["status"] == "diverged" and "left the bound 0.27" in r["message"] for r in bad)
    assert all(0 < float(r["t_end"]) < 1.0 for r in bad)  # metrics over what the run reached
    assert all(r["status"] == "completed" for r in rows if r["sim.divergence_bound"] == "1000000.0")
    assert outcome.counts == {"completed": 6, "diverged": 6} and outcome.exit_code == 3


class _Raises(Runner):
    def execute(self, plan):
        if plan.plant["params"]["me"] > 2.5:
            raise ZeroDivisionError("boom")
        return super().execute(plan)


def test_a_raising_run_is_a_failed_row_naming_the_exception(tmp_path):
    spec = {**SPEC, "grid": {"controller.adaptation.sigma": [0.005]}}
    table = sweep(spec, out=tmp_path / "s", workers=2, local_mode="thread", runner=_Raises)
    failed = table[table["status"] == "failed"]
    assert len(failed) == (table["plant.params.me"] > 2.5).sum() >= 1
    assert failed["message"].str.startswith("ZeroDivisionError: boom").all()
    assert (table[table["status"] != "failed"]["status"] == "completed").all()


@pytest.mark.parametrize("workers, backend, mode", [(2, "local", "process"), (2, "local", "thread")])
def test_the_table_does_not_depend_on_workers_or_backend(reference, tmp_path, workers, backend, mode):
    out = tmp_path / "s"
    run_sweep(SPEC, out=out, workers=workers, backend=backend, local_mode=mode)
    assert _strip_wall(out) == _strip_wall(reference[0])


def test_a_local_ray_instance_gives_the_same_table(reference, tmp_path):
    pytest.importorskip("ray")
    out = tmp_path / "s"
    outcome = run_sweep(SPEC, out=out, workers=2, backend="ray")
    assert outcome.counts == {"completed": 6, "diverged": 6}
    assert _strip_wall(out) == _strip_wall(reference[0])


def test_load_sweep_and_parquet_hold_the_csv(reference):
    pd = pytest.importorskip("pandas")
    pytest.importorskip("pyarrow")
    out, _ = reference
    df = load_sweep(out)
    pq = pd.read_parquet(out / "results.parquet")
    assert list(df.columns) == list(pq.columns) == list(_rows(out)[0])
    assert len(df) == 12 and df["run"].tolist() == list(range(12))
    assert np.array_equal(df["rms_error_tail.1"].to_numpy(), pq["rms_error_tail.1"].to_numpy(), equal_nan=True)
    assert df.loc[0, "rms_error_tail.1"] == float(_rows(out)[0]["rms_error_tail.1"])


def test_per_run_folders_hold_config_metrics_and_series(tmp_path):
    spec = {**SPEC, "grid": {"sim.divergence_bound": [1.0e6]}, "samples": {"n": 2, "seed": 1}, "per_run_folders": True}
    run_sweep(spec, out=tmp_path / "s", workers=1)
    folders = sorted(p.name for p in (tmp_path / "s" / "runs").iterdir())
    assert folders == ["000000", "000001"]
    m = json.loads((tmp_path / "s" / "runs" / "000001" / "metrics.json").read_text())
    assert m["rms_error_tail"][0] == float(_rows(tmp_path / "s")[1]["rms_error_tail.1"])
    with np.load(tmp_path / "s" / "runs" / "000001" / "timeseries.npz") as z:
        assert z["e"].shape == (1000, 2)


LONG = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=8.0"],
        "samples": {"n": 24, "seed": 9, "plant.params.me": {"uniform": [1.0, 4.0]}}}


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_keeps_finished_rows_and_resume_completes_the_same_table(tmp_path, sig):
    spec = tmp_path / "long.yaml"
    spec.write_text(yaml.safe_dump(LONG))
    out = tmp_path / "s"
    proc = subprocess.Popen([sys.executable, "-m", "fuzzy_mujoco", "sweep", str(spec), "--out", str(out),
                             "--workers", "2", "--quiet"], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline:  # wait until a few rows are in, then interrupt as a terminal would
        if (out / "results.csv").is_file() and len((out / "results.csv").read_text().splitlines()) >= 4:
            break
        time.sleep(0.05)
    os.kill(proc.pid, sig)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 4, err
    partial = _rows(out)
    assert 3 <= len(partial) < 24 and len({r["run"] for r in partial}) == len(partial)
    outcome = run_sweep(resume=out, workers=2, local_mode="thread")
    assert outcome.exit_code == 0 and outcome.ran == 24 - len(partial)
    whole = tmp_path / "whole"
    run_sweep(LONG, out=whole, workers=2, local_mode="thread")
    assert _strip_wall(out) == _strip_wall(whole)
    # resuming a finished sweep runs nothing and changes nothing
    again = run_sweep(resume=out, workers=1)
    assert again.ran == 0 and _strip_wall(out) == _strip_wall(whole)


def test_resume_refuses_a_different_spec(reference, tmp_path):
    from fuzzy_mujoco.errors import FuzzyMujocoError

    with pytest.raises(FuzzyMujocoError, match="is not the spec this sweep was started with"):
        run_sweep({**SPEC, "samples": {**SPEC["samples"], "n": 4}}, resume=reference[0], workers=1)


def test_the_cli_summary_ranks_runs_and_exit_3_says_some_diverged(tmp_path, capsys):
    from fuzzy_mujoco.cli.main import main

    spec = tmp_path / "s.yaml"
    spec.write_text(yaml.safe_dump({**SPEC, "overrides": ["sim.duration=0.3"]}))
    code = main(["sweep", str(spec), "--out", str(tmp_path / "o"), "--workers", "1", "--rank-by", "iae.2"])
    out = capsys.readouterr().out.splitlines()
    assert code == 3
    assert out[0] == f"sweep {tmp_path / 'o'}: 12/12 runs (6 completed, 6 diverged) in " + out[0].split(" in ")[-1]
    best = out[out.index("best by iae.2:") + 1: out.index("worst by iae.2:")]
    done = [r for r in _rows(tmp_path / "o") if r["status"] == "completed"]  # a diverged run's iae is partial
    rows = sorted(done, key=lambda r: (float(r["iae.2"]), int(r["run"])))
    assert [ln.split(":")[0].strip() for ln in best] == [f"run {r['run']}" for r in rows[:3]]


def test_a_symlink_planted_as_the_table_is_refused(tmp_path):
    from fuzzy_mujoco.errors import FuzzyMujocoError
    from fuzzy_mujoco.study.results import ResultsTable

    target = tmp_path / "victim.txt"
    target.write_text("keep")
    folder = tmp_path / "s"
    folder.mkdir()
    (folder / "results.csv").symlink_to(target)
    with pytest.raises(FuzzyMujocoError, match="is a symlink; refusing"):
        ResultsTable(folder, ["sim.duration"])  # what --resume DIR opens first
    assert target.read_text() == "keep"
