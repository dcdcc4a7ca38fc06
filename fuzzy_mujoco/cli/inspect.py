"""``fuzzy-mujoco view RUN_DIR`` and ``fuzzy-mujoco plot RUN_DIR``: looking at a finished run.

``view`` opens the run's ``run.rrd`` (written by ``run --rerun save``) in rerun's bundled viewer,
with the default blueprint stored in the file (Figs. 2-7 beside the 3D view). ``plot`` writes
``figure.png`` and ``figure.pdf`` in the paper's panel layout from ``timeseries.npz``
(:mod:`fuzzy_mujoco.viz.plotting`; needs ``pip install fuzzy-mujoco[plot]``).

``view`` needs a display: without one (Linux: ``DISPLAY`` and ``WAYLAND_DISPLAY`` unset) it says so in one
line and exits 5, suggesting ``plot`` or ``scripts/screenshot.py``. The viewer's gRPC server listens on
127.0.0.1 unless ``--bind`` names another address.

Wiring (in :mod:`fuzzy_mujoco.cli.main`): ``add_parsers(sub)`` after the other sub-commands, and
``**handlers()`` in the dispatch table.
"""

from __future__ import annotations

import argparse
import subprocess  # nosec B404  # starts only the rerun viewer, an argument list without a shell
from collections.abc import Callable
from pathlib import Path

from fuzzy_mujoco.errors import FuzzyMujocoError


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``view`` and ``plot`` sub-commands to the ``fuzzy-mujoco`` parser."""
    view = subparsers.add_parser("view", help="open a saved run (RUN_DIR/run.rrd) in the rerun viewer")
    view.add_argument("run_dir", metavar="RUN_DIR", help="a run folder written with --rerun save")
    view.add_argument(
        "--bind",
        default="127.0.0.1",
        metavar="ADDR",
        help="address the viewer's gRPC server listens on (default: 127.0.0.1)",
    )
    view.add_argument("--port", type=int, default=9876, help="the viewer's gRPC port (default: 9876)")
    plot = subparsers.add_parser("plot", help="write PNG and PDF figures in the paper's panel layout")
    plot.add_argument("run_dir", metavar="RUN_DIR", help="a run folder (reads timeseries.npz)")
    plot.add_argument("--out", metavar="DIR", help="folder for figure.png and figure.pdf (default: RUN_DIR)")


def rrd_path(run_dir: str | Path) -> Path:
    """``RUN_DIR/run.rrd``; FuzzyMujocoError (one line, with the fix) if the folder or the file is missing."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FuzzyMujocoError(f"{run_dir}: no such run folder")
    rrd = run_dir / "run.rrd"
    if not rrd.is_file():
        raise FuzzyMujocoError(
            f"{rrd}: missing; a run writes it only with --rerun save, e.g. "
            f"fuzzy-mujoco run {run_dir / 'config.yaml'} --rerun save"
        )
    return rrd


def cmd_view(args: argparse.Namespace) -> int:
    """Run the viewer on the saved recording and wait for it; its exit code is returned."""
    from fuzzy_mujoco.viz.viewer import (
        DEFAULT_BIND,
        DEFAULT_PORT,
        UnsuitableEnvironment,
        require_display,
        viewer_command,
    )

    rrd = rrd_path(args.run_dir)
    bind, port = getattr(args, "bind", DEFAULT_BIND), getattr(args, "port", DEFAULT_PORT)
    if not 0 < port < 65536:
        raise FuzzyMujocoError(f"--port {port}: expected a port number in 1-65535")
    require_display("view")
    cmd = [*viewer_command(), "--bind", bind, "--port", str(port), str(rrd)]
    try:
        rc = subprocess.call(cmd)  # nosec B603  # fixed argv (viewer binary, --bind, --port, the .rrd path), no shell
    except OSError as exc:
        raise FuzzyMujocoError(f"cannot start the rerun viewer ({cmd[0]}): {exc.strerror or exc}") from None
    if rc != 0:  # the viewer printed why; the exit code says "environment", not "internal error"
        raise UnsuitableEnvironment(
            f"view: the rerun viewer exited with code {rc}; try 'fuzzy-mujoco plot "
            f"{args.run_dir}' or scripts/screenshot.py"
        )
    return 0


def cmd_plot(args: argparse.Namespace) -> int:
    from fuzzy_mujoco.viz.plotting import plot_run

    for path in plot_run(args.run_dir, args.out):
        print(path)
    return 0


def handlers() -> dict[str, Callable[[argparse.Namespace], int]]:
    """Sub-command name → handler, for the dispatch table of :func:`fuzzy_mujoco.cli.main.main`."""
    return {"view": cmd_view, "plot": cmd_plot}
