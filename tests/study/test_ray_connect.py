"""Ctrl-C (and SIGTERM) while a sweep connects to a silent Ray address, and the connection's time bound.

The address is a loopback socket that accepts every connection and never says anything: the sweep's
reachability probe succeeds, then Ray's own connection blocks in C++ (gRPC retries, ~40 s before
issue 20). The sweep must end promptly on a signal, with the documented exit code for "stopped"
(docs/cli.md: 4), one line on stderr naming the address typed, no folder, and no process left behind;
without a signal it must give up after ``RAY_CONNECT_S`` with exit 2.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import threading
import time
from pathlib import Path

import pytest
import yaml

SPEC = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.05"], "samples": {"n": 2, "seed": 1}}


class SilentServer:
    """A loopback TCP server that accepts connections, records when, and never sends a byte."""

    def __init__(self) -> None:
        self.sock = socket.socket()
        self.sock.bind(("127.0.0.1", 0))
        self.sock.listen(64)
        self.port = self.sock.getsockname()[1]
        self.accepted: list[socket.socket] = []
        threading.Thread(target=self._accept, daemon=True).start()

    def _accept(self) -> None:
        while True:
            try:
                conn, _ = self.sock.accept()
            except OSError:
                return
            self.accepted.append(conn)

    def wait_for(self, n: int, timeout: float) -> bool:
        deadline = time.monotonic() + timeout
        while len(self.accepted) < n and time.monotonic() < deadline:
            time.sleep(0.02)
        return len(self.accepted) >= n

    def close(self) -> None:
        self.sock.close()
        for c in self.accepted:
            c.close()


@pytest.fixture
def silent():
    pytest.importorskip("ray")
    server = SilentServer()
    yield server
    server.close()


def _in_session(sid: int) -> list[int]:
    """The live processes of session ``sid`` (what a sweep started in its own session left behind)."""
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[3]) == sid and fields[0] != "Z":
            out.append(int(stat.parent.name))
    return out


def _sweep(tmp_path: Path, port: int, code: str | None = None) -> subprocess.Popen:
    spec = tmp_path / "s.yaml"
    spec.write_text(yaml.safe_dump(SPEC))
    args = ["sweep", str(spec), "--backend", "ray", "--ray-address", f"127.0.0.1:{port}", "--out", "o/s"]
    cmd = [sys.executable, "-m", "fuzzy_mujoco", *args]
    if code is not None:  # a changed module constant, then the CLI
        cmd = [
            sys.executable,
            "-c",
            f"{code}\nfrom fuzzy_mujoco.cli.main import main\nraise SystemExit(main({args!r}))",
        ]
    env = {**os.environ, "RAY_USAGE_STATS_ENABLED": "0"}
    return subprocess.Popen(cmd, cwd=tmp_path, env=env, stderr=subprocess.PIPE, text=True, start_new_session=True)


@pytest.mark.skipif(not Path("/proc/self/stat").exists(), reason="reads sessions from Linux's /proc")
@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM], ids=["SIGINT", "SIGTERM"])
def test_a_signal_during_a_silent_ray_connect_ends_the_sweep_at_once_naming_the_address(silent, tmp_path, sig):
    proc = _sweep(tmp_path, silent.port)
    try:
        # connection 1 is the sweep's own reachability probe; connection 2 is Ray's, which then hangs
        assert silent.wait_for(2, 60), "the sweep never tried to connect"
        time.sleep(1.0)
        assert proc.poll() is None  # still connecting: the signal arrives mid-connect
        t0 = time.monotonic()
        os.kill(proc.pid, sig)
        _, err = proc.communicate(timeout=30)
        waited = time.monotonic() - t0
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 4, err  # docs/cli.md: 4, stopped before the end (SIGINT/SIGTERM)
    assert waited < 5.0
    assert err.splitlines() == [
        f"fuzzy-mujoco: interrupted: --ray-address 127.0.0.1:{silent.port}: stopped while connecting to Ray; "
        "nothing was written"
    ]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]  # no folder, not even its parent
    deadline = time.monotonic() + 5
    while _in_session(proc.pid) and time.monotonic() < deadline:
        time.sleep(0.05)
    assert _in_session(proc.pid) == []  # no Ray process or worker left running


def test_a_silent_ray_address_gives_up_after_the_connect_bound_with_exit_2(silent, tmp_path):
    proc = _sweep(tmp_path, silent.port, "from fuzzy_mujoco.study import backends\nbackends.RAY_CONNECT_S = 2.0")
    t0 = time.monotonic()
    try:
        _, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    assert proc.returncode == 2, err
    assert time.monotonic() - t0 < 2.0 + 20.0  # the bound plus the imports (Ray alone kept it ~40 s before)
    assert (
        err.splitlines()[-1]
        == f"fuzzy-mujoco: error: --ray-address 127.0.0.1:{silent.port}: Ray did not connect within 2 s"
    )
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]
