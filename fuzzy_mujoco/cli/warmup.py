"""``fuzzy-mujoco warmup``: compile every built-in chain into numba's cache ahead, for CI images and clusters.

numba compiles one loop per set of stages (controller, plant, reference, disturbance, ...) the first time
it meets it, 10-40 s each on 2 cores, and caches it on disk (``NUMBA_CACHE_DIR``, else beside the
package). ``warmup`` meets them all once: every built-in controller on every built-in plant with the
default stages, and every packaged ``paper/*`` experiment, each run for one step. The first chain is
compiled alone (it caches the stages every chain shares: reference, tracker, recorder, mj_step), the rest
in ``--jobs`` processes at once. Later runs of those chains only load the cache (well under 1 s).

Wiring (in :mod:`fuzzy_mujoco.cli.main`): ``add_parser(sub)`` and ``**handlers()``.
"""

from __future__ import annotations

import argparse
import os
import sys
import time
from collections.abc import Callable, Sequence
from concurrent.futures import ProcessPoolExecutor
from multiprocessing import get_context


def builtin_chains(controllers: Sequence[str] | None = None, plants: Sequence[str] | None = None,
                   paper: bool = True) -> list[tuple[str, list[str]]]:  # fmt: skip
    """(label, config overrides or ``@paper/NAME``) of every chain :func:`warm` compiles."""
    from fuzzy_mujoco.controllers.controller import CONTROLLERS as CTRL_REGISTRY
    from fuzzy_mujoco.errors import ConfigError
    from fuzzy_mujoco.plants.plant import PLANTS as PLANT_REGISTRY

    CTRL_REGISTRY.names()  # registers the built-ins (the classes loaded here; entry points stay unloaded)
    PLANT_REGISTRY.names()
    CONTROLLERS, PLANTS = CTRL_REGISTRY.classes, PLANT_REGISTRY.classes

    for given, known, what in ((controllers, CONTROLLERS, "--controller"), (plants, PLANTS, "--plant")):
        for name in given or ():
            if name not in known:
                raise ConfigError(f"{what} {name!r}: expected a built-in one of {', '.join(sorted(known))}")
    ctrls = list(controllers) if controllers else sorted(CONTROLLERS)
    plts = list(plants) if plants else sorted(PLANTS)
    jobs = [
        (f"controller {c!r} on plant {p!r}", [f"plant.type={p}", f"controller.type={c}"]) for p in plts for c in ctrls
    ]
    if paper and not controllers and not plants:
        jobs += [(f"paper/ex{i}_controller{j}", [f"@paper/ex{i}_controller{j}"]) for i in (1, 2) for j in (1, 2, 3)]
    return jobs


def warm_one(label: str, spec: list[str]) -> tuple[str, str, float]:
    """Run one chain for one step; (label, ``compiled`` | ``cached`` | ``failed: ...``, seconds)."""
    t0 = time.perf_counter()
    try:
        from fuzzy_mujoco.config.loader import load_config, load_plan
        from fuzzy_mujoco.errors import ConfigError
        from fuzzy_mujoco.io.resources import config_path
        from fuzzy_mujoco.sim.engine import run

        path, sets = (config_path(spec[0][1:]), []) if spec and spec[0].startswith("@") else (None, spec)
        try:
            step = load_plan(path, sets).sim.timestep
            cfg = load_config(path, [*sets, f"sim.duration={step}", "output.timeseries=off"])
        except ConfigError as exc:  # a pairing the controller does not support: nothing to compile
            return label, f"skipped: {str(exc).splitlines()[0]}"[:200], time.perf_counter() - t0
        res = run(cfg, engine="compiled")
        state = "compiled" if res.extra["timing"].get("compile_s", 0.0) > 0 else "cached"
    except Exception as exc:  # noqa: BLE001 - one chain's failure is reported, the others still warm
        state = f"failed: {exc.__class__.__name__}: {str(exc).splitlines()[0] if str(exc) else ''}"[:200]
    return label, state, time.perf_counter() - t0


def warm(
    chains: list[tuple[str, list[str]]], jobs: int = 2, report: Callable[[str], None] | None = None
) -> list[tuple[str, str, float]]:
    """Compile ``chains`` (:func:`builtin_chains`): the first alone, then the rest on ``jobs`` processes."""
    say = report or (lambda line: None)
    out: list[tuple[str, str, float]] = []

    def done(row: tuple[str, str, float]) -> None:
        out.append(row)
        say(f"{row[0]}: {row[1]} ({row[2]:.1f} s)")

    if not chains:
        return out
    done(warm_one(*chains[0]))
    rest = chains[1:]
    if jobs <= 1 or len(rest) <= 1:
        for c in rest:
            done(warm_one(*c))
        return out
    # spawn: a fresh interpreter per worker (no LLVM state forked from this process); each compiles its
    # chain in one process (the cores are the pool's: no second compile process per chain)
    from fuzzy_mujoco.sim.kernel_load import JOBS_ENV

    ctx = get_context("spawn")
    with ProcessPoolExecutor(
        max_workers=min(jobs, len(rest)), mp_context=ctx, initializer=os.environ.__setitem__, initargs=(JOBS_ENV, "1")
    ) as pool:
        for row in pool.map(warm_one, *zip(*rest)):
            done(row)
    return out


def add_parser(sub: argparse._SubParsersAction) -> None:
    """Add ``warmup`` to the ``fuzzy-mujoco`` parser."""
    w = sub.add_parser(
        "warmup",
        help="compile every built-in controller's chain into numba's cache ahead (CI images, clusters)",
        description=__doc__.split("\n\n")[1] if __doc__ else None,
    )
    w.add_argument("--controller", dest="controllers", action="append", metavar="NAME",
                   help="only this built-in controller (repeatable; default: all)")  # fmt: skip
    w.add_argument("--plant", dest="plants", action="append", metavar="NAME",
                   help="only this built-in plant (repeatable; default: all)")  # fmt: skip
    w.add_argument("--jobs", type=int, default=None, metavar="N",
                   help="processes compiling at once after the first chain (default: the cores, at most 2)")  # fmt: skip


def cmd_warmup(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco warmup``: one line per chain; exit 0, or 1 if any chain failed to compile."""
    from fuzzy_mujoco.errors import ConfigError

    jobs = args.jobs if args.jobs is not None else max(1, min(2, os.cpu_count() or 1))
    if jobs < 1:
        raise ConfigError(f"--jobs: expected an integer >= 1, got {jobs}")
    chains = builtin_chains(args.controllers, args.plants)
    t0 = time.perf_counter()
    print(f"fuzzy-mujoco: warming numba's cache: {len(chains)} chains on {jobs} process(es)...", file=sys.stderr)
    rows = warm(chains, jobs, lambda line: print(line, flush=True))
    failed = [r for r in rows if r[1].startswith("failed")]
    n = {k: sum(r[1].startswith(k) for r in rows) for k in ("compiled", "cached", "skipped")}
    print(f"warmup: {n['compiled']} compiled, {n['cached']} already cached, {n['skipped']} skipped, "
          f"{len(failed)} failed in {time.perf_counter() - t0:.1f} s")  # fmt: skip
    return 1 if failed else 0


def handlers() -> dict[str, Callable[[argparse.Namespace], int]]:
    """Sub-command name → handler, for the dispatch table of :func:`fuzzy_mujoco.cli.main.main`."""
    return {"warmup": cmd_warmup}
