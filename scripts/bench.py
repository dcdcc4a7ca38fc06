"""Cost per physics step of the closed loop against the cost of the physics alone.

Measured in one process, per physics step, median of ``--repeats`` runs after a warm-up:

1. the floor: a bare Python loop of ``mujoco.mj_step`` on the same compiled model (and the same loop
   compiled, calling MuJoCo's C ``mj_step`` from numba);
2. the full closed loop of each controller on both plants, in-memory recording, rerun off;
3. the same with rerun saving to a file (``RerunSink("save")``);
4. controller 3 on the arm as the rule base grows (3, 5, 7 triangular sets per input: 243 + 81,
   3125 + 625, 16807 + 2401 rules).

Each repeat measures the floor and the case back to back and ``ratio_to_floor`` is the median of the
per-repeat ratios, which cancels most of the drift of a shared machine. The closed-loop figure is the
runner's own loop time (``RunResult.wall_time``); ``run_us`` adds building the recorder, packing the
arrays and the metrics (once per run). The reference numpy loop is timed once on a short run for scale.
The first-call cost (numba compiling the kernels into an empty cache) and the cached cost are measured
in fresh subprocesses.

Usage::

    python scripts/bench.py [--steps 50000] [--repeats 7] [--json bench.json]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# One BLAS thread: building a controller with a large rule base calls numpy reductions that wake OpenBLAS's
# worker threads, which then spin for ~0.1 s and, on a 2-core machine, slow the next measurement by up to 60%.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import mujoco  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fuzzy_mujoco.config.loader import load_config  # noqa: E402
from fuzzy_mujoco.sim.experiment import Experiment  # noqa: E402
from fuzzy_mujoco.sim import compiled as engine  # noqa: E402
from fuzzy_mujoco.sim.runner import simulate  # noqa: E402

DT = 1e-4  # s: 0.1 ms, small enough for every controller (controller 3 on the arm diverges at 1 ms)
CONTROLLERS = ("direct", "indirect", "nussbaum")
PLANTS = ("arm", "academic")


def _cfg(plant: str, controller: str, steps: int, n_sets: int = 3):
    return load_config(None, [
        f"plant.type={plant}", f"controller.type={controller}", f"sim.timestep={DT}",
        f"sim.duration={steps * DT}", f"controller.fuzzy.universe.n_sets={n_sets}",
    ])


def _fresh(cfg) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The model and data of a new experiment: the same compiled model, reset to the run's x0."""
    plant = Experiment.from_config(cfg).plant
    return plant.model, plant.data


def _python_floor(cfg, steps: int) -> float:
    model, data = _fresh(cfg)
    step = mujoco.mj_step
    t = time.perf_counter()
    for _ in range(steps):
        step(model, data)
    return (time.perf_counter() - t) / steps * 1e6


def _compiled_floor(cfg, steps: int) -> float:
    from fuzzy_mujoco.sim import kernels

    model, data = _fresh(cfg)
    fn = engine.mj_step_address()
    t = time.perf_counter()
    kernels.mj_step_loop(fn, model._address, data._address, steps)
    return (time.perf_counter() - t) / steps * 1e6


def _closed_loop(cfg, rerun_dir: str | None) -> tuple[float, float, str]:
    """(loop µs/step, whole-run µs/step, status) of one compiled run; the experiment is prebuilt."""
    exp = Experiment.from_config(cfg)
    sinks = ()
    if rerun_dir is not None:
        from fuzzy_mujoco.viz.rerun_log import RerunSink

        fd, path = tempfile.mkstemp(suffix=".rrd", dir=rerun_dir)
        os.close(fd)
        sinks = (RerunSink("save", path=path),)
    t = time.perf_counter()
    res = engine.run(cfg, experiment=exp, sinks=sinks, engine="compiled")
    for s in sinks:
        s.close()  # the flush to disk belongs to the cost of saving
    whole = time.perf_counter() - t
    n = max(1, res.metrics["n_steps"])
    return res.wall_time / n * 1e6, whole / n * 1e6, res.status


def measure(cfg, steps: int, repeats: int, rerun_dir: str | None = None) -> dict:
    _closed_loop(cfg, rerun_dir)  # warm-up (loads the kernels, touches the buffers)
    _python_floor(cfg, min(steps, 5000))
    loop, whole, floor, ratio = [], [], [], []
    status = ""
    for _ in range(repeats):
        f = _python_floor(cfg, steps)
        lo, wh, status = _closed_loop(cfg, rerun_dir)
        loop.append(lo)
        whole.append(wh)
        floor.append(f)
        ratio.append(lo / f)
    return {
        "us_per_step": statistics.median(loop),
        "ratio_to_floor": statistics.median(ratio),
        "run_us_per_step": statistics.median(whole),
        "per_run_ms": statistics.median(w - lo for w, lo in zip(whole, loop)) * steps * 1e-3,
        "floor_us_per_step": statistics.median(floor),
        "status": status,
        "rules": [int(b.n_rules) for b in Experiment.from_config(cfg).controller.bases],
    }


def reference_cost(cfg, steps: int = 2000) -> float:
    cfg = dict(cfg)
    cfg["sim"] = dict(cfg["sim"], duration=steps * DT)
    res = simulate(cfg)
    return res.wall_time / max(1, res.metrics["n_steps"]) * 1e6


_PROBE = r"""
import sys, time
t0 = time.perf_counter()
sys.path.insert(0, {root!r})
from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim import compiled as engine
cfg = load_config(None, ["controller.type=nussbaum", "sim.timestep=1e-4", "sim.duration=0.01"])
t1 = time.perf_counter()
engine.run(cfg, engine="compiled")
t2 = time.perf_counter()
engine.run(cfg, engine="compiled")
t3 = time.perf_counter()
print(t1 - t0, t2 - t1, t3 - t2)
"""


def compile_times() -> dict:
    """First compiled run in a fresh process with an empty numba cache, then with the cache filled."""
    out = {}
    with tempfile.TemporaryDirectory() as cache:
        env = dict(os.environ, NUMBA_CACHE_DIR=cache)
        for label in ("fresh_cache", "cached"):
            txt = subprocess.run([sys.executable, "-c", _PROBE.format(root=str(ROOT))], env=env, check=True,
                                 capture_output=True, text=True).stdout.split()
            imp, first, second = (float(v) for v in txt[-3:])
            out[label] = {"import_s": imp, "first_run_s": first, "second_run_s": second}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=50000, help="physics steps per timed run, at dt = 0.1 ms (default: 50000)")
    ap.add_argument("--repeats", type=int, default=7, help="timed runs per case, >= 5 (default: 7)")
    ap.add_argument("--json", metavar="PATH", help="also write the figures to this JSON file")
    ap.add_argument("--no-compile-probe", action="store_true", help="skip the two fresh subprocesses that time numba compiling into an empty cache and loading from it")
    args = ap.parse_args(argv)
    steps, reps = args.steps, max(5, args.repeats)
    cases: dict[str, dict] = {}
    floors: dict[str, dict] = {}
    for plant in PLANTS:
        cfg = _cfg(plant, "direct", steps)
        _compiled_floor(cfg, 1000)
        py = [_python_floor(cfg, steps) for _ in range(reps)]
        cc = [_compiled_floor(cfg, steps) for _ in range(reps)]
        floors[plant] = {"python_us_per_step": statistics.median(py), "compiled_us_per_step": statistics.median(cc)}
    with tempfile.TemporaryDirectory() as tmp:
        for plant in PLANTS:
            for ctrl in CONTROLLERS:
                cfg = _cfg(plant, ctrl, steps)
                r = measure(cfg, steps, reps)
                r["reference_us_per_step"] = reference_cost(cfg)
                cases[f"{plant}/{ctrl}"] = r
                cases[f"{plant}/{ctrl}+rerun"] = measure(cfg, steps, reps, rerun_dir=tmp)
        for n in (3, 5, 7):
            cases[f"arm/nussbaum/{n}sets"] = measure(_cfg("arm", "nussbaum", steps, n), steps, reps)
    base = cases["arm/nussbaum/3sets"]["ratio_to_floor"]
    for n in (3, 5, 7):  # through the floor ratios, which cancel the machine's drift between the cases
        c = cases[f"arm/nussbaum/{n}sets"]
        c["ratio_to_3sets"] = c["ratio_to_floor"] / base
    compile_info = None if args.no_compile_probe else compile_times()

    print(f"floor (bare mj_step loop), µs/step, dt = {DT:g} s, {steps} steps, median of {reps}:")
    for plant, f in floors.items():
        print(f"  {plant:9s} python {f['python_us_per_step']:.2f}   compiled {f['compiled_us_per_step']:.2f}")
    print()
    print(f"{'case':24s} {'rules':>11s} {'µs/step':>8s} {'×floor':>7s} {'run µs':>7s} {'+ms/run':>8s} "
          f"{'ref µs':>7s}  status")
    for name, c in cases.items():
        rules = "+".join(map(str, c["rules"]))
        ref = f"{c['reference_us_per_step']:7.0f}" if "reference_us_per_step" in c else " " * 7
        extra = f"  ({c['ratio_to_3sets']:.2f}× 3 sets)" if "ratio_to_3sets" in c else ""
        print(f"{name:24s} {rules:>11s} {c['us_per_step']:8.2f} {c['ratio_to_floor']:7.2f} "
              f"{c['run_us_per_step']:7.2f} {c['per_run_ms']:8.1f} {ref}  {c['status']}{extra}")
    print("µs/step: the loop (RunResult.wall_time); run µs: the whole engine.run call (+ sink close), whose "
          "fixed part per run is +ms/run (recorder, packing, metrics, the plant's sign report).")
    if compile_info:
        print()
        for label, v in compile_info.items():
            print(f"{label:12s} import {v['import_s']:.2f} s, first compiled run {v['first_run_s']:.2f} s, "
                  f"second {v['second_run_s']:.3f} s")
    if args.json:
        Path(args.json).write_text(json.dumps(
            {"dt": DT, "steps": steps, "repeats": reps, "floor": floors, "cases": cases, "compile": compile_info},
            indent=2))
    return 0


if __name__ == "__main__":
    sys.exit(main())
