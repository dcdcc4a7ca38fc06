"""``fuzzy-mujoco sweep SPEC.yaml`` and ``fuzzy-mujoco compare RUN_OR_SWEEP ...``: studies of many runs.

``sweep`` runs every grid point × sample of a spec (:mod:`fuzzy_mujoco.study.spec`) on all cores or on
Ray, writes the sweep folder (``sweep.yaml``, ``results.csv``, ``results.parquet``) and prints a summary
with the best and worst runs. Exit code: 0 every run completed, 3 finished with failures (some run diverged
or failed, a run whose worker died twice included), 4 the sweep was stopped (SIGINT/SIGTERM;
``--resume DIR`` finishes it), 2 a bad spec or option or an unreachable ``--ray-address``.
``compare`` writes overlay figures and a metrics table of runs, and metric-versus-parameter plots of sweeps.

Wiring (in :mod:`fuzzy_mujoco.cli.main`): ``add_parsers(sub)`` after the other sub-commands, and
``**handlers()`` in the dispatch table.
"""

from __future__ import annotations

import argparse
import signal
import sys
from collections.abc import Callable


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``sweep`` and ``compare`` sub-commands to the ``fuzzy-mujoco`` parser."""
    sw = subparsers.add_parser("sweep", help="run a grid / Monte-Carlo study of many runs on all cores or on Ray")
    sw.add_argument("spec", nargs="?", metavar="SPEC.yaml", help="the sweep spec (optional with --resume)")
    sw.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="KEY=VALUE",
        help="grid.KEY=[...], samples.KEY={...}, samples.n=N, seed=S change the spec; any other "
        "dotted key overrides the base config of every run",
    )
    sw.add_argument("--out", metavar="DIR", help="the new sweep folder (default: sweeps/<time>-<spec name>)")
    sw.add_argument("--workers", type=int, metavar="N", help="parallel runs (default: all cores)")
    sw.add_argument(
        "--backend", choices=("local", "ray"), default="local", help="local processes (default) or Ray tasks"
    )
    sw.add_argument(
        "--local-mode",
        choices=("process", "thread"),
        default=None,
        help="local workers as processes (default, measured faster) or threads",
    )
    sw.add_argument(
        "--ray-address",
        metavar="ADDR",
        help="an existing Ray cluster (e.g. ray://head:10001 or auto); default: a local instance",
    )
    sw.add_argument("--resume", metavar="DIR", help="finish an interrupted sweep: run only its missing runs")
    sw.add_argument(
        "--rank-by",
        metavar="METRIC",
        help="column of the best/worst runs in the summary (default: rank_by of the spec, rms_error_tail.1)",
    )
    sw.add_argument("--quiet", action="store_true", help="no progress bar and no summary")
    sw.add_argument(
        "--progress",
        choices=("auto", "on", "off"),
        default="auto",
        help="the progress bar on stderr (auto: when stderr is a terminal)",
    )
    cp = subparsers.add_parser("compare", help="overlay runs, tabulate their metrics, plot sweeps against parameters")
    cp.add_argument("paths", nargs="+", metavar="RUN_OR_SWEEP", help="run folders and/or sweep folders")
    cp.add_argument(
        "--by",
        metavar="KEY",
        help="label runs by this config key (default: every key that differs); "
        "for a sweep, the swept key on the x axis",
    )
    cp.add_argument(
        "--metric", default=None, metavar="COLUMN", help="metric of the sweep plots (default: rms_error_tail.1)"
    )
    cp.add_argument("--out", metavar="DIR", help="folder for the figures and tables (default: ./compare)")
    cp.add_argument(
        "--rerun",
        choices=("off", "save"),
        default="off",
        help="save: also compare.rrd with each run under its own entity prefix",
    )


def _summary(outcome, rank_by: str) -> list[str]:
    from fuzzy_mujoco.study.driver import _rank
    from fuzzy_mujoco.study.results import ResultsTable

    counts = ", ".join(f"{v} {k}" for k, v in sorted(outcome.counts.items())) or "no runs"
    lines = [
        (
            f"sweep {outcome.folder}: {sum(outcome.counts.values())}/{outcome.n_runs} runs ({counts}) "
            f"in {outcome.wall_time:.3g} s"
        )
    ]
    if outcome.missing:
        lines.append(f"stopped with {outcome.missing} runs left: fuzzy-mujoco sweep --resume {outcome.folder}")
    best, worst = outcome.best, outcome.worst
    if rank_by != outcome.rank_by:
        rows = ResultsTable(outcome.folder, []).rows()
        best, worst = _rank(rows, rank_by)
    if not best:
        lines.append(f"no run has a finite {rank_by}")
        return lines

    def fmt(r):
        where = ", ".join(f"{k}={r[k]}" for k in outcome.swept[:5])
        return f"  run {r['run']}: {rank_by} = {float(r[rank_by]):.4g}  ({where})"

    lines.append(f"best by {rank_by}:")
    lines += [fmt(r) for r in best]
    lines.append(f"worst by {rank_by}:")
    lines += [fmt(r) for r in worst]
    return lines


def cmd_sweep(args: argparse.Namespace) -> int:
    """Run (or resume) a sweep; print its summary; exit 0 / 3 / 4 as the module docstring says."""
    from fuzzy_mujoco.study.driver import run_sweep

    show = args.progress == "on" or (args.progress == "auto" and sys.stderr.isatty())
    # SIGTERM before the sweep's own stop handler is in place (checking the runs, connecting to Ray)
    # ends the command as Ctrl-C does: exit 4, never a bare signal status
    signal.signal(signal.SIGTERM, signal.default_int_handler)
    outcome = run_sweep(
        args.spec,
        sets=args.sets,
        out=args.out,
        workers=args.workers,
        backend=args.backend,
        ray_address=args.ray_address,
        resume=args.resume,
        progress=show and not args.quiet,
        local_mode=args.local_mode,
        notice=lambda text: print(f"fuzzy-mujoco: {text}", file=sys.stderr),
    )
    if not args.quiet:
        print("\n".join(_summary(outcome, args.rank_by or outcome.rank_by)))
    return outcome.exit_code


def cmd_compare(args: argparse.Namespace) -> int:
    from fuzzy_mujoco.study.compare import compare

    for path in compare(args.paths, by=args.by, out=args.out, metric=args.metric, rerun=args.rerun):
        print(path)
    return 0


def handlers() -> dict[str, Callable[[argparse.Namespace], int]]:
    """Sub-command name → handler, for the dispatch table of :func:`fuzzy_mujoco.cli.main.main`."""
    return {"sweep": cmd_sweep, "compare": cmd_compare}
