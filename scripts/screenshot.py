#!/usr/bin/env python
"""Screenshot of a saved run in the real rerun viewer, on a virtual X screen.

    python scripts/screenshot.py RUN_DIR [--out PNG] [--timeout 180] [--recipe]

Opens ``RUN_DIR/run.rrd`` in the bundled viewer with its default blueprint (the layout of Figs. 2-7
beside the 3D view) and writes a PNG of the window (default ``RUN_DIR/screenshot.png``), 2800x1800
pixels for the default 1400x900 window. It starts

    WGPU_BACKEND=vulkan WINIT_X11_SCALE_FACTOR=2 xvfb-run -a -s "-screen 0 6000x4000x24" \\
        rerun --renderer vulkan --bind 127.0.0.1 --port <free port> --window-size 1400x900 RUN_DIR/run.rrd

then drives the viewer over its gRPC port with ``rerun.experimental.ViewerClient``: it waits until the
recording has loaded and the window has stopped changing (the views build their caches over several
frames, notifications fade), and then takes the screenshot. The screen is larger than the window so
that the pointer, which Xvfb puts at its centre, hovers over nothing.

``--recipe`` runs the plain recipe of ``API_NOTES.md`` instead (``--screenshot-to PNG``): faster, but the
viewer shoots ten frames after start-up whatever it has loaded, so a long run may show half-drawn
panels. It is also the fallback when ``ViewerClient`` is not available.

Mesa's software Vulkan driver (lavapipe) renders under Xvfb; the OpenGL path fails there (llvmpipe
lacks R32Float render targets). Needs ``apt-get install -y xvfb mesa-vulkan-drivers libvulkan1``.

Exit codes: 0 written; 2 bad input or a missing system package (the message names it); 1 the
viewer failed or timed out.
"""

from __future__ import annotations

import argparse
import glob
import os
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

APT_HINT = "apt-get install -y xvfb mesa-vulkan-drivers libvulkan1"
WINDOW_SIZE = "1400x900"
SCREEN = "-screen 0 1600x1000x24"  # the recipe's screen
BIG_SCREEN = "-screen 0 6000x4000x24"  # larger than the 2x window, so the pointer at its centre is outside
SETTLE_INTERVAL = 0.5  # s between the still-pictures checks
SETTLE_THUMBNAIL = 700  # px, longest side of the pictures compared
SETTLE_RESERVE = 10.0  # s of the timeout kept for the final screenshot
VULKAN_ICD_GLOBS = ("/usr/share/vulkan/icd.d/lvp_icd*.json", "/usr/share/vulkan/icd.d/*.json",
                    "/etc/vulkan/icd.d/*.json")


class ScreenshotError(Exception):
    """A one-line reason why no screenshot can be taken; ``missing`` when a system package is absent."""

    def __init__(self, message: str, missing: bool = False):
        super().__init__(message)
        self.missing = missing


def rerun_command() -> list[str]:
    """The bundled viewer: the ``rerun`` executable next to this Python, else ``python -m rerun``."""
    exe = Path(sys.executable).with_name("rerun")
    if exe.exists():
        return [str(exe)]
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun"]


def missing_requirements() -> str | None:
    """None when xvfb-run, the Vulkan loader and a Vulkan ICD are present; else what is missing and the fix."""
    missing = []
    if shutil.which("xvfb-run") is None:
        missing.append("xvfb-run (package xvfb)")
    loader = any(glob.glob(p) for p in ("/usr/lib/*/libvulkan.so.1", "/usr/lib/libvulkan.so.1",
                                         "/lib/*/libvulkan.so.1"))
    if not loader:
        missing.append("the Vulkan loader (package libvulkan1)")
    if not any(glob.glob(p) for p in VULKAN_ICD_GLOBS):
        missing.append("a Vulkan ICD (package mesa-vulkan-drivers)")
    if missing:
        return f"missing {', '.join(missing)}; install them with: {APT_HINT}"
    return None


def free_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return int(s.getsockname()[1])


def _viewer_argv(port: int, window_size: str) -> list[str]:
    return [*rerun_command(), "--renderer", "vulkan", "--bind", "127.0.0.1", "--port", str(port),
            "--window-size", window_size]


def _check_inputs(run_dir: Path) -> Path:
    rrd = run_dir / "run.rrd"
    if not run_dir.is_dir():
        raise ScreenshotError(f"{run_dir}: no such run folder")
    if not rrd.is_file():
        raise ScreenshotError(f"{rrd}: missing; run with --rerun save to write it")
    why = missing_requirements()
    if why:
        raise ScreenshotError(why, missing=True)
    return rrd


def _tail(log: str) -> str:
    return " | ".join(line for line in (log or "").strip().splitlines()[-5:])


def _recipe(rrd: Path, out: Path, timeout: float, window_size: str) -> None:
    """The API_NOTES recipe: the viewer shoots ``--screenshot-to`` ten frames after start-up, and quits."""
    cmd = ["xvfb-run", "-a", "-s", SCREEN, *_viewer_argv(free_port(), window_size),
           "--screenshot-to", str(out.resolve()), str(rrd.resolve())]
    # xvfb-run starts Xvfb and the viewer; all in one process group, so a timeout ends them all.
    proc = subprocess.Popen(cmd, env={**os.environ, "WGPU_BACKEND": "vulkan"}, stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, start_new_session=True)
    try:
        log, _ = proc.communicate(timeout=timeout)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise ScreenshotError(f"the viewer did not write {out} within {timeout:g} s") from None
    if proc.returncode != 0 or not out.is_file() or out.stat().st_size == 0:
        raise ScreenshotError(f"the viewer exited with code {proc.returncode} and no screenshot: {_tail(log)}")


def _settled(rrd: Path, out: Path, timeout: float, window_size: str, viewer_client: type) -> None:
    """Start the viewer, wait until it has loaded ``rrd`` and its window is still, then screenshot it."""
    port = free_port()
    cmd = ["xvfb-run", "-a", "-s", BIG_SCREEN, *_viewer_argv(port, window_size), str(rrd.resolve())]
    env = {**os.environ, "WGPU_BACKEND": "vulkan", "WINIT_X11_SCALE_FACTOR": "2"}
    log = tempfile.TemporaryFile(mode="w+")  # noqa: SIM115 (the viewer writes it until the finally below)
    proc = subprocess.Popen(cmd, env=env, stdout=log, stderr=subprocess.STDOUT, text=True, start_new_session=True)
    deadline = time.monotonic() + timeout
    try:
        client = None
        while client is None:
            if proc.poll() is not None:
                log.seek(0)
                raise ScreenshotError(f"the viewer exited with code {proc.returncode}: {_tail(log.read())}")
            if time.monotonic() > deadline:
                raise ScreenshotError(f"the viewer did not answer on port {port} within {timeout:g} s")
            try:
                client = viewer_client(f"rerun+http://127.0.0.1:{port}/proxy")
                client.get_state()
            except Exception:  # not listening yet
                client = None
                time.sleep(0.3)
        previous, still = None, 0
        # Loaded, then the same (downscaled) picture three times in a row, SETTLE_INTERVAL apart.
        while still < 2:
            if time.monotonic() > deadline - SETTLE_RESERVE:
                print(f"screenshot: warning: the viewer did not settle within {timeout:g} s; "
                      "taking the screenshot anyway", file=sys.stderr)
                break
            state = client.get_state()
            thumb = client.take_screenshot(max_size=SETTLE_THUMBNAIL)
            loaded = not state.loading and bool(state.recordings)
            still = still + 1 if (loaded and thumb == previous) else 0
            previous = thumb if loaded else None
            time.sleep(SETTLE_INTERVAL)
        png = client.take_screenshot()
        if not png:
            raise ScreenshotError("the viewer returned an empty screenshot")
        out.write_bytes(png)
    finally:
        try:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait(timeout=10)
        except (ProcessLookupError, subprocess.TimeoutExpired):
            try:
                os.killpg(proc.pid, signal.SIGKILL)
            except ProcessLookupError:
                pass
        log.close()


def take_screenshot(run_dir: str | Path, out: str | Path | None = None, timeout: float = 180.0,
                    window_size: str = WINDOW_SIZE, recipe: bool = False) -> Path:
    """Write a PNG of ``run_dir/run.rrd`` in the viewer; return its path.

    Parameters
    ----------
    run_dir
        A run folder written with ``--rerun save``.
    out
        The PNG (default ``run_dir/screenshot.png``).
    timeout
        Seconds before giving up; the viewer is ended either way.
    window_size
        Viewer window in logical points, ``WxH``; the PNG has twice as many pixels each way.
    recipe
        Use the plain ``--screenshot-to`` recipe (no waiting for the data to load).

    Raises
    ------
    ScreenshotError
        If the run folder or its ``run.rrd`` is missing, a system package is missing (``missing``
        is set and the message names the apt packages), or the viewer fails or times out.
    """
    rrd = _check_inputs(Path(run_dir))
    out = Path(out) if out is not None else Path(run_dir) / "screenshot.png"
    out.parent.mkdir(parents=True, exist_ok=True)
    if out.exists():
        out.unlink()
    viewer_client = None
    if not recipe:
        try:
            from rerun.experimental import ViewerClient as viewer_client
        except ImportError:  # an older or newer rerun without it: the recipe still works
            viewer_client = None
    if viewer_client is None:
        _recipe(rrd, out, timeout, window_size)
    else:
        _settled(rrd, out, timeout, window_size, viewer_client)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("run_dir", help="a run folder written with --rerun save")
    ap.add_argument("--out", metavar="PNG", help="PNG to write (default: RUN_DIR/screenshot.png)")
    ap.add_argument("--timeout", type=float, default=180.0, metavar="SECONDS",
                    help="wall-time seconds before giving up (default: 180)")
    ap.add_argument("--window-size", default=WINDOW_SIZE, metavar="WxH",
                    help=f"viewer window size in pixels, WxH (default: {WINDOW_SIZE}; the PNG is twice as large)")
    ap.add_argument("--recipe", action="store_true",
                    help="use the viewer's plain --screenshot-to (faster; may catch a long run half loaded)")
    args = ap.parse_args(argv)
    try:
        path = take_screenshot(args.run_dir, args.out, args.timeout, args.window_size, recipe=args.recipe)
    except ScreenshotError as exc:
        print(f"screenshot: error: {exc}", file=sys.stderr)
        return 2 if exc.missing or "missing" in str(exc) or "no such" in str(exc) else 1
    print(path)
    return 0


if __name__ == "__main__":
    sys.exit(main())
