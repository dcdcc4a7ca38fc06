"""The command line as a user meets it: run folders, rerun files, one-line errors and exit codes."""

from __future__ import annotations

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest
import yaml

from fuzzy_mujoco.cli.main import EXIT_CODES, main
from fuzzy_mujoco.config.loader import load_config
from tests.support.cli import QUICK, cli, one_error_line


def test_run_writes_the_run_folder(tmp_path):
    out = tmp_path / "r"
    proc = cli("run", "--set", "sim.duration=2", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    assert sorted(p.name for p in out.iterdir()) == ["config.yaml", "metrics.json", "timeseries.npz"]
    m = json.loads((out / "metrics.json").read_text())
    for key in ("rms_error", "rms_error_tail", "iae", "ise", "max_abs_error_tail", "max_abs_torque",
                "control_energy", "theta_norm_max", "theta_norm_final"):
        assert len(m[key]) == 2, key
    assert m["status"] == "completed" and m["t_end"] == pytest.approx(2.0)
    with np.load(out / "timeseries.npz") as z:
        for key in ("t", "e", "e_dot", "S", "u", "d", "theta_norm"):
            assert z[key].shape[0] == 2000, key
    # the resolved config runs the same experiment
    assert yaml.safe_load((out / "config.yaml").read_text()) == load_config(out / "config.yaml")
    assert load_config(out / "config.yaml") == load_config(overrides=["sim.duration=2"])
    # one summary line naming status, errors and the folder
    lines = proc.stdout.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("completed") and str(out) in lines[0]
    # not a terminal: no progress bar; only the compile notice when this process compiled the chain
    assert [ln for ln in proc.stderr.splitlines() if not ln.startswith("fuzzy-mujoco: compil")] == []


def test_without_out_a_new_unique_folder_under_runs(tmp_path):
    for _ in range(2):
        assert main(["run", "--set", "sim.duration=0.01", "--quiet", "--runs-root", str(tmp_path / "runs")]) == 0
    dirs = list((tmp_path / "runs").iterdir())
    assert len(dirs) == 2 and all((d / "metrics.json").is_file() for d in dirs)


def test_existing_out_is_never_overwritten(tmp_path, capsys):
    out = tmp_path / "r"
    out.mkdir()
    (out / "keep.txt").write_text("x")
    assert main(["run", "--set", "sim.duration=0.01", "--out", str(out)]) == 2
    assert "already exists" in capsys.readouterr().err
    assert [p.name for p in out.iterdir()] == ["keep.txt"]


@pytest.mark.parametrize(
    "content, args, fragment",
    [
        ("sim:\n  timestep: [1,\n", [], "YAML syntax error: line"),
        ("sim:\n  timestepp: 0.001\n", [], "sim.timestepp: unknown key (did you mean 'timestep'?)"),
        ("sim:\n  timestep: fast\n", [], "sim.timestep: expected a finite number"),
        ("sim:\n  timestep: -0.001\n", [], "sim.timestep: expected a positive"),
        ("controller:\n  k1: [1, 2, 3]\n", [], "controller.k1: expected 2 values"),
        ("", ["--set", "sim.duration=-1"], "--set: sim.duration"),
        ("", ["--set", "nonsense"], "--set: expected KEY=VALUE"),
        ("", ["--rerun", "loud"], "--rerun: expected one of"),
        ("", ["--rerun", "save", "extra"], "--rerun: expected one of"),
        ("", ["--bogus"], "unrecognized arguments: --bogus"),
    ],
)
def test_bad_input_is_one_line_exit_2_no_traceback(tmp_path, content, args, fragment):
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(content)
    proc = cli("run", str(cfg), *args, "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    err = proc.stderr.strip()
    assert "Traceback" not in proc.stderr and len(err.splitlines()) == 1, proc.stderr
    assert fragment in err
    if not args:
        assert str(cfg) in err  # names the file
    assert err.startswith("fuzzy-mujoco: error: ")
    assert not (tmp_path / "o").exists()


def test_missing_config_file(tmp_path):
    proc = cli("validate", str(tmp_path / "nope.yaml"))
    assert proc.returncode == 2 and "nope.yaml: file not found" in proc.stderr


def test_validate_prints_the_resolved_config():
    proc = cli("validate")
    assert proc.returncode == 0
    assert yaml.safe_load(proc.stdout) == load_config()


def test_diverged_run_writes_what_it_has(tmp_path):
    out = tmp_path / "d"
    proc = cli("run", "--set", "plant.control_direction=-1", "--set", "sim.divergence_bound=50",
                "--set", "sim.duration=5", "--out", str(out))
    assert proc.returncode == 3, proc.stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "diverged" and 0 < m["t_end"] < 5
    with np.load(out / "timeseries.npz") as z:
        assert 0 < z["t"].shape[0] == z["u"].shape[0] < 5000
    assert proc.stdout.startswith("diverged")


def test_console_script_and_module_agree(tmp_path):
    exe = os.path.join(os.path.dirname(sys.executable), "fuzzy-mujoco")
    if not os.path.exists(exe):
        pytest.fail(f"console script missing at {exe}: install the package (pip install .)")
    for args in (["controllers"], ["configs"], ["validate", "paper/ex1_controller2", "--set", "sim.duration=3"],
                 ["--version"], ["run", "--set", "sim.duration"]):
        script = subprocess.run([exe, *args], capture_output=True, text=True, timeout=60, cwd=tmp_path)
        module = cli(*args, cwd=tmp_path, timeout=60)
        assert (script.returncode, script.stdout, script.stderr) == (module.returncode, module.stdout,
                                                                      module.stderr), args
        assert script.stdout or script.stderr, args
    assert script.returncode == 2 and "expected KEY=VALUE" in script.stderr


def test_installed_package_finds_its_asset_and_default_experiment(tmp_path):
    """From a folder outside the source tree, the installed package (a wheel in CI) must carry
    assets/ and configs/ itself and run the quickstart's default experiment."""
    code = ("import fuzzy_mujoco.io.resources as r; print(r.asset_path('two_link_arm.xml')); "
            "print(r.config_path('paper/ex1_controller1.yaml'))")
    proc = subprocess.run([sys.executable, "-I", "-c", code], capture_output=True, text=True, cwd=tmp_path, timeout=60)
    assert proc.returncode == 0, proc.stderr
    for line in proc.stdout.split():
        assert os.path.isfile(line), line
    exe = os.path.join(os.path.dirname(sys.executable), "fuzzy-mujoco")
    run = subprocess.run([exe, "run", "--set", "sim.duration=0.5", "--quiet"], capture_output=True, text=True,
                         cwd=tmp_path, timeout=120)
    assert run.returncode == 0, run.stderr
    (folder,) = (tmp_path / "runs").iterdir()
    assert json.loads((folder / "metrics.json").read_text())["status"] == "completed"


def test_progress_bar_when_asked(tmp_path):
    proc = cli("run", "--set", "sim.duration=3", "--set", "output.progress=on", "--engine", "reference",
                "--out", str(tmp_path / "p"))
    assert proc.returncode == 0
    # the reference engine reports every 2000 steps: 2000 of 3000, t = 2 of 3 s; the ETA needs two reports
    # (text mode reads the bar's carriage returns as newlines)
    assert "\n[####################..........]  66.7%  t = 2/3 s  ETA --\033[K" in proc.stderr
    assert proc.stderr.endswith("\n\033[K")  # the bar is erased before the summary line


# 3. half-made run folders -------------------------------------------------------------------------------
LATE_ERROR = textwrap.dedent("""
    import sys
    import fuzzy_mujoco.sim.engine as engine
    from fuzzy_mujoco.errors import ConfigError
    from fuzzy_mujoco.cli.main import main

    def late(cfg, **kwargs):  # an error only the engine finds, after the config validated
        raise ConfigError("the compiled engine does not support this run", key="sim.engine")

    engine.run = late
    sys.exit(main(sys.argv[1:]))
""")


def test_a_late_config_error_leaves_no_folder_and_a_retry_works(tmp_path):
    out = tmp_path / "deep" / "X"
    proc = subprocess.run([sys.executable, "-c", LATE_ERROR, "run", *QUICK, "--rerun", "save", "--out", str(out)],
                          capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2
    assert one_error_line(proc) == "fuzzy-mujoco: error: sim.engine: the compiled engine does not support this run"
    assert list(tmp_path.iterdir()) == []  # not X, not deep/, not a staging folder
    retry = cli("run", *QUICK, "--out", str(out))
    assert retry.returncode == 0, retry.stderr
    assert sorted(p.name for p in out.iterdir()) == ["config.yaml", "metrics.json", "timeseries.npz"]
    assert [p.name for p in (tmp_path / "deep").iterdir()] == ["X"]


@pytest.mark.parametrize("command", [[], ["run"], ["validate"], ["configs"], ["controllers"], ["view"], ["plot"]])
def test_help_texts_are_whole_and_name_no_work_items(command, capsys):
    assert main([*command, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: fuzzy-mujoco")
    for word in ("issue", "TODO", "TBD", "XXX", "work item"):
        assert word not in out
    assert out.count("(") == out.count(")") and out.count("[") == out.count("]")  # nothing cut off mid-phrase


def test_configs_lists_the_packaged_experiments():
    proc = cli("configs", cwd="/")
    assert proc.returncode == 0
    lines = proc.stdout.splitlines()
    assert len([ln for ln in lines if ln.startswith("paper/")]) == 6  # and e.g. robust/*_long beside them
    assert lines[2].split() == ["paper/ex1_controller3", "Example", "1,", "Section", "5.1(c),", "Fig.", "4",
                                "plant", "arm", "controller", "nussbaum", "dt", "=", "0.0002", "s"]


def test_packaged_name_runs_from_any_folder(tmp_path):
    proc = cli("run", "paper/ex2_controller1", *QUICK, "--quiet", "--out", "o", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "type: academic" in (tmp_path / "o" / "config.yaml").read_text()


def test_exit_codes_are_documented():
    import importlib

    main_mod = importlib.import_module("fuzzy_mujoco.cli.main")

    assert EXIT_CODES == (0, 1, 2, 3, 4, 5)
    for code, word in ((0, "completed"), (2, "bad input"), (3, "diverged"), (4, "interrupted"), (5, "environment")):
        assert f"{code} " in main_mod.__doc__ and word in main_mod.__doc__
