"""The ``fuzzy-mujoco`` command line.

Exit codes: 0 completed; 2 bad input (config, files, assets); 3 the run diverged;
4 the run was interrupted (SIGINT/SIGTERM); 1 an unexpected internal error.
"""

from __future__ import annotations

import argparse
import signal
import sys
from typing import Sequence

from fuzzy_mujoco import __version__
from fuzzy_mujoco.cli.inspect import add_parsers as add_inspect_parsers
from fuzzy_mujoco.cli.inspect import handlers as inspect_handlers

EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERRUPTED = 0, 1, 2, 3, 4
STATUS_EXIT = {"completed": EXIT_OK, "diverged": EXIT_DIVERGED, "interrupted": EXIT_INTERRUPTED}


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block), exit code 2 like every bad input."""

    def error(self, message: str):  # noqa: D102
        self.exit(EXIT_BAD_INPUT, f"fuzzy-mujoco: error: {message} (see fuzzy-mujoco --help)\n")


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="fuzzy-mujoco",
        description="Adaptive fuzzy control of MIMO plants in MuJoCo (Boulkroune et al., 2009).",
    )
    ap.add_argument("--version", action="version", version=f"fuzzy-mujoco {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=_Parser)
    run = sub.add_parser("run", help="run an experiment (default: Example 1 with controller 1)")
    run.add_argument("config", nargs="?", help="YAML experiment; built-in defaults when omitted")
    run.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                     help="override a dotted key with a YAML value, e.g. --set sim.timestep=0.0005")
    run.add_argument("--out", help="write the run folder exactly here (must not exist)")
    run.add_argument("--runs-root", default="runs", help="where new run folders go without --out (default: runs)")
    run.add_argument("--rerun", nargs="+", default=None, metavar="MODE",
                     help="off | save | spawn | connect [URL] (default: output.rerun of the config)")
    run.add_argument("--rerun-url", help="gRPC URL for --rerun connect")
    run.add_argument("--engine", choices=("auto", "reference", "compiled"),
                     help="compiled kernel or numpy reference (default: sim.engine of the config, auto)")
    run.add_argument("--profile", action="store_true",
                     help="print where the run's time went (kernel phases, or a cProfile table for the reference)")
    run.add_argument("--quiet", action="store_true", help="no progress bar and no summary line")
    val = sub.add_parser("validate", help="check a config and print it fully resolved")
    val.add_argument("config", nargs="?", help="YAML experiment; built-in defaults when omitted")
    val.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE")
    sub.add_parser("controllers", help="list the available controllers")
    add_inspect_parsers(sub)
    return ap


class _Progress:
    def __init__(self, enabled: bool):
        self.enabled = enabled

    def __call__(self, frac: float) -> None:
        if self.enabled:
            n = int(frac * 30)
            sys.stderr.write(f"\r[{'#' * n}{'.' * (30 - n)}] {100 * frac:5.1f}%")
            sys.stderr.flush()

    def done(self) -> None:
        if self.enabled:
            sys.stderr.write("\r" + " " * 40 + "\r")
            sys.stderr.flush()


def _fmt(values) -> str:
    return "[" + ", ".join(f"{v:.3g}" for v in values) + "]" if values is not None else "-"


def cmd_run(args: argparse.Namespace) -> int:
    from fuzzy_mujoco.config.loader import RERUN_MODES, dump_config, load_config
    from fuzzy_mujoco.errors import FuzzyMujocoError
    from fuzzy_mujoco.sim.experiment import Experiment
    from fuzzy_mujoco.io.run_folder import new_run_dir, write_config, write_metrics, write_timeseries
    from fuzzy_mujoco.sim.engine import run
    from fuzzy_mujoco.sim.engine import StopFlag

    sets = list(args.sets)
    if args.rerun is not None:
        mode, *url = args.rerun
        if mode not in RERUN_MODES or len(url) > (1 if mode == "connect" else 0):
            raise FuzzyMujocoError(
                f"--rerun: expected one of {', '.join(RERUN_MODES)} (connect may take a URL), got {' '.join(args.rerun)!r}"
            )
        sets.append(f"output.rerun={mode}")
        if url:
            sets.append(f"output.rerun_url={url[0]}")
    if args.engine:
        sets.append(f"sim.engine={args.engine}")
    if args.rerun_url:
        sets.append(f"output.rerun_url={args.rerun_url}")
    early = None
    if args.rerun and args.rerun[0] == "save":
        from fuzzy_mujoco.viz.rrd_writer import ProcessSink

        early = ProcessSink()  # rerun's slow import overlaps the set-up below
    try:
        cfg = load_config(args.config, sets)
        exp = Experiment.from_config(cfg)  # asset and controller errors surface before a folder exists
        name = f"{cfg['plant']['type']}-{cfg['controller']['type']}"
        run_dir = new_run_dir(args.out, name=name, root=args.runs_root)
    except BaseException:
        if early is not None:
            early.abort()
        raise
    write_config(run_dir, dump_config(cfg))
    sinks = []
    if cfg["output"]["rerun"] != "off":
        from fuzzy_mujoco.viz.rerun_log import make_sink

        sinks.append(make_sink(cfg, run_dir, exp, started=early))
    stop = StopFlag()
    old = {s: signal.signal(s, lambda signum, frame: stop(signal.Signals(signum).name))
           for s in (signal.SIGINT, signal.SIGTERM)}
    show = cfg["output"]["progress"] == "on" or (cfg["output"]["progress"] == "auto" and sys.stderr.isatty())
    progress = _Progress(show and not args.quiet)
    profiler = None
    if args.profile:
        import cProfile

        profiler = cProfile.Profile()
        profiler.enable()
    try:
        result = run(cfg, experiment=exp, sinks=tuple(sinks), stop=stop, progress=progress)
    finally:
        if profiler is not None:
            profiler.disable()
        for s, h in old.items():
            signal.signal(s, h)
        progress.done()
    result.metrics["engine"] = result.extra.get("engine", "reference")
    write_timeseries(run_dir, result.series)
    write_metrics(run_dir, result.metrics)
    if profiler is not None:
        _print_profile(result, profiler)
    for s in sinks:
        s.close()
    if not args.quiet:
        m = result.metrics
        line = (f"{result.status}: t_end = {m['t_end']:.3g} s, tail RMS e = {_fmt(m.get('rms_error_tail'))} rad, "
                f"peak |u| = {_fmt(m.get('max_abs_torque'))}, run folder: {run_dir}")
        if result.message:
            line += f" ({result.message})"
        print(line)
    return STATUS_EXIT[result.status]


def _print_profile(result, profiler) -> None:
    """Where the time went: the compiled engine's phases, then the top of the Python profile."""
    import io
    import pstats

    timing = result.extra.get("timing")
    out = sys.stderr
    n = max(1, int(result.metrics.get("n_steps", 0)))
    print(f"profile: engine {result.extra.get('engine', 'reference')}, {n} steps, "
          f"wall {result.wall_time:.3f} s = {1e6 * result.wall_time / n:.2f} us/step", file=out)
    if timing:
        for k, v in timing.items():
            print(f"profile:   {k} = {v:.4g}" if isinstance(v, float) else f"profile:   {k} = {v}", file=out)
    buf = io.StringIO()
    pstats.Stats(profiler, stream=buf).sort_stats("cumulative").print_stats(25)
    out.write(buf.getvalue())


def cmd_validate(args: argparse.Namespace) -> int:
    from fuzzy_mujoco.config.loader import dump_config, load_config
    from fuzzy_mujoco.sim.experiment import Experiment

    cfg = load_config(args.config, args.sets)
    Experiment.from_config(cfg)  # compiles the model too
    sys.stdout.write(dump_config(cfg))
    return EXIT_OK


def cmd_controllers(args: argparse.Namespace) -> int:
    from fuzzy_mujoco.controllers import available_controllers

    print("\n".join(available_controllers()))
    return EXIT_OK


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fuzzy-mujoco`` console script; returns the exit code."""
    from fuzzy_mujoco.errors import FuzzyMujocoError, one_line

    args = _parser().parse_args(argv)
    if args.command is None:
        _parser().print_help()
        return EXIT_BAD_INPUT
    handler = {"run": cmd_run, "validate": cmd_validate, "controllers": cmd_controllers, **inspect_handlers()}[args.command]
    try:
        return handler(args)
    except FuzzyMujocoError as exc:
        print(f"fuzzy-mujoco: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print("fuzzy-mujoco: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
