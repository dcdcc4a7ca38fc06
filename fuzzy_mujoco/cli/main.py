"""The ``fuzzy-mujoco`` command line: argument parsing and printing over :mod:`fuzzy_mujoco.api`.

Exit codes: 0 completed (also "completed, not tracking"); 1 an unexpected internal error; 2 bad input
(config, arguments, files, assets, an unreachable ``--rerun connect`` URL); 3 the run diverged; 4 the run
was interrupted (SIGINT/SIGTERM); 5 the environment cannot do what was asked (no display for a viewer).
No command prints a traceback: an internal error is one line too (``FUZZY_MUJOCO_DEBUG=1`` shows it).
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from typing import Any, NoReturn

from fuzzy_mujoco import __version__
from fuzzy_mujoco.cli import benchmark as benchmark_cli
from fuzzy_mujoco.cli.check import add_parser as add_check_parser
from fuzzy_mujoco.cli.check import cmd_check
from fuzzy_mujoco.cli.inspect import add_parsers as add_inspect_parsers
from fuzzy_mujoco.cli.inspect import handlers as inspect_handlers
from fuzzy_mujoco.cli.plants import add_parsers as add_plants_parsers
from fuzzy_mujoco.cli.plants import handlers as plants_handlers
from fuzzy_mujoco.cli.study import add_parsers as add_study_parsers
from fuzzy_mujoco.cli.study import handlers as study_handlers
from fuzzy_mujoco.cli.warmup import add_parser as add_warmup_parser
from fuzzy_mujoco.cli.warmup import handlers as warmup_handlers

EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERRUPTED, EXIT_ENVIRONMENT = 0, 1, 2, 3, 4, 5
EXIT_CODES = (EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERRUPTED, EXIT_ENVIRONMENT)
STATUS_EXIT = {
    "completed": EXIT_OK,
    "diverged": EXIT_DIVERGED,
    "interrupted": EXIT_INTERRUPTED,
    "failed": EXIT_BAD_INPUT,
}
"""A ``failed`` run: a plugin's stage raised mid-run (the rows so far are kept); the plugin's fault, so exit 2."""


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors (no usage block), exit code 2 like every bad input."""

    def error(self, message: str) -> NoReturn:
        from fuzzy_mujoco.errors import one_line

        self.exit(EXIT_BAD_INPUT, f"fuzzy-mujoco: error: {one_line(message)} (see fuzzy-mujoco --help)\n")


def _add_run_parser(sub: Any) -> None:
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


def _parser() -> argparse.ArgumentParser:
    ap = _Parser(
        prog="fuzzy-mujoco",
        description="Adaptive fuzzy control of MIMO plants in MuJoCo (Boulkroune et al., 2009).",
        epilog="exit codes: 0 completed, 1 internal error, 2 bad input, 3 diverged, 4 interrupted, "
        "5 unsuitable environment (e.g. no display)",
    )
    ap.add_argument("--version", action="version", version=f"fuzzy-mujoco {__version__}")
    sub = ap.add_subparsers(dest="command", parser_class=_Parser, metavar="COMMAND")
    _add_run_parser(sub)
    val = sub.add_parser("validate", help="check a config and print it fully resolved")
    val.add_argument("config", nargs="?", help="YAML file or packaged experiment; built-in defaults when omitted")
    val.add_argument(
        "--set", dest="sets", action="append", default=[], metavar="KEY=VALUE", help="override a dotted key, as for run"
    )
    cfgs = sub.add_parser("configs", help="list the packaged experiments (paper figure, plant, controller, timestep)")
    cfgs.add_argument(
        "--studies", action="store_true", help="list the packaged sweep specs instead (fuzzy-mujoco sweep NAME)"
    )
    sub.add_parser("controllers", help="list the available controllers (and plugins that do not load)")
    add_check_parser(sub)
    add_inspect_parsers(sub)
    add_study_parsers(sub)
    benchmark_cli.add_parsers(sub)
    add_plants_parsers(sub)
    add_warmup_parser(sub)
    return ap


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
    from fuzzy_mujoco import api

    sets = list(args.sets) + ([f"sim.engine={args.engine}"] if args.engine else [])
    opts = _rerun_options(args)
    # The bar is drawn when output.progress says so; its duration comes from the resolved config.
    cfg_probe = api.configs.load(args.config, api.configs.override_strings(sets))[0]
    wanted = cfg_probe["output"]["progress"]
    show = not args.quiet and (wanted == "on" or (wanted == "auto" and sys.stderr.isatty()))
    progress = Progress(show, cfg_probe["sim"]["duration"])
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


def cmd_validate(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco validate``: the resolved config on stdout, warnings on stderr; the model compiles too."""
    from fuzzy_mujoco.api.running import build_experiment, prepare
    from fuzzy_mujoco.config.loader import dump_config

    prep = prepare(args.config, args.sets, contact=False)
    for w in prep.warnings:
        print(f"fuzzy-mujoco: warning: {w}", file=sys.stderr)
    build_experiment(prep.cfg)
    sys.stdout.write(dump_config(prep.cfg))
    return EXIT_OK


def cmd_configs(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco configs``: one line per packaged experiment (``--studies``: per packaged sweep spec)."""
    from fuzzy_mujoco.api import list_configs, list_studies

    if getattr(args, "studies", False):
        studies = list_studies()
        width = max((len(n) for n, _ in studies), default=0)
        for name, desc in studies:
            print(f"{name:<{width}}  {desc}".rstrip())
        return EXIT_OK
    for info in list_configs():
        print(info.line())
    return EXIT_OK


def split_value_hint(argv: Sequence[str]) -> str | None:
    """A hint when a ``--set`` value was cut at a space by the shell (``--set k=[0.5, 0.5]``), else None.

    The cut shows as brackets or braces that do not close; the hint quotes the value put back together.
    """
    for i, arg in enumerate(argv[:-1]):
        if arg != "--set" or "=" not in argv[i + 1]:
            continue
        value = argv[i + 1]
        if _balance(value) <= 0:
            continue
        parts, j = [value], i + 2
        while j < len(argv) and _balance(" ".join(parts)) > 0 and not argv[j].startswith("--"):
            parts.append(argv[j])
            j += 1
        joined = " ".join(parts)
        fix = f"--set '{joined}'" if _balance(joined) == 0 else f"--set '{value} ...'"
        return (
            f"--set {value}: the value does not close its brackets; the shell split it at a space. "
            f"Quote it: {fix} (or write it without spaces)"
        )
    return None


def _balance(text: str) -> int:
    return text.count("[") - text.count("]") + text.count("{") - text.count("}")


def cmd_controllers(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco controllers``: the names ``controller.type`` accepts."""
    from fuzzy_mujoco.api.catalog import plugin_status

    print("\n".join(s.line() for s in plugin_status("controller")))
    return EXIT_OK


def _handlers() -> dict[str, Callable[[argparse.Namespace], int]]:
    return {
        "run": cmd_run,
        "validate": cmd_validate,
        "configs": cmd_configs,
        "controllers": cmd_controllers,
        "check": cmd_check,
        **inspect_handlers(),
        **study_handlers(),
        **benchmark_cli.handlers(),
        **plants_handlers(),
        **warmup_handlers(),
    }


def main(argv: Sequence[str] | None = None) -> int:
    """Entry point of the ``fuzzy-mujoco`` console script; returns the exit code (:data:`EXIT_CODES`)."""
    from fuzzy_mujoco.api.words import cli_words
    from fuzzy_mujoco.errors import FuzzyMujocoError, one_line

    hint = split_value_hint(list(sys.argv[1:] if argv is None else argv))
    if hint is not None:
        print(f"fuzzy-mujoco: error: {one_line(hint)}", file=sys.stderr)
        return EXIT_BAD_INPUT
    try:
        args = _parser().parse_args(argv)
    except SystemExit as exc:  # --help, --version and argparse errors
        return exc.code if isinstance(exc.code, int) else EXIT_BAD_INPUT
    if args.command is None:
        _parser().print_help()
        return EXIT_BAD_INPUT
    try:
        with cli_words():  # errors keep the flags' names (--set, --out), not the API's
            return _handlers()[args.command](args)
    except FuzzyMujocoError as exc:
        from fuzzy_mujoco.viz.viewer import UnsuitableEnvironment

        print(f"fuzzy-mujoco: error: {one_line(str(exc))}", file=sys.stderr)
        return EXIT_ENVIRONMENT if isinstance(exc, UnsuitableEnvironment) else EXIT_BAD_INPUT
    except KeyboardInterrupt as exc:  # the text, where there is one, says what was stopped (a Ray connect)
        print(f"fuzzy-mujoco: interrupted{': ' + one_line(str(exc)) if str(exc) else ''}", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as exc:  # a bug: one line, the traceback only on request
        if os.environ.get("FUZZY_MUJOCO_DEBUG"):
            raise
        from fuzzy_mujoco.api.catalog import blame

        culprit = blame(exc)  # raised in a plugin's code: the plugin's fault, not ours
        if culprit is not None:
            print(f"fuzzy-mujoco: error: {culprit}", file=sys.stderr)
            return EXIT_BAD_INPUT
        print(
            f"fuzzy-mujoco: internal error: {exc.__class__.__name__}: {one_line(str(exc))[:300]} "
            "(rerun with FUZZY_MUJOCO_DEBUG=1 for the traceback, and please report it)",
            file=sys.stderr,
        )
        return EXIT_INTERNAL


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
