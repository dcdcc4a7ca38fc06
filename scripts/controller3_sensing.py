"""Controller 3 under real sensing (issue 16): the benchmark's encoder cell, 300 s, every seed.

For the library's ``encoder14`` condition (14-bit encoders, the 20 Hz estimator) and each seed, runs
controller 3 with the paper's law and with the shipped config ``robust/ex1_controller3_encoder`` (dead zone
δ = 0.02 on ζ̇), both for ``--duration`` s, and prints status, divergence time and the tail RMS error. It
also measures the noise floor of the sensed S (what the dead zone must exceed): the RMS over the last 25 %
of a 20 s run of S_sensed − (ė + λe) from the true state. Output: docs/controller3_sensing.txt.

    python scripts/controller3_sensing.py --out docs/controller3_sensing.txt
"""

from __future__ import annotations

import argparse
import sys
import time

import numpy as np

from fuzzy_mujoco.config.loader import parse_override
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.study.conditions import load_library, run_config, seed_draws


def _cfg(lib, entry, facts, s, duration, series=False, extra=()):
    from fuzzy_mujoco.config.loader import resolve_config

    tree = run_config(lib, entry, facts, s)
    tree["sim"]["duration"] = duration
    tree["output"]["timeseries"] = "full" if series else "off"
    for text in extra:
        parts, value = parse_override(text)
        node = tree
        for k in parts[:-1]:
            node = node.setdefault(k, {})
        node[parts[-1]] = value
    return resolve_config(tree, source="controller3_sensing")


def s_noise(lib, entry, facts) -> float:
    """RMS of the sensed S minus the true S over the last 25 % of 20 s, worst output (rad/s).

    The sensor stage is replayed on the run's true state (one call per controller update, as the chain
    does; quantisation has no randomness): S_sensed − S_true = (v_s − q̇) + λ(q_s − q) per output.
    """
    from fuzzy_mujoco.sim.sensors import make_sensor, sense

    cfg = _cfg(lib, entry, facts, 0, 20.0, series=True)
    r = run(cfg)
    t, x = r.series["t"], r.series["x"]
    period = cfg["controller"].get("period") or cfg["sim"]["timestep"]
    every = max(1, round(period / cfg["sim"]["timestep"]))
    sp = make_sensor(cfg["sensor"], (2, 2), period, seed=0)  # no noise in this cell: the seed is unused
    lam = np.asarray(cfg["controller"]["lambda"], float)
    rows = range(0, len(t), every)
    diff = np.empty((len(rows), 2))
    out = np.empty(4)
    for n, k in enumerate(rows):
        sense(sp, np.ascontiguousarray(x[k], float), out)
        diff[n] = (out[[1, 3]] - x[k, [1, 3]]) + lam * (out[[0, 2]] - x[k, [0, 2]])
    tk = t[list(rows)]
    tail = tk >= 0.75 * tk[-1]
    return float(np.sqrt(np.mean(diff[tail] ** 2, axis=0)).max())


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=300.0)
    ap.add_argument("--out", help="also write the lines here")
    args = ap.parse_args(argv)
    lib = load_library()
    facts = lib.condition("encoder14")["facts"]
    entries = {e["name"]: e for e in lib.controllers}
    lines = [
        f"controller 3 on the benchmark's encoder14 cell (cutoff {lib.cutoff_hz:g} Hz), {args.duration:g} s per seed"
    ]
    lines.append("noise floor of the sensed S (RMS of S_sensed - S_true, last 25 % of 20 s, worst output):")
    for name in ("nussbaum", "nussbaum_robust"):
        lines.append(f"  {name}: {s_noise(lib, entries[name], facts):.4g} rad/s")
    for name in ("nussbaum", "nussbaum_robust"):
        for s in range(lib.n_seeds):
            t0 = time.perf_counter()
            r = run(_cfg(lib, entries[name], facts, s, args.duration))
            e = r.metrics.get("rms_error_tail") or []
            worst = max(e) if e and r.status == "completed" else float("nan")
            d = seed_draws(lib, s)
            lines.append(
                f"{name:16s} seed {s} (dq0 {d['dq0'][0]:+.3f} {d['dq0'][1]:+.3f}, phase {d['phase']:.3f}): {r.status:9s} "
                f"t_end {r.metrics.get('t_end', 0):8.2f} s  tail RMS {worst:.4g} rad  "
                f"tracking {r.metrics.get('tracking')}  ({time.perf_counter() - t0:.1f} s wall) {r.message or ''}"
            )
            print(lines[-1], file=sys.stderr, flush=True)
    text = "\n".join(lines) + "\n"
    print(text, end="")
    if args.out:
        with open(args.out, "w", encoding="utf-8") as fh:
            fh.write(text)
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
