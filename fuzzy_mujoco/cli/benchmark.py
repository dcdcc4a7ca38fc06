"""``fuzzy-mujoco benchmark``: the standard suite and robustness margins, one report folder.

Scores the condition library's built-in controllers plus every ``--controller NAME`` (any registered
controller, a plugin included; ``--set NAME:KEY=VALUE`` overrides one controller's ``controller.*``),
reusing cached results of controllers whose key (library, entry, class source, package version) is
unchanged. Exit code 0 when the report is written, 2 for bad input, 4 when stopped.

Wiring (in :mod:`fuzzy_mujoco.cli.main`): ``add_parsers(sub)`` and ``**handlers()``.
"""

from __future__ import annotations

import argparse
import sys
from collections.abc import Callable


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``benchmark`` sub-command."""
    bm = subparsers.add_parser(
        "benchmark",
        help="score controllers on the standard suite and robustness margins; write one report folder",
        description="Run the benchmark of fuzzy_mujoco/configs/benchmark/conditions.yaml for the built-in "
        "controllers and any --controller NAME; write results.csv, margins.csv, report.md and figures. "
        "Example: fuzzy-mujoco benchmark --controller example_pid --out bench-pid",
    )
    bm.add_argument(
        "--controller",
        dest="controllers",
        action="append",
        default=[],
        metavar="NAME",
        help="also score this registered controller (a plugin included); repeatable",
    )
    bm.add_argument(
        "--set",
        dest="sets",
        action="append",
        default=[],
        metavar="NAME:KEY=VALUE",
        help="override one controller's key, e.g. --set example_pid:controller.kp=80",
    )
    bm.add_argument("--only", action="store_true", help="score only the --controller ones (no built-ins)")
    bm.add_argument(
        "--out", metavar="DIR", default="benchmark", help="the report folder (new or empty; default ./benchmark)"
    )
    bm.add_argument("--library", metavar="YAML", help="a condition library (default: the packaged one)")
    bm.add_argument(
        "--cache",
        metavar="DIR",
        default="sweeps/benchmark-cache",
        help="where controllers' results are kept by key (default sweeps/benchmark-cache)",
    )
    bm.add_argument("--no-cache", action="store_true", help="run everything and keep nothing")
    bm.add_argument("--workers", type=int, metavar="N", help="parallel runs (default: all cores)")
    bm.add_argument("--backend", choices=("local", "ray"), default="local", help="local processes or Ray tasks")
    bm.add_argument("--ray-address", metavar="ADDR", help="an existing Ray cluster (default: a local instance)")
    bm.add_argument("--no-figures", action="store_true", help="tables and report.md only")
    bm.add_argument("--quiet", action="store_true", help="no progress lines")


def cmd_benchmark(args: argparse.Namespace) -> int:
    from fuzzy_mujoco.study.benchmark_suite import benchmark

    def log(text: str) -> None:
        if not args.quiet:
            print(text, file=sys.stderr, flush=True)

    report = benchmark(
        args.controllers,
        sets=args.sets,
        out=args.out,
        library=args.library,
        cache=None if args.no_cache else args.cache,
        builtins=not args.only,
        workers=args.workers,
        backend=args.backend,
        ray_address=args.ray_address,
        progress=not args.quiet and sys.stderr.isatty(),
        figures=not args.no_figures,
        log=log,
    )
    cached = sum(bool(r["cached"]) for r in report.results)
    print(
        f"benchmark {report.folder}: {len(report.results)} controllers ({cached} from the cache), "
        f"{report.runs} runs in {report.wall_time:.1f} s; {report.folder / 'report.md'}"
    )
    return 0


def handlers() -> dict[str, Callable[[argparse.Namespace], int]]:
    """Sub-command name → handler."""
    return {"benchmark": cmd_benchmark}
