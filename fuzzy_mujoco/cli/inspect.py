"""``fuzzy-mujoco view RUN_DIR`` and ``fuzzy-mujoco plot RUN_DIR``: looking at a finished run.

``view`` opens the run's ``run.rrd`` (written by ``run --rerun save``) in rerun's bundled viewer,
with the default blueprint stored in the file (Figs. 2-7 beside the 3D view). ``plot`` writes
``figure.png`` and ``figure.pdf`` in the paper's panel layout from ``timeseries.npz``
(:mod:`fuzzy_mujoco.viz.plotting`; needs ``pip install fuzzy-mujoco[plot]``).

Wiring (in :mod:`fuzzy_mujoco.cli.main`): ``add_parsers(sub)`` after the other sub-commands, and
``**handlers()`` in the dispatch table.
"""

from __future__ import annotations

import argparse
import shutil
import subprocess
import sys
from pathlib import Path
from typing import Callable

from fuzzy_mujoco.errors import FuzzyMujocoError


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``view`` and ``plot`` sub-commands to the ``fuzzy-mujoco`` parser."""
    view = subparsers.add_parser("view", help="open a saved run (RUN_DIR/run.rrd) in the rerun viewer")
    view.add_argument("run_dir", metavar="RUN_DIR", help="a run folder written with --rerun save")
    plot = subparsers.add_parser("plot", help="write PNG and PDF figures in the paper's panel layout")
    plot.add_argument("run_dir", metavar="RUN_DIR", help="a run folder (reads timeseries.npz)")
    plot.add_argument("--out", metavar="DIR", help="folder for figure.png and figure.pdf (default: RUN_DIR)")


def viewer_command() -> list[str]:
    """The bundled viewer: the ``rerun`` executable next to this Python, else ``python -m rerun``."""
    exe = Path(sys.executable).with_name("rerun")
    if exe.is_file():
        return [str(exe)]
    found = shutil.which("rerun")
    return [found] if found else [sys.executable, "-m", "rerun"]


def rrd_path(run_dir: str | Path) -> Path:
    """``RUN_DIR/run.rrd``; FuzzyMujocoError (one line, with the fix) if the folder or the file is missing."""
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FuzzyMujocoError(f"{run_dir}: no such run folder")
    rrd = run_dir / "run.rrd"
    if not rrd.is_file():
        raise FuzzyMujocoError(f"{rrd}: missing; a run writes it only with --rerun save, e.g. "
                               f"fuzzy-mujoco run {run_dir / 'config.yaml'} --rerun save")
    return rrd


def cmd_view(args: argparse.Namespace) -> int:
    """Run the viewer on the saved recording and wait for it; its exit code is returned."""
    rrd = rrd_path(args.run_dir)
    cmd = [*viewer_command(), str(rrd)]
    try:
        return subprocess.call(cmd)
    except OSError as exc:
        raise FuzzyMujocoError(f"cannot start the rerun viewer ({cmd[0]}): {exc.strerror or exc}") from None


def cmd_plot(args: argparse.Namespace) -> int:
    from fuzzy_mujoco.viz.plotting import plot_run

    for path in plot_run(args.run_dir, args.out):
        print(path)
    return 0


def handlers() -> dict[str, Callable[[argparse.Namespace], int]]:
    """Sub-command name → handler, for the dispatch table of :func:`fuzzy_mujoco.cli.main.main`."""
    return {"view": cmd_view, "plot": cmd_plot}
