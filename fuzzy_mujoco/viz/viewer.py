"""Where rerun data may go: loopback by default, a quick check before a run, a display check before a viewer.

Policy (issue 12, 13):

* ``--rerun connect URL`` is checked with one TCP connect to the URL's host and port (:data:`CHECK_TIMEOUT`)
  before the run starts, so a viewer that is not listening costs about a second and one line, not a
  12-18 s wait and a traceback.
* Data leave the machine only if the command line (or the Python caller) says so: a non-loopback URL read
  from a config file is refused; the same URL given with ``--rerun-url``, ``--rerun connect URL`` or
  ``--set output.rerun_url=...`` is accepted.
* Every viewer this package starts (``--rerun spawn``, ``view``) binds its gRPC server to ``127.0.0.1``
  unless ``--bind`` names another address.
* Without a display (Linux: neither ``DISPLAY`` nor ``WAYLAND_DISPLAY`` set) no viewer is started; the
  error is an :class:`UnsuitableEnvironment` (exit code 5) suggesting ``plot`` or ``scripts/screenshot.py``.
"""

from __future__ import annotations

import ipaddress
import os
import shutil
import socket
import subprocess  # nosec B404  # starts only the rerun viewer, an argument list without a shell
import sys
import time
from pathlib import Path
from urllib.parse import urlsplit

from fuzzy_mujoco.errors import FuzzyMujocoError

CHECK_TIMEOUT = 1.0  # s, one TCP connect to the viewer before the run
SPAWN_TIMEOUT = 15.0  # s for a spawned viewer to start listening
DEFAULT_PORT = 9876  # rerun's gRPC port
DEFAULT_BIND = "127.0.0.1"
DEFAULT_URL = f"rerun+http://127.0.0.1:{DEFAULT_PORT}/proxy"
FALLBACKS = ("fail", "save")


class UnsuitableEnvironment(FuzzyMujocoError):
    """The machine cannot do what was asked (no display for a viewer); exit code 5."""


def is_loopback(host: str) -> bool:
    """True for ``localhost`` and loopback addresses (127.0.0.0/8, ::1)."""
    if host.lower() in ("localhost", "localhost."):
        return True
    try:
        return ipaddress.ip_address(host.strip("[]")).is_loopback
    except ValueError:
        return False


def parse_url(url: str) -> tuple[str, int]:
    """(host, port) of a rerun gRPC URL such as ``rerun+http://127.0.0.1:9876/proxy``.

    Raises
    ------
    FuzzyMujocoError
        If the URL has no host or its port is not a number.
    """
    parts = urlsplit(url if "://" in url else f"rerun+http://{url}")
    try:
        port = parts.port or DEFAULT_PORT
    except ValueError:
        raise FuzzyMujocoError(f"--rerun-url {url!r}: the port is not a number; expected e.g. {DEFAULT_URL}") from None
    if not parts.hostname:
        raise FuzzyMujocoError(f"--rerun-url {url!r}: no host; expected e.g. {DEFAULT_URL}")
    return parts.hostname, port


def check_url_allowed(url: str, from_command_line: bool) -> None:
    """Refuse a non-loopback URL that came from a config file rather than the command line."""
    host, _ = parse_url(url)
    if not is_loopback(host) and not from_command_line:
        raise FuzzyMujocoError(
            f"output.rerun_url: {url!r} names another machine; a config file cannot send "
            "data off this machine by itself: give the URL on the command line with --rerun-url"
        )


def is_listening(host: str, port: int, timeout: float = CHECK_TIMEOUT) -> bool:
    """One TCP connect to ``host:port`` within ``timeout`` seconds."""
    try:
        with socket.create_connection((host, port), timeout=timeout):
            return True
    except OSError:
        return False


def require_listening(url: str) -> None:
    """FuzzyMujocoError (one line, with the fixes) if nothing accepts a TCP connection at ``url``."""
    host, port = parse_url(url)
    if not is_listening(host, port):
        raise FuzzyMujocoError(
            f"--rerun connect: no rerun viewer is listening at {host}:{port}; start one with "
            f"'rerun --bind 127.0.0.1 --port {port}', or add --rerun-fallback save to run anyway "
            "and save run.rrd"
        )


def has_display() -> bool:
    """Whether a window can open: always on macOS and Windows; on Linux/BSD, ``DISPLAY`` or ``WAYLAND_DISPLAY``."""
    if sys.platform == "darwin" or sys.platform.startswith("win"):
        return True
    return any(os.environ.get(k) for k in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"))


def require_display(what: str) -> None:
    """UnsuitableEnvironment if no window can open (see :func:`has_display`)."""
    if not has_display():
        raise UnsuitableEnvironment(
            f"{what}: no display (DISPLAY and WAYLAND_DISPLAY are unset), so the rerun "
            "viewer cannot open; use 'fuzzy-mujoco plot RUN_DIR' for figures, or "
            "scripts/screenshot.py for a picture of the viewer under xvfb"
        )


def viewer_command() -> list[str]:
    """The bundled viewer: the ``rerun`` executable next to this Python, else on PATH, else ``python -m rerun``."""
    exe = Path(sys.executable).with_name("rerun")
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun"]


def spawn_viewer(bind: str = DEFAULT_BIND, port: int = DEFAULT_PORT) -> str:
    """Start the bundled viewer listening on ``bind:port`` (or use one already there); return its URL.

    Raises
    ------
    UnsuitableEnvironment
        Without a display.
    FuzzyMujocoError
        If the viewer cannot be started or does not listen within :data:`SPAWN_TIMEOUT`.
    """
    require_display("--rerun spawn")
    host = "127.0.0.1" if bind in ("0.0.0.0", "::", "") else bind  # nosec B104  # maps a wildcard bind to loopback for the URL we connect to
    url = f"rerun+http://{host}:{port}/proxy"
    if is_listening(host, port):
        return url  # a viewer is already there, as rerun's own spawn does
    cmd = [*viewer_command(), "--bind", bind, "--port", str(port)]
    try:
        proc = subprocess.Popen(
            cmd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,  # nosec B603  # fixed argv (viewer binary, --bind, --port ints), no shell
            start_new_session=True,
        )
    except OSError as exc:
        raise FuzzyMujocoError(
            f"--rerun spawn: cannot start the rerun viewer ({cmd[0]}): {exc.strerror or exc}"
        ) from None
    deadline = time.monotonic() + SPAWN_TIMEOUT
    while time.monotonic() < deadline:
        if proc.poll() is not None:
            raise FuzzyMujocoError(
                f"--rerun spawn: the rerun viewer exited at once (exit code {proc.returncode}); "
                "try 'fuzzy-mujoco view' on a saved run, or --rerun save"
            )
        if is_listening(host, port, timeout=0.2):
            return url
        time.sleep(0.1)
    proc.terminate()
    raise FuzzyMujocoError(f"--rerun spawn: the viewer did not listen on {host}:{port} within {SPAWN_TIMEOUT:g} s")
