#!/usr/bin/env python
"""Sweep throughput: runs per second of 20 s Example-1 runs on 1 worker and on all cores, locally
(processes and threads) and on a local Ray instance; and 1000 runs of 100 steps each.

    PYTHONPATH=. python scripts/bench_sweep.py [--runs 16] [--small 1000] [--no-ray] [--out docs/studies/bench_sweep.md]

Efficiency = (runs/s with W workers) / (W × runs/s with 1 worker); the issue's target is ≥ 0.85.
The wall time of each sweep is the whole call of :func:`fuzzy_mujoco.study.driver.run_sweep`
(checking every run, the folder, the workers' start, the runs and the final table).
:func:`bench` returns the figures as a dict, for ``scripts/bench.py``.
"""

from __future__ import annotations

import argparse
import os
import sys
import tempfile
import time
from pathlib import Path

from fuzzy_mujoco.study.backends import default_workers
from fuzzy_mujoco.study.driver import run_sweep


def _spec(n_runs: int, duration: float) -> dict:
    # n_runs distinct payloads so no two runs are the same (sample draws per run index)
    return {"base": "paper/ex1_controller1", "overrides": [f"sim.duration={duration}"],
            "samples": {"n": n_runs, "seed": 1, "plant.params.me": {"uniform": [1.5, 2.5]}}}


CPU: dict[str, float] = {}  # CPU seconds (this process and its reaped children) of the last _time call


def _time(spec: dict, workers: int, backend: str = "local", mode: str | None = None) -> tuple[float, int]:
    with tempfile.TemporaryDirectory() as tmp:
        c0 = os.times()
        t0 = time.perf_counter()
        o = run_sweep(spec, out=Path(tmp) / "s", workers=workers, backend=backend, local_mode=mode)
        wall = time.perf_counter() - t0
        c1 = os.times()
    CPU["last"] = sum(getattr(c1, k) - getattr(c0, k) for k in ("user", "system", "children_user", "children_system"))
    if o.counts.get("completed") != o.n_runs:
        raise RuntimeError(f"bench sweep did not complete: {o.counts}")
    return wall, o.n_runs


def bench(runs: int = 16, small: int = 1000, ray: bool = True) -> dict[str, float]:
    """The figures: runs/s and efficiency per backend, and the wall time of ``small`` 100-step runs."""
    w = default_workers()
    out: dict[str, float] = {"workers": w}
    _time(_spec(2, 0.01), 1)  # loads the compiled kernels once, outside every timing
    t1, n = _time(_spec(runs, 20.0), 1)
    out["1 worker: runs/s"] = n / t1
    out["1 worker: CPU s per run"] = cpu1 = CPU["last"] / n
    for mode in ("process", "thread"):
        tw, n = _time(_spec(runs * w, 20.0), w, mode=mode)
        out[f"{w} workers ({mode}): runs/s"] = n / tw
        out[f"{w} workers ({mode}): efficiency"] = (n / tw) / (w * out["1 worker: runs/s"])
        # what the backend itself costs, whatever else runs on the machine: CPU per run against 1 worker's
        out[f"{w} workers ({mode}): CPU s per run"] = CPU["last"] / n
        out[f"{w} workers ({mode}): CPU efficiency"] = cpu1 / (CPU["last"] / n)
    if ray:
        tr, n = _time(_spec(runs * w, 20.0), w, backend="ray")
        out[f"ray, {w} workers (incl. start): runs/s"] = n / tr
        out[f"ray, {w} workers (incl. start): efficiency"] = (n / tr) / (w * out["1 worker: runs/s"])
        import ray as _ray

        from fuzzy_mujoco.study.backends import start_ray

        start_ray(None, w)  # an instance that is already up, as on a cluster: the sweep reuses it
        try:
            _time(_spec(2 * w, 0.01), w, backend="ray")  # the workers import the package once
            tr, n = _time(_spec(runs * w, 20.0), w, backend="ray")
        finally:
            _ray.shutdown()
        out[f"ray, {w} workers (instance up): runs/s"] = n / tr
        out[f"ray, {w} workers (instance up): efficiency"] = (n / tr) / (w * out["1 worker: runs/s"])
    for mode in ("process", "thread"):
        ts, n = _time(_spec(small, 0.1), w, mode=mode)
        out[f"{small} runs of 100 steps, {w} workers ({mode}): s"] = ts
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16, help="20 s runs per worker")
    ap.add_argument("--small", type=int, default=1000, help="number of 100-step runs")
    ap.add_argument("--no-ray", action="store_true")
    ap.add_argument("--out", help="also write the table here (markdown)")
    args = ap.parse_args(argv)
    fig = bench(args.runs, args.small, not args.no_ray)
    load = os.getloadavg()[0]
    lines = ["| figure | value |", "|---|---|"] + [f"| {k} | {v:.3g} |" for k, v in fig.items()]
    lines.append(f"\n(load average at the end: {load:.2f} on {os.cpu_count()} cores)")
    text = "\n".join(lines) + "\n"
    print(text)
    if args.out:
        Path(args.out).parent.mkdir(parents=True, exist_ok=True)
        Path(args.out).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
