"""``fuzzy-mujoco run``: one experiment, with a progress bar, a summary line and ``--profile``.

Wiring (in :mod:`fuzzy_mujoco.cli.main`): ``add_parser(sub)`` and ``**handlers()``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable
from typing import Any

from fuzzy_mujoco.cli.exits import STATUS_EXIT


def add_parser(sub: Any) -> None:
    """Register ``run`` on the CLI's subparsers."""
    run = sub.add_parser(
        "run",
        help="run an experiment and write its run folder",
        description="Run an experiment and write its run folder (config.yaml, metrics.json, "
        "timeseries.npz, and run.rrd with --rerun save). Example: fuzzy-mujoco run "
        "paper/ex1_controller3 --set sim.duration=5",
    )
    run.add_argument(
        "config",
        nargs="?",
        help="YAML file or packaged experiment, e.g. paper/ex1_controller3 "
        "(fuzzy-mujoco configs lists them); built-in defaults when omitted",
    )
    run.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="override a dotted key with a YAML value, e.g. --set sim.timestep=0.0005",
    )
    run.add_argument("--out", metavar="DIR", help="write the run folder exactly here (must not exist)")
    run.add_argument(
        "--runs-root", default="runs", metavar="DIR", help="where new run folders go without --out (default: runs)"
    )
    run.add_argument(
        "--rerun",
        nargs="+",
        default=None,
        metavar=("MODE", "URL"),
        help="off | save | spawn | connect [URL] (default: output.rerun of the config)",
    )
    run.add_argument(
        "--rerun-url",
        metavar="URL",
        help="gRPC URL of a running viewer for --rerun connect; "
        "may name another machine (a config file may name only this one)",
    )
    run.add_argument(
        "--rerun-fallback",
        choices=("fail", "save"),
        default="fail",
        help="when the viewer cannot be reached or opened: fail before the run (default) or save run.rrd instead",
    )
    run.add_argument(
        "--bind",
        default="127.0.0.1",
        metavar="ADDR",
        help="address a viewer started by --rerun spawn listens on (default: 127.0.0.1)",
    )
    run.add_argument(
        "--engine",
        choices=("auto", "compiled", "interpreted", "reference"),
        help="compiled chain, or the same source interpreted by CPython for debugging "
        "(reference: deprecated name of interpreted; default: sim.engine of the config, auto)",
    )
    run.add_argument(
        "--profile", action="store_true", help="print where the run's time went (engine phases and a cProfile table)"
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar and no summary line")


class Progress:
    """The progress line on stderr: bar, percentage, simulated time and the estimated time left.

    Parameters
    ----------
    enabled
        Draw nothing when False.
    duration
        ``sim.duration`` (s), to show the simulated time reached.
    clock
        Wall clock (s), replaceable in tests.
    stream
        Where to draw (stderr).
    """

    WIDTH = 30

    def __init__(self, enabled: bool, duration: float, clock: Callable[[], float] = time.monotonic, stream: Any = None):
        self.enabled = enabled
        self.duration = float(duration)
        self.clock = clock
        self.stream = stream if stream is not None else sys.stderr
        self._first: tuple[float, float] | None = None
        self._drawn = False

    def line(self, frac: float) -> str:
        """The text for a completed fraction ``frac``; the ETA extrapolates the rate since the first update."""
        now = self.clock()
        if self._first is None:
            self._first = (now, frac)
        t0, f0 = self._first
        eta = "ETA --" if frac <= f0 else f"ETA {(now - t0) / (frac - f0) * (1.0 - frac):.1f} s"
        n = int(frac * self.WIDTH)
        return (
            f"[{'#' * n}{'.' * (self.WIDTH - n)}] {100 * frac:5.1f}%  "
            f"t = {frac * self.duration:.3g}/{self.duration:.3g} s  {eta}"
        )

    def __call__(self, frac: float) -> None:
        if self.enabled:
            self.stream.write("\r" + self.line(frac) + "\033[K")
            self.stream.flush()
            self._drawn = True

    def clear(self) -> None:
        """Erase the progress line (before a notice, and at the end)."""
        if self.enabled and self._drawn:
            self.stream.write("\r\033[K")
            self.stream.flush()
            self._drawn = False

    def notice(self, text: str) -> None:
        """One line on stderr above the progress bar (e.g. "compiling the kernels, once")."""
        self.clear()
        print(f"fuzzy-mujoco: {text}", file=sys.stderr, flush=True)


def _fmt(values: Any) -> str:
    return "[" + ", ".join("-" if v is None else f"{v:.3g}" for v in values) + "]" if values is not None else "-"


def _units(plant_type: str) -> tuple[str, str]:
    """(output units, input units) of a plant, as its class declares them (``Plant.units``)."""
    try:
        from fuzzy_mujoco.plants.plant import get_plant_class

        ys, us = get_plant_class(plant_type).units()
    except Exception:  # a plugin plant that cannot be looked up: generic units
        return "a.u.", "a.u."
    return "/".join(dict.fromkeys(ys)), "/".join(dict.fromkeys(us))


def summary_line(result: Any) -> str:
    """``completed[, not tracking]: t_end, tail RMS e, peak |u| (after the first step), run folder``."""
    m, cfg = result.metrics, result.config or {}
    y_unit, u_unit = _units(str(cfg.get("plant", {}).get("type", "")))
    status = result.status + (", not tracking" if result.status == "completed" and not m.get("tracking") else "")
    line = (
        f"{status}: t_end = {m['t_end']:.3g} s, tail RMS e = {_fmt(m.get('rms_error_tail'))} {y_unit} "
        f"(tolerance {m.get('tracking_tolerance', 0.05):g}), peak |u| = {_fmt(m.get('max_abs_torque'))} {u_unit}"
        f" (after the first step {_fmt(m.get('max_abs_torque_after_first_step'))}), "
        f"run folder: {result.run_dir}"
    )
    if result.message:
        line += f" ({result.message})"
    return line


def _rerun_options(args: argparse.Namespace) -> Any:
    from fuzzy_mujoco.api import RerunOptions
    from fuzzy_mujoco.errors import FuzzyMujocoError

    mode, url = None, args.rerun_url
    if args.rerun is not None:
        mode, *rest = args.rerun
        if len(rest) > (1 if mode == "connect" else 0):
            raise FuzzyMujocoError(
                f"--rerun: expected one of off, save, spawn, connect (connect may take a URL), "
                f"got {' '.join(args.rerun)!r}"
            )
        url = rest[0] if rest else url
    return RerunOptions(mode=mode, url=url, fallback=args.rerun_fallback, bind=args.bind)


def cmd_run(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco run``: :func:`fuzzy_mujoco.api.run` with a progress bar and a summary line."""
    early = bool(args.rerun) and args.rerun[0] == "save"
    if early:  # the writer child imports rerun while this process imports the simulation (docs/rrd_writer.md)
        from fuzzy_mujoco.viz import rrd_writer

        rrd_writer.start_early(env={"RUST_LOG": os.environ.get("RUST_LOG", "off")})
    try:
        return _run(args)
    finally:
        if early:  # not taken when the run failed to start: the child has written nothing
            rrd_writer.discard_early()


def _run(args: argparse.Namespace) -> int:
    from fuzzy_mujoco import api

    sets = list(args.sets) + ([f"sim.engine={args.engine}"] if args.engine else [])
    opts = _rerun_options(args)
    # The bar is drawn when output.progress says so; its duration comes from the run's plan. The plan is
    # resolved again by api.run from the same config: handing it this one would make a file's rerun URL
    # look as if the command line had given it (api.running.prepare trusts only what is not a path).
    probe = api.configs.load_plan(args.config, api.configs.override_strings(sets))[0]
    wanted = probe.output.progress
    show = not args.quiet and (wanted == "on" or (wanted == "auto" and sys.stderr.isatty()))
    progress = Progress(show, probe.sim.duration)
    profiler = None
    if args.profile:
        import cProfile

        profiler = cProfile.Profile()
        profiler.enable()
    # rerun's Rust log lines (gRPC retries, "failed to flush") would repeat our one-line messages; rerun reads
    # RUST_LOG once, when it loads, so it is set only while the run goes (and not for the viewers it starts)
    rust_log = os.environ.get("RUST_LOG")
    os.environ.setdefault("RUST_LOG", "off")
    try:
        result = api.run(
            args.config,
            sets,
            out=args.out,
            runs_root=args.runs_root,
            rerun=opts,
            progress=progress,
            notice=progress.notice,
            catch_signals=True,
        )
    finally:
        if rust_log is None:
            os.environ.pop("RUST_LOG", None)
        if profiler is not None:
            profiler.disable()
        progress.clear()
    if profiler is not None:
        _print_profile(result, profiler)
    if not args.quiet:
        print(summary_line(result))
    elif result.run_dir is not None:  # quiet still says where the run went (a script reads it)
        print(result.run_dir)
    return STATUS_EXIT[result.status]


def _print_profile(result: Any, profiler: Any) -> None:
    """Where the time went: the compiled engine's phases, then the top of the Python profile."""
    import io
    import pstats

    from fuzzy_mujoco.sim.timing import profile_summary

    timing = result.extra.get("timing")
    out = sys.stderr
    for line in profile_summary(result):  # the per-step figure apart from the cache load and set-up
        print(f"profile: {line}", file=out)
    for k, v in (timing or {}).items():
        print(f"profile:   {k} = {v:.4g}" if isinstance(v, float) else f"profile:   {k} = {v}", file=out)
    buf = io.StringIO()
    pstats.Stats(profiler, stream=buf).sort_stats("cumulative").print_stats(25)
    out.write(buf.getvalue())


def handlers() -> dict[str, Callable[[argparse.Namespace], int]]:
    """Sub-command name → handler, for the dispatch table of :func:`fuzzy_mujoco.cli.main.main`."""
    return {"run": cmd_run}
