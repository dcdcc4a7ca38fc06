#!/usr/bin/env python
"""Flat memory and the cost of a whole run (issue 10): ``python scripts/bench.py --memory`` runs this.

1. **End-to-end cost.** A long Example-1 run (controller 1 on the arm, rerun off) through ``fm.run`` with
   its run folder written (``output.timeseries: full``, and ``off``), against the same number of bare
   ``mj_step`` calls (the compiled floor: numba calling MuJoCo's C ``mj_step``), interleaved, median of
   the per-repeat ratios. Wall and CPU time (the run's thread CPU against the floor's).
2. **Fixed cost in a sweep.** A sweep worker (:class:`fuzzy_mujoco.study.worker.Runner`) running 100-step
   runs: the whole ``Runner.run`` (config resolution, experiment, chain, metrics, sign report, the row)
   minus the stepping loop's own time, per run. Two cases: runs that only change x(0) (the worker reuses
   its MuJoCo model) and runs that change the payload ``me`` (a new model each run).
3. **Peak RSS** (VmHWM) of a fresh process running a 20 s and a ``--long`` s (default 6000 s) Example-1
   run to a run folder, with ``output.timeseries`` full and off.
4. **Sweep throughput** (``scripts/bench_sweep.py``'s :func:`bench`): 20 s runs on 1 and 2 workers,
   and 1000 runs of 100 steps.

Usage::

    PYTHONPATH=. python scripts/bench_memory.py [--long 6000] [--e2e-duration 200] [--repeats 5] [--no-sweep]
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

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

import fuzzy_mujoco as fm  # noqa: E402 (after the sys.path lines above)
from fuzzy_mujoco.sim.assemble import mj_step_address  # noqa: E402 (after the sys.path lines above)
from fuzzy_mujoco.sim.chain import mj_step_loop  # noqa: E402 (after the sys.path lines above)
from fuzzy_mujoco.sim.experiment import Experiment  # noqa: E402 (after the sys.path lines above)

BASE = "paper/ex1_controller1"  # dt = 1 ms


def _floor(cfg, steps: int) -> tuple[float, float]:
    """(wall s, thread CPU s) of ``steps`` bare compiled mj_step calls on the run's model."""
    plant = Experiment.from_config(cfg).plant
    fn = mj_step_address()
    t, c = time.perf_counter(), time.thread_time()
    mj_step_loop(fn, plant.model._address, plant.data._address, steps)
    return time.perf_counter() - t, time.thread_time() - c


def _whole(overrides: list[str], tmp: str) -> tuple[float, float, int]:
    """(wall s, thread CPU s, steps) of one fm.run with its run folder written."""
    out = tempfile.mkdtemp(dir=tmp)
    t, c = time.perf_counter(), time.thread_time()
    r = fm.run(BASE, overrides, out=os.path.join(out, "r"))
    wall, cpu = time.perf_counter() - t, time.thread_time() - c
    n = r.metrics["n_steps"]
    del r
    return wall, cpu, n


def end_to_end(duration: float, repeats: int) -> dict:
    cfg = fm.load_config(BASE, [f"sim.duration={duration}"])
    out: dict = {"duration_s": duration}
    with tempfile.TemporaryDirectory() as tmp:
        for ts in ("full", "every:10", "off"):
            ov = [f"sim.duration={duration}", f"output.timeseries={ts}"]
            _whole(["sim.duration=0.1"], tmp)  # warm: kernels loaded
            ratios, cpu_ratios, per_step = [], [], []
            for _ in range(repeats):
                w, c, n = _whole(ov, tmp)
                fw, fc = _floor(cfg, n)
                ratios.append(w / fw)
                cpu_ratios.append(c / fc)
                per_step.append(w / n * 1e6)
            out[ts] = {"ratio_wall": statistics.median(ratios), "ratio_cpu": statistics.median(cpu_ratios),
                       "us_per_step": statistics.median(per_step), "steps": n}
    return out


def fixed_cost(n_runs: int = 300) -> dict:
    from fuzzy_mujoco.study.driver import load_spec
    from fuzzy_mujoco.study.expand import Plan
    from fuzzy_mujoco.study.worker import Context, Runner

    class Timed(Runner):
        def execute(self, cfg):
            res = super().execute(cfg)
            self.kernel.append((res.extra["timing"]["kernel_s"], res.extra["timing"]["kernel_cpu_s"]))
            return res

    out = {}
    for label, key in (("same model (x0 varies)", "plant.x0[0]"), ("new model (me varies)", "plant.params.me")):
        spec = load_spec({"base": BASE, "overrides": ["sim.duration=0.1"],
                          "samples": {"n": n_runs + 20, "seed": 1, key: {"uniform": [0.2, 0.3] if "x0" in key
                                                                          else [1.5, 2.5]}}})
        runner = Timed(Context(Plan(spec), tempfile.gettempdir()))
        runner.kernel = []
        for i in range(20):
            runner.run(i)
        runner.kernel.clear()
        t, c = time.perf_counter(), time.thread_time()
        for i in range(20, 20 + n_runs):
            runner.run(i)
        wall, cpu = (time.perf_counter() - t) / n_runs, (time.thread_time() - c) / n_runs
        kw = statistics.fmean(k[0] for k in runner.kernel)
        kc = statistics.fmean(k[1] for k in runner.kernel)
        out[label] = {"run_ms": wall * 1e3, "steps_ms": kw * 1e3, "fixed_ms": (wall - kw) * 1e3,
                      "fixed_cpu_ms": (cpu - kc) * 1e3}
    return out


_RSS_CHILD = """
import os, sys, tempfile
import fuzzy_mujoco as fm
d, ts = sys.argv[1], sys.argv[2]
with tempfile.TemporaryDirectory() as tmp:
    r = fm.run({base!r}, [f"sim.duration={{d}}", f"output.timeseries={{ts}}"], out=os.path.join(tmp, "r"))
    size = os.path.getsize(os.path.join(tmp, "r", "timeseries.npz"))
    steps = r.metrics["n_steps"]
    del r
hwm = next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM"))
print(hwm, size, steps)
"""


def peak_rss(long: float) -> dict:
    out = {}
    env = dict(os.environ, PYTHONPATH=str(ROOT) + os.pathsep + os.environ.get("PYTHONPATH", ""))
    for ts in ("full", "off"):
        for d in (20.0, long):
            t = time.perf_counter()
            p = subprocess.run([sys.executable, "-c", _RSS_CHILD.format(base=BASE), str(d), ts], env=env,
                               capture_output=True, text=True, check=True)
            hwm, size, steps = map(int, p.stdout.split()[-3:])
            out[f"{ts} {d:g} s"] = {"vmhwm_mb": hwm / 1024, "npz_mb": size / 1e6, "steps": steps,
                                    "wall_s": time.perf_counter() - t}
        out[f"{ts}: ratio"] = out[f"{ts} {long:g} s"]["vmhwm_mb"] / out[f"{ts} 20 s"]["vmhwm_mb"]
    return out


def sweep_figures(small: int) -> dict:
    from bench_sweep import bench

    return bench(runs=8, small=small, ray=False)


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--long", type=float, default=6000.0, help="duration of the long RSS run (s)")
    ap.add_argument("--e2e-duration", type=float, default=300.0, help="duration of the end-to-end run (s)")
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--small", type=int, default=1000, help="100-step runs of the small-runs sweep")
    ap.add_argument("--no-sweep", action="store_true", help="skip the sweep throughput figures")
    ap.add_argument("--json", help="also write the figures here")
    args = ap.parse_args(argv)
    fig = {"end_to_end": end_to_end(args.e2e_duration, args.repeats), "fixed_cost": fixed_cost(),
           "peak_rss": peak_rss(args.long)}
    if not args.no_sweep:
        fig["sweep"] = sweep_figures(args.small)
    e = fig["end_to_end"]
    print(f"end to end, {e['duration_s']:g} s Example-1 run with its folder, rerun off, × bare compiled mj_step:")
    for ts in ("full", "every:10", "off"):
        c = e[ts]
        print(f"  output.timeseries={ts:8s}: {c['ratio_wall']:.2f}× wall, {c['ratio_cpu']:.2f}× CPU "
              f"({c['us_per_step']:.2f} µs/step, {c['steps']} steps)")
    print("fixed cost per run in a sweep worker (100-step runs; everything but the steps):")
    for label, c in fig["fixed_cost"].items():
        print(f"  {label:24s}: {c['fixed_ms']:.2f} ms wall, {c['fixed_cpu_ms']:.2f} ms CPU "
              f"(run {c['run_ms']:.2f} ms, steps {c['steps_ms']:.2f} ms)")
    print("peak RSS (VmHWM) of a fresh process running one Example-1 run to a folder:")
    for k, v in fig["peak_rss"].items():
        if isinstance(v, dict):
            print(f"  {k:16s}: {v['vmhwm_mb']:.0f} MB  (timeseries.npz {v['npz_mb']:.0f} MB, {v['steps']} steps, "
                  f"{v['wall_s']:.0f} s)")
        else:
            print(f"  {k:16s}: {v:.3f}")
    for k, v in fig.get("sweep", {}).items():
        print(f"  sweep: {k}: {v:.3g}")
    if args.json:
        Path(args.json).write_text(json.dumps(fig, indent=2))
    return fig


if __name__ == "__main__":
    main()
