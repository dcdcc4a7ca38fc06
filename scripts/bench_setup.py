#!/usr/bin/env python
"""The engine's per-run work around the compiled chain, piece by piece, against an older revision, in one
process (docs/speed_setup.md).

    PYTHONPATH=. python scripts/bench_setup.py [--against 59d7832] [--rounds 15]

Each piece is timed as a run of a sweep worker calls it (Example 1, controller 1, 20 s, so 8192-row
chunks): the set-up's :func:`~fuzzy_mujoco.sim.assemble.assemble` (with the RunPlan's copy of four
stages in it), the entry-point memo's lookup (:func:`~fuzzy_mujoco.sim.entry_memo.known_entry`, its key
in it), the recorder's named views at its start and its write of each chunk (three a run, the views in
it), and the MjData pool's hand-out and return.
The older revision's modules (``git show REV:PATH``) are loaded beside this tree's under other names and
the two alternate, round after round; the figure is the median CPU time (``time.thread_time``) of a
call, robust to other processes' load. Only pieces whose old module runs on its own are compared (the old
``engine._setup`` would call this tree's ``assemble``).
"""

from __future__ import annotations

import argparse
import importlib.util
import os
import statistics
import subprocess  # nosec B404 - git show of this repository
import sys
import tempfile
import time
import timeit
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parent.parent
OLD = {
    "kernel_load": "fuzzy_mujoco/sim/kernel_load.py",
    "data_pool": "fuzzy_mujoco/plants/data_pool.py",
    "run_plan": "fuzzy_mujoco/sim/run_plan.py",
    "assemble": "fuzzy_mujoco/sim/assemble.py",
    "engine": "fuzzy_mujoco/sim/engine.py",
}


def _load_old(rev: str, name: str, path: str, folder: Path) -> object:
    src = subprocess.run(["git", "-C", str(ROOT), "show", f"{rev}:{path}"], check=True, capture_output=True).stdout
    file = folder / f"old_{name}.py"
    file.write_bytes(src)
    pkg = path.rsplit("/", 1)[0].replace("/", ".")
    spec = importlib.util.spec_from_file_location(f"{pkg}.old_{name}", file)
    if spec is None or spec.loader is None:
        raise ImportError(path)
    mod = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = mod
    spec.loader.exec_module(mod)
    return mod


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--against", default="59d7832", help="the older revision (default: the session's main)")
    ap.add_argument("--rounds", type=int, default=15)
    a = ap.parse_args()

    from numba.core.caching import Cache

    import fuzzy_mujoco as fm
    from fuzzy_mujoco.config.plan_builder import build_plan
    from fuzzy_mujoco.plants import data_pool as DP
    from fuzzy_mujoco.sim import assemble as A
    from fuzzy_mujoco.sim import engine as E
    from fuzzy_mujoco.sim import entry_memo as M
    from fuzzy_mujoco.sim import run_plan as RP
    from fuzzy_mujoco.sim.experiment import Experiment

    ours = Cache.load_overload
    with tempfile.TemporaryDirectory() as tmp:
        old = {k: _load_old(a.against, k, p, Path(tmp)) for k, p in OLD.items()}
    Cache.load_overload = ours  # type: ignore[method-assign]  # this tree's cache loader, not the old one's
    oK, oDP, oRP, oA, oE = (old[k] for k in ("kernel_load", "data_pool", "run_plan", "assemble", "engine"))
    plan = build_plan(fm.load_config("paper/ex1_controller1", ["sim.duration=20.0", "output.timeseries=off"]))
    E.run(plan, experiment=Experiment.from_config(plan))  # the chain loaded, its entry point known
    exp = Experiment.from_config(plan)
    lp = E._setup(exp, False, False, None, None, None)
    asm, args, model = lp.asm, lp.args + (0, 0), exp.plant.model
    old_asm = oA.assemble(exp, compiled=True, chunk=8192, fallback=True)
    old_rec, rec = oE.Recorder(20000, old_asm, 0), E.Recorder(20000, asm, 0)
    oK._remember(lp.disp, args, lp.loop)  # both memos hold the answer
    stage = plan.reference.params
    pairs = {  # name: (old, new, calls a run)
        "assemble (set-up)": (
            lambda: oA.assemble(exp, compiled=True, chunk=8192, fallback=True),
            lambda: A.assemble(exp, compiled=True, chunk=8192, fallback=True, zeroed=False),
            1,
        ),
        "known_entry (set-up)": (
            lambda: oK.known_entry(lp.disp, args),
            lambda: M.known_entry(lp.disp, args),
            1,
        ),
        "  its key, _fingerprint": (
            lambda: oK._fingerprint(args),
            lambda: M._fingerprint(args),
            1,
        ),
        "chunk_views": (
            lambda: oE.chunk_views(asm.buffers, 8192, old_asm),
            lambda: A.chunk_views(asm.buffers, 8192, asm),
            1,
        ),
        "Recorder.write": (
            lambda: old_rec.write(asm.buffers, 0, 8192),
            lambda: rec.write(asm.buffers, 0, 8192),
            3,
        ),
        "new_data + recycle_data": (
            lambda: oDP.recycle_data(oDP.new_data(model)),
            lambda: DP.recycle_data(DP.new_data(model)),
            1,
        ),
        "  fresh_copy (a stage)": (
            lambda: oRP.fresh_copy(stage),
            lambda: RP.fresh_copy(stage),
            4,
        ),
    }
    n = {k: 30 if "assemble" in k else 300 for k in pairs}
    res: dict[str, tuple[list[float], list[float]]] = {k: ([], []) for k in pairs}
    for _ in range(a.rounds):
        for k, (fo, fn, _) in pairs.items():
            res[k][0].append(timeit.timeit(fo, number=n[k], timer=time.thread_time) / n[k])
            res[k][1].append(timeit.timeit(fn, number=n[k], timer=time.thread_time) / n[k])
    print(f"against {a.against}, load {os.getloadavg()[0]:.1f}, median of {a.rounds} interleaved rounds, CPU µs")
    print(f"{'piece':26s} {'old':>8s} {'new':>8s} {'ratio':>6s} {'calls/run':>9s} {'saved/run':>9s}")
    total = 0.0
    for k, (o, nw) in res.items():
        mo, mn = 1e6 * statistics.median(o), 1e6 * statistics.median(nw)
        calls = pairs[k][2]
        saved = (mo - mn) * calls if not k.startswith("  ") else 0.0  # indented: inside the piece above
        total += saved
        print(f"{k:26s} {mo:8.1f} {mn:8.1f} {mn / mo:6.2f} {calls:9d} {saved:9.1f}")
    print(f"{'in all, a run':26s} {'':8s} {'':8s} {'':6s} {'':9s} {total:9.1f}")


if __name__ == "__main__":
    main()
