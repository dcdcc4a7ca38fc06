"""Messages and the public API: config warnings as ConfigWarning, API words in API errors, fm.sweep typed
like fm.run with a SweepResult, and the CLI's hints (a --set split by the shell, packaged studies, plot of
a sweep folder or of a run without series, the reference file tried, --quiet's run folder)."""

from __future__ import annotations

import csv
import inspect
import json
import warnings

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.cli.main import main
from fuzzy_mujoco.config.loader import dump_config, load_config

UNSTABLE = "sim.timestep=0.01"  # above controller 1's largest stable step on the arm


def test_load_config_warns_through_python_warnings_at_the_callers_line():
    with pytest.warns(fm.ConfigWarning, match="largest stable step") as caught:
        fm.load_config(None, [UNSTABLE])
    assert caught[0].filename == __file__  # attributed to this line, not to the package


def test_run_without_notice_keeps_the_unstable_step_warning():
    with pytest.warns(fm.ConfigWarning, match="sim.timestep: 0.01 s is above"):
        r = fm.run(None, [UNSTABLE, "sim.duration=0.02"])
    assert r.status in ("completed", "diverged")
    seen = []
    with warnings.catch_warnings():
        warnings.simplefilter("error", fm.ConfigWarning)  # with a notice, no Python warning at all
        fm.run(None, [UNSTABLE, "sim.duration=0.02"], notice=seen.append)
    assert any("largest stable step" in s for s in seen)


def test_api_errors_speak_api_words_and_the_cli_keeps_its_flags(tmp_path, capsys):
    with pytest.raises(fm.ConfigError) as exc:
        fm.load_config(None, ["sim.duration"])
    assert str(exc.value).startswith("overrides: ") and "overrides=['sim.duration=5']" in str(exc.value)
    assert "--set" not in str(exc.value)
    (tmp_path / "taken").mkdir()
    with pytest.raises(fm.FuzzyMujocoError) as exc:
        fm.run(None, ["sim.duration=0.01"], out=tmp_path / "taken")
    assert f"out={tmp_path / 'taken'}: already exists" in str(exc.value) and "--out" not in str(exc.value)
    with pytest.raises(fm.FuzzyMujocoError, match=r"^a sweep needs SPEC.yaml \(or resume=DIR\)"):
        fm.sweep()
    (tmp_path / "file").write_text("")
    with pytest.raises(fm.FuzzyMujocoError, match=r"^out=.*file: is not a folder$"):
        fm.compare([tmp_path], out=tmp_path / "file")
    assert main(["validate", "--set", "sim.duration"]) == 2
    assert "--set: expected KEY=VALUE" in capsys.readouterr().err


def test_sweep_is_typed_like_run_and_returns_a_result(tmp_path):
    params = inspect.signature(fm.sweep).parameters
    assert list(params)[:2] == ["spec", "overrides"] and params["out"].kind is inspect.Parameter.KEYWORD_ONLY
    spec = {"base": "paper/ex1_controller1", "grid": {"controller.k0": [0.1, 0.2]}}
    res = fm.sweep(spec, overrides=["sim.duration=0.02"], out=tmp_path / "s", workers=1)
    assert isinstance(res, fm.SweepResult) and len(res) == 2 and res.n_runs == 2
    assert [r["t_end"] for r in res] == [pytest.approx(0.02)] * 2  # the override reached every run
    best = min(res.rows, key=lambda r: r["rms_error_tail.1"])
    assert res.best() is best and res.best("rms_error_tail.1", mode="max") is not best
    assert res.failed() == [] and res.counts == {"completed": 2}
    pytest.importorskip("pandas")
    assert res.to_pandas().shape[0] == 2 and fm.load_sweep(tmp_path / "s").shape[0] == 2


def test_sweep_result_best_leaves_out_runs_that_did_not_complete(tmp_path):
    folder = tmp_path / "sw"
    folder.mkdir()
    rows = [("0", "completed", "0.5"), ("1", "diverged", "0.001"), ("2", "completed", "0.2"), ("3", "failed", "")]
    with open(folder / "results.csv", "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(["run", "status", "rms_error_tail.1"])
        w.writerows(rows)
    res = fm.SweepResult.load(folder)
    assert res.best()["run"] == 2  # the diverged run's 0.001 covers only the time it reached
    assert [r["run"] for r in res.failed()] == [1, 3]
    with pytest.raises(fm.FuzzyMujocoError, match="not a column"):
        res.best("iae.1")


def test_a_set_value_split_by_the_shell_gets_a_quoting_hint(capsys):
    assert main(["run", "--set", "controller.k1=[0.5,", "0.5]"]) == 2
    err = capsys.readouterr().err
    assert "Quote it: --set 'controller.k1=[0.5, 0.5]'" in err and "file not found" not in err


def test_packaged_studies_are_listed_and_suggested(tmp_path, monkeypatch, capsys):
    assert main(["configs", "--studies"]) == 0
    out = capsys.readouterr().out
    assert "studies/timestep" in out and "studies/gain_sensitivity" in out
    assert ("studies/timestep", "the six Section 5 experiments at ten physics steps") in fm.list_studies()
    monkeypatch.chdir(tmp_path)  # a path into the source tree does not exist here
    assert main(["sweep", "fuzzy_mujoco/configs/studies/timestep.yaml"]) == 2
    assert "use studies/timestep (from any folder" in capsys.readouterr().err


def test_plot_of_a_sweep_folder_suggests_compare(tmp_path, capsys):
    (tmp_path / "results.csv").write_text("run,status\n0,completed\n")
    assert main(["plot", str(tmp_path)]) == 2
    assert f"compare it: fuzzy-mujoco compare {tmp_path}" in capsys.readouterr().err


def test_plot_of_a_run_without_series_names_the_key(tmp_path, capsys):
    pytest.importorskip("matplotlib")
    (tmp_path / "config.yaml").write_text(dump_config(load_config(None, ["output.timeseries=off"])))
    (tmp_path / "metrics.json").write_text(json.dumps({"status": "completed"}))
    np.savez(tmp_path / "timeseries.npz")
    assert main(["plot", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert "output.timeseries: off" in err and "--set output.timeseries=full" in err


def test_a_missing_reference_file_names_the_path_tried(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    assert main(["validate", "--set", "reference.type=file", "--set", "reference.file=nope.csv"]) == 2
    assert f"(tried {tmp_path / 'nope.csv'})" in capsys.readouterr().err


def test_quiet_still_prints_the_run_folder(tmp_path, capsys):
    out = tmp_path / "q"
    assert main(["run", "--set", "sim.duration=0.01", "--out", str(out), "--quiet"]) == 0
    assert capsys.readouterr().out.strip() == str(out)


def test_fm_compare_stays_a_function_after_its_module_is_imported():
    import subprocess
    import sys

    code = "import fuzzy_mujoco.study.compare, fuzzy_mujoco as fm; assert callable(fm.compare), fm.compare"
    subprocess.run([sys.executable, "-c", code], check=True, timeout=60)
