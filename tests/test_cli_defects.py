"""Issue 12's defects, each reproduced as a user meets it (a subprocess where the CLI is involved).

Each test failed on main at f77f110: the connect waited ~13 s and exited 1 with a Rust/Python error; ``view``
printed rerun's log and a winit error and exited 1; a late config error left ``X/config.yaml``; a 5 N·m torque
limit said "completed"; MuJoCo dropped ``MUJOCO_LOG.TXT`` in the working folder; ``--set KEY VALUE`` said
"file not found"; the academic plant's summary said "rad".
"""

from __future__ import annotations

import io
import json
import math
import os
import socket
import subprocess
import sys
import textwrap

import pytest

from fuzzy_mujoco.cli.main import EXIT_CODES, Progress, main

QUICK = ["--set", "sim.duration=0.05"]


def _cli(*args, cwd=None, env=None, timeout=120):
    return subprocess.run([sys.executable, "-m", "fuzzy_mujoco", *args], capture_output=True, text=True,
                          cwd=cwd, env=env, timeout=timeout)


def _closed_port() -> int:
    """A loopback port with nothing listening (bound, then released)."""
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def _one_error_line(proc) -> str:
    err = proc.stderr.strip()
    assert "Traceback" not in proc.stderr and len(err.splitlines()) == 1, proc.stderr
    return err


# 1. --rerun connect with no viewer listening ------------------------------------------------------------
def test_connect_to_a_closed_port_fails_before_the_run_in_one_line(tmp_path):
    port = _closed_port()
    # timeout: the old behaviour (a 12-18 s gRPC wait) fails here by TimeoutExpired
    proc = _cli("run", *QUICK, "--rerun", "connect", f"rerun+http://127.0.0.1:{port}/proxy",
                "--out", str(tmp_path / "c"), timeout=10)
    assert proc.returncode == 2
    err = _one_error_line(proc)
    assert f"no rerun viewer is listening at 127.0.0.1:{port}" in err and "--rerun-fallback save" in err
    assert not (tmp_path / "c").exists() and not list(tmp_path.iterdir())


def test_connect_fallback_save_goes_on_and_saves_the_recording(tmp_path):
    port = _closed_port()
    proc = _cli("run", *QUICK, "--rerun", "connect", "--rerun-url", f"rerun+http://127.0.0.1:{port}/proxy",
                "--rerun-fallback", "save", "--out", str(tmp_path / "c"), timeout=60)
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert f"no rerun viewer is listening at 127.0.0.1:{port}; --rerun-fallback save: saving run.rrd instead" \
        in proc.stderr
    assert (tmp_path / "c" / "run.rrd").stat().st_size > 0
    assert "output: {rerun: save" in (tmp_path / "c" / "config.yaml").read_text()
    assert proc.stdout.startswith("completed")


# 2. view without a display ------------------------------------------------------------------------------
def test_view_without_a_display_is_one_line_and_exit_5(tmp_path):
    run_dir = tmp_path / "r"
    run_dir.mkdir()
    (run_dir / "run.rrd").write_bytes(b"not really a recording")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    proc = _cli("view", str(run_dir), env=env, timeout=30)
    assert proc.returncode == 5
    err = _one_error_line(proc)
    assert err.startswith("fuzzy-mujoco: error: view: no display") and "fuzzy-mujoco plot" in err
    assert "scripts/screenshot.py" in err


def test_spawn_without_a_display_fails_or_falls_back(tmp_path, monkeypatch, capsys):
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(k, raising=False)
    assert main(["run", *QUICK, "--quiet", "--rerun", "spawn", "--out", str(tmp_path / "s")]) == 5
    assert "--rerun spawn: no display" in capsys.readouterr().err and not (tmp_path / "s").exists()
    assert main(["run", *QUICK, "--quiet", "--rerun", "spawn", "--rerun-fallback", "save",
                 "--out", str(tmp_path / "s")]) == 0
    assert (tmp_path / "s" / "run.rrd").is_file()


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
    assert _one_error_line(proc) == "fuzzy-mujoco: error: sim.engine: the compiled engine does not support this run"
    assert list(tmp_path.iterdir()) == []  # not X, not deep/, not a staging folder
    retry = _cli("run", *QUICK, "--out", str(out))
    assert retry.returncode == 0, retry.stderr
    assert sorted(p.name for p in out.iterdir()) == ["config.yaml", "metrics.json", "timeseries.npz"]
    assert [p.name for p in (tmp_path / "deep").iterdir()] == ["X"]


# 5. "completed" when not tracking -----------------------------------------------------------------------
def test_a_5_nm_torque_limit_reports_not_tracking(tmp_path):
    proc = _cli("run", "--set", "sim.duration=8", "--set", "sim.torque_limit=5", "--out", str(tmp_path / "t"))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("completed, not tracking: ")
    m = json.loads((tmp_path / "t" / "metrics.json").read_text())
    assert m["tracking"] is False and m["tracking_tolerance"] == 0.05
    assert max(m["rms_error_tail"]) > 0.05  # the verdict follows from the documented rule
    assert max(m["max_abs_torque"]) <= 5.0 + 1e-12


def test_the_paper_run_tracks_and_the_tolerance_is_read_from_the_config(tmp_path, monkeypatch):
    from fuzzy_mujoco.io import metrics as metrics_mod

    m = metrics_mod.tracking_verdict({"status": "completed", "rms_error_tail": [0.01, 0.04]}, 0.05)
    assert m == {"tracking": True, "tracking_tolerance": 0.05}
    assert not metrics_mod.tracking_verdict({"status": "completed", "rms_error_tail": [0.01, 0.06]})["tracking"]
    assert not metrics_mod.tracking_verdict({"status": "diverged", "rms_error_tail": [0.0, 0.0]})["tracking"]
    assert not metrics_mod.tracking_verdict({"status": "completed", "rms_error_tail": [None, 0.0]})["tracking"]


# 6. progress bar: fraction, simulated time, ETA; notices above it ---------------------------------------
def test_progress_line_shows_fraction_simulated_time_and_eta():
    clock = iter([10.0, 12.0, 14.0]).__next__
    stream = io.StringIO()
    p = Progress(True, 20.0, clock=clock, stream=stream)
    assert p.line(0.1) == "[###...........................]  10.0%  t = 2/20 s  ETA --"
    # 0.2 of the run in 2 s since the first update -> 10 s per run -> 0.7 left = 7 s
    assert p.line(0.3) == "[#########.....................]  30.0%  t = 6/20 s  ETA 7.0 s"
    p(0.5)  # 0.4 in 4 s -> 0.5 left = 5 s
    assert stream.getvalue() == "\r[###############...............]  50.0%  t = 10/20 s  ETA 5.0 s\033[K"


def test_notices_come_before_the_bar_on_stderr(tmp_path, monkeypatch, capsys):
    import fuzzy_mujoco.sim.engine as engine

    real = engine.run

    def with_notice(cfg, *, notice=None, progress=None, **kwargs):
        notice("compiling the kernels (once)")
        return real(cfg, progress=progress, **kwargs)

    monkeypatch.setattr(engine, "run", with_notice)
    # 2500 steps: the engine reports progress at its 2000-step chunk boundary
    assert main(["run", "--set", "sim.duration=2.5", "--set", "output.progress=on", "--out", str(tmp_path / "n")]) == 0
    err = capsys.readouterr().err
    assert err.startswith("fuzzy-mujoco: compiling the kernels (once)\n")
    assert "  80.0%  t = 2/2.5 s  ETA --" in err and err.index("compiling") < err.index("[")


# 7. MuJoCo's warnings: no MUJOCO_LOG.TXT, the message in the run's log -----------------------------------
@pytest.mark.parametrize("engine", ["reference", "compiled"])
def test_a_diverging_academic_run_drops_no_mujoco_log(tmp_path, engine):
    proc = _cli("run", "--set", "plant.type=academic", "--set", "plant.control_direction=-1",
                "--set", "sim.duration=1", "--set", "sim.divergence_bound=1e300", "--engine", engine,
                "--out", "d", cwd=tmp_path)
    assert proc.returncode == 3, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]  # no MUJOCO_LOG.TXT
    assert "WARNING" not in proc.stdout and "Traceback" not in proc.stderr
    m = json.loads((tmp_path / "d" / "metrics.json").read_text())
    assert m["status"] == "diverged" and any("Nan, Inf or huge value" in w for w in m["mujoco_warnings"])
    assert "fuzzy-mujoco: MuJoCo: Nan, Inf or huge value" in proc.stderr
    # the academic plant's own units, not the arm's rad
    assert " rad" not in proc.stdout and "N·m" not in proc.stdout and "a.u." in proc.stdout


# Also: --set without '=', config warnings, help texts ----------------------------------------------------
def test_set_without_equals_says_so_not_file_not_found(tmp_path):
    proc = _cli("run", "--set", "sim.duration", "5", "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    err = _one_error_line(proc)
    assert "expected KEY=VALUE, got 'sim.duration' (no '=')" in err and "file not found" not in err


def test_config_warnings_go_to_stderr(tmp_path, monkeypatch, capsys):
    from fuzzy_mujoco.config import loader

    monkeypatch.setattr(loader, "config_warnings", lambda cfg: ["sim.timestep: 0.001 s is unsafe for nussbaum"],
                        raising=False)
    assert main(["run", *QUICK, "--quiet", "--out", str(tmp_path / "w")]) == 0
    assert "fuzzy-mujoco: warning: sim.timestep: 0.001 s is unsafe for nussbaum\n" in capsys.readouterr().err
    assert main(["validate", *QUICK]) == 0
    assert "fuzzy-mujoco: warning: sim.timestep" in capsys.readouterr().err


@pytest.mark.parametrize("command", [[], ["run"], ["validate"], ["configs"], ["controllers"], ["view"], ["plot"]])
def test_help_texts_are_whole_and_name_no_work_items(command, capsys):
    assert main([*command, "--help"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("usage: fuzzy-mujoco")
    for word in ("issue", "TODO", "TBD", "XXX", "work item"):
        assert word not in out
    assert out.count("(") == out.count(")") and out.count("[") == out.count("]")  # nothing cut off mid-phrase


def test_configs_lists_the_packaged_experiments():
    proc = _cli("configs", cwd="/")
    assert proc.returncode == 0
    lines = proc.stdout.splitlines()
    assert len([ln for ln in lines if ln.startswith("paper/")]) == 6  # and e.g. robust/*_long beside them
    assert lines[2].split() == ["paper/ex1_controller3", "Example", "1,", "Section", "5.1(c),", "Fig.", "4",
                                "plant", "arm", "controller", "nussbaum", "dt", "=", "0.0002", "s"]


def test_packaged_name_runs_from_any_folder(tmp_path):
    proc = _cli("run", "paper/ex2_controller1", *QUICK, "--quiet", "--out", "o", cwd=tmp_path)
    assert proc.returncode == 0, proc.stderr
    assert "type: academic" in (tmp_path / "o" / "config.yaml").read_text()


def test_exit_codes_are_documented():
    import importlib

    main_mod = importlib.import_module("fuzzy_mujoco.cli.main")

    assert EXIT_CODES == (0, 1, 2, 3, 4, 5)
    for code, word in ((0, "completed"), (2, "bad input"), (3, "diverged"), (4, "interrupted"), (5, "environment")):
        assert f"{code} " in main_mod.__doc__ and word in main_mod.__doc__


def test_five_of_the_six_paper_experiments_track_at_the_default_tolerance():
    """The golden metrics of Figs. 2-7 (tests/golden) against the documented verdict. Over a whole period of
    y_d = sin t (issue 16's tail window, 13.72-20 s), Example 1 with controller 2 reads tail RMS e1 =
    0.0558 rad > 0.05: it does not track (the 15-20 s window, 0.80 of a period, read 0.0448)."""
    from pathlib import Path

    from fuzzy_mujoco.io.metrics import TRACKING_TOLERANCE, tracking_verdict

    files = sorted((Path(__file__).parent / "golden").glob("*.metrics.json"))
    assert len(files) == 6
    for f in files:
        m = json.loads(f.read_text())
        want = f.name != "ex1_controller2.metrics.json"
        assert tracking_verdict(m, TRACKING_TOLERANCE)["tracking"] is want, f.name
        assert m["tracking"] is want
        assert m["tail_window"][1] == 20.0 and abs(m["tail_window"][0] - (20.0 - 2 * math.pi)) < 1e-3, f.name
