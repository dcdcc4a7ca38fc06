"""The command line as the tests drive it: ``python -m fuzzy_mujoco ARGS`` in a child process, and its checks.

Not a test module. ``cli(...)`` is the one subprocess helper of the suite (tests that need a different
interpreter flag or a ``Popen`` build their own command line).
"""

from __future__ import annotations

import os
import socket
import subprocess
import sys
from collections.abc import Mapping
from pathlib import Path

QUICK = ["--set", "sim.duration=0.05"]
"""A run short enough for a test of the command line, not of the physics."""

MODULE = [sys.executable, "-m", "fuzzy_mujoco"]
"""The command line of the CLI run as a module of this interpreter."""


def cli(
    *args: str, cwd: str | Path | None = None, env: Mapping[str, str] | None = None, timeout: float = 300
) -> subprocess.CompletedProcess[str]:
    """``python -m fuzzy_mujoco *args`` in a child process, its output captured as text."""
    return subprocess.run([*MODULE, *args], capture_output=True, text=True, cwd=cwd, env=env, timeout=timeout)


def child_env(*paths: str | Path, **extra: str) -> dict[str, str]:
    """This environment for a child Python, with ``paths`` (a plugin's folder, say) and then this process's
    ``sys.path`` as its ``PYTHONPATH``, and ``extra`` variables set."""
    return {**os.environ, "PYTHONPATH": os.pathsep.join([*map(str, paths), *sys.path]), **extra}


def closed_port() -> int:
    """A loopback port with nothing listening (bound, then released)."""
    s = socket.socket()
    s.bind(("127.0.0.1", 0))
    port = s.getsockname()[1]
    s.close()
    return port


def one_error_line(proc: subprocess.CompletedProcess[str]) -> str:
    """The child's one-line error (asserted: no traceback, one line on stderr)."""
    err = proc.stderr.strip()
    assert "Traceback" not in proc.stderr and len(err.splitlines()) == 1, proc.stderr
    return err
