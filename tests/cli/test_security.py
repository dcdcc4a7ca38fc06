"""Issue 13's inputs that cannot hurt: isolated children, loopback sockets, no write through a symlink.

No test here opens a connection to any address other than loopback: the non-loopback cases are refused
before any socket is made, which the tests check by making every socket creation fail.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys

import pytest

from fuzzy_mujoco.cli.main import main
from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io import safe_write
from fuzzy_mujoco.io.run_folder import RunFolder, write_config, write_metrics, write_timeseries
from fuzzy_mujoco.viz import viewer

PLANT = "import pathlib\npathlib.Path({marker!r}).write_text('planted module ran')\nraise SystemExit(7)\n"


def test_the_rrd_writer_child_does_not_import_modules_planted_in_the_working_folder(tmp_path):
    marker = tmp_path / "MARKER"
    for name in ("rerun.py", "numpy.py", "yaml.py"):
        (tmp_path / name).write_text(PLANT.format(marker=str(marker)))
    # -P: the parent starts as the console script does (its own folder, not the cwd, on sys.path)
    proc = subprocess.run([sys.executable, "-P", "-m", "fuzzy_mujoco", "run", "--set", "sim.duration=0.05",
                           "--rerun", "save", "--out", "r"], capture_output=True, text=True, cwd=tmp_path,
                          timeout=120)
    assert not marker.exists(), proc.stderr
    assert proc.returncode == 0, proc.stderr
    assert (tmp_path / "r" / "run.rrd").stat().st_size > 0


def test_the_child_command_is_isolated():
    from fuzzy_mujoco.viz import rrd_writer

    cmd = rrd_writer.child_command()
    assert cmd[:2] == [sys.executable, "-P"]
    env = rrd_writer.child_env()
    entries = env["PYTHONPATH"].split(os.pathsep)
    assert entries[0] == str(rrd_writer.isolated_child.PACKAGE_ROOT) and all(os.path.isabs(p) for p in entries)


@pytest.mark.parametrize("name", ["config.yaml", "metrics.json", "timeseries.npz"])
def test_a_planted_symlink_in_a_run_folder_is_refused_and_its_target_untouched(tmp_path, name):
    run_dir, outside = tmp_path / "run", tmp_path / "outside.txt"
    run_dir.mkdir()
    outside.write_text("precious")
    (run_dir / name).symlink_to(outside)
    writer = {"config.yaml": lambda: write_config(run_dir, "a: 1\n"),
              "metrics.json": lambda: write_metrics(run_dir, {"status": "completed"}),
              "timeseries.npz": lambda: write_timeseries(run_dir, {"t": [0.0]})}[name]
    with pytest.raises(FuzzyMujocoError, match="is a symlink; refusing to write through it"):
        writer()
    assert outside.read_text() == "precious" and (run_dir / name).is_symlink()
    assert sorted(p.name for p in run_dir.iterdir()) == [name]  # no temporary file left


def test_a_run_folder_that_is_a_symlink_is_refused(tmp_path, capsys):
    target = tmp_path / "elsewhere"
    (tmp_path / "link").symlink_to(target)  # dangling: exists() is False, is_symlink() is True
    assert main(["run", "--quiet", "--set", "sim.duration=0.01", "--out", str(tmp_path / "link")]) == 2
    assert "already exists" in capsys.readouterr().err and not target.exists()


def test_a_failed_write_removes_its_temporary_file(tmp_path, monkeypatch):
    def broken_replace(src, dst):
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(safe_write.os, "replace", broken_replace)
    with pytest.raises(FuzzyMujocoError, match="cannot write: No space left on device"):
        write_metrics(tmp_path, {"status": "completed"})
    assert list(tmp_path.iterdir()) == []


def test_a_discarded_run_folder_leaves_nothing(tmp_path):
    folder = RunFolder(tmp_path / "a" / "b" / "X")
    write_config(folder.path, "a: 1\n")
    assert folder.path.name.startswith(".X.partial-")
    folder.discard()
    assert list(tmp_path.iterdir()) == []


# listening sockets bind to loopback -------------------------------------------------------------------
class _FakeViewer:
    def __init__(self, cmd, **kwargs):
        _FakeViewer.cmd = cmd
        self.returncode = None

    def poll(self):
        return None

    def terminate(self):
        pass


def test_spawn_binds_loopback_unless_asked(monkeypatch):
    monkeypatch.setenv("DISPLAY", ":99")
    listening = iter([False, True, False, True])
    monkeypatch.setattr(viewer, "is_listening", lambda host, port, timeout=1.0: next(listening))
    monkeypatch.setattr(viewer.subprocess, "Popen", _FakeViewer)
    url = viewer.spawn_viewer()
    assert _FakeViewer.cmd[-4:] == ["--bind", "127.0.0.1", "--port", "9876"]
    assert url == "rerun+http://127.0.0.1:9876/proxy"
    viewer.spawn_viewer(bind="0.0.0.0")  # only from the command line: run --bind 0.0.0.0
    assert _FakeViewer.cmd[-4:-2] == ["--bind", "0.0.0.0"]


def test_view_binds_loopback_by_default(tmp_path, monkeypatch):
    import fuzzy_mujoco.cli.inspect as inspect_mod

    monkeypatch.setenv("DISPLAY", ":99")
    (tmp_path / "run.rrd").write_bytes(b"x")
    calls = []
    monkeypatch.setattr(inspect_mod.subprocess, "call", lambda cmd, **kw: calls.append(cmd) or 0)
    assert main(["view", str(tmp_path)]) == 0
    assert main(["view", str(tmp_path), "--bind", "::1", "--port", "9999"]) == 0
    assert calls[0][-5:] == ["--bind", "127.0.0.1", "--port", "9876", str(tmp_path / "run.rrd")]
    assert calls[1][-5:-1] == ["--bind", "::1", "--port", "9999"]


def test_a_viewer_that_fails_is_an_environment_error(tmp_path, monkeypatch, capsys):
    import fuzzy_mujoco.cli.inspect as inspect_mod

    monkeypatch.setenv("DISPLAY", ":99")
    (tmp_path / "run.rrd").write_bytes(b"x")
    monkeypatch.setattr(inspect_mod.subprocess, "call", lambda cmd, **kw: 1)
    assert main(["view", str(tmp_path)]) == 5
    assert "the rerun viewer exited with code 1" in capsys.readouterr().err


# a config file cannot send data off the machine ---------------------------------------------------------
REMOTE = "rerun+http://192.0.2.7:9876/proxy"  # TEST-NET-1: never routed


@pytest.fixture
def no_sockets(monkeypatch):
    import socket

    def refuse(*args, **kwargs):
        raise AssertionError("a test tried to open a socket")

    monkeypatch.setattr(socket, "create_connection", refuse)


def test_a_remote_url_from_a_config_file_is_refused(tmp_path, no_sockets, capsys):
    cfg = tmp_path / "remote.yaml"
    cfg.write_text(f"output:\n  rerun: connect\n  rerun_url: {REMOTE}\n")
    assert main(["validate", str(cfg)]) == 2
    err = capsys.readouterr().err
    assert "is not this machine, and a config file may not send data off it by itself" in err
    assert "--rerun connect URL" in err  # the message says how to do it on purpose
    assert main(["run", str(cfg), "--quiet", "--out", str(tmp_path / "o")]) == 2
    assert not (tmp_path / "o").exists()


def test_a_remote_url_from_the_command_line_is_accepted_by_validate(tmp_path, no_sockets, capsys):
    cfg = tmp_path / "remote.yaml"
    cfg.write_text(f"output:\n  rerun: connect\n  rerun_url: {REMOTE}\n")
    assert main(["validate", str(cfg), "--set", f"output.rerun_url={REMOTE}"]) == 0
    assert REMOTE in capsys.readouterr().out


def test_loopback_names():
    assert all(viewer.is_loopback(h) for h in ("127.0.0.1", "127.3.2.1", "::1", "[::1]", "localhost"))
    assert not any(viewer.is_loopback(h) for h in ("0.0.0.0", "192.0.2.7", "example.org", "::"))
    assert viewer.parse_url("rerun+http://127.0.0.1:1234/proxy") == ("127.0.0.1", 1234)
    assert viewer.parse_url("localhost") == ("localhost", 9876)
    with pytest.raises(FuzzyMujocoError, match="the port is not a number"):
        viewer.parse_url("rerun+http://127.0.0.1:abc/proxy")


def test_load_run_refuses_a_folder_that_is_not_a_run(tmp_path):
    import fuzzy_mujoco as fm

    (tmp_path / "metrics.json").write_text(json.dumps([1, 2]))
    with pytest.raises(FuzzyMujocoError, match="timeseries.npz: missing"):
        fm.load_run(tmp_path)
    with pytest.raises(FuzzyMujocoError, match="no such run folder"):
        fm.load_run(tmp_path / "nope")
