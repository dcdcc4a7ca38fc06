"""``--rerun connect|spawn`` and ``view`` without a viewer or a display: one line, the documented exit code."""

from __future__ import annotations

import os

from fuzzy_mujoco.cli.main import main
from tests.support.cli import QUICK, cli, closed_port, one_error_line


# 1. --rerun connect with no viewer listening ------------------------------------------------------------
def test_connect_to_a_closed_port_fails_before_the_run_in_one_line(tmp_path):
    port = closed_port()
    # timeout: the old behaviour (a 12-18 s gRPC wait) fails here by TimeoutExpired
    proc = cli(
        "run",
        *QUICK,
        "--rerun",
        "connect",
        f"rerun+http://127.0.0.1:{port}/proxy",
        "--out",
        str(tmp_path / "c"),
        timeout=10,
    )
    assert proc.returncode == 2
    err = one_error_line(proc)
    assert f"no rerun viewer is listening at 127.0.0.1:{port}" in err and "--rerun-fallback save" in err
    assert not (tmp_path / "c").exists() and not list(tmp_path.iterdir())


def test_connect_fallback_save_goes_on_and_saves_the_recording(tmp_path):
    port = closed_port()
    proc = cli(
        "run",
        *QUICK,
        "--rerun",
        "connect",
        "--rerun-url",
        f"rerun+http://127.0.0.1:{port}/proxy",
        "--rerun-fallback",
        "save",
        "--out",
        str(tmp_path / "c"),
        timeout=60,
    )
    assert proc.returncode == 0, proc.stderr
    assert "Traceback" not in proc.stderr
    assert (
        f"no rerun viewer is listening at 127.0.0.1:{port}; --rerun-fallback save: saving run.rrd instead"
        in proc.stderr
    )
    assert (tmp_path / "c" / "run.rrd").stat().st_size > 0
    assert "output: {rerun: save" in (tmp_path / "c" / "config.yaml").read_text()
    assert proc.stdout.startswith("completed")


# 2. view without a display ------------------------------------------------------------------------------
def test_view_without_a_display_is_one_line_and_exit_5(tmp_path):
    run_dir = tmp_path / "r"
    run_dir.mkdir()
    (run_dir / "run.rrd").write_bytes(b"not really a recording")
    env = {k: v for k, v in os.environ.items() if k not in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET")}
    proc = cli("view", str(run_dir), env=env, timeout=30)
    assert proc.returncode == 5
    err = one_error_line(proc)
    assert err.startswith("fuzzy-mujoco: error: view: no display") and "fuzzy-mujoco plot" in err
    assert "scripts/screenshot.py" in err


def test_spawn_without_a_display_fails_or_falls_back(tmp_path, monkeypatch, capsys):
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(k, raising=False)
    assert main(["run", *QUICK, "--quiet", "--rerun", "spawn", "--out", str(tmp_path / "s")]) == 5
    assert "--rerun spawn: no display" in capsys.readouterr().err and not (tmp_path / "s").exists()
    assert (
        main(["run", *QUICK, "--quiet", "--rerun", "spawn", "--rerun-fallback", "save", "--out", str(tmp_path / "s")])
        == 0
    )
    assert (tmp_path / "s" / "run.rrd").is_file()
