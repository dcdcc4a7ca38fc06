"""Cost per physics step of one controller (a plugin or a built-in) on one plant, and what the bounds checks cost.

``python scripts/bench.py --controller NAME [--plant NAME]`` comes here. Measured in one process, as in
``scripts/bench.py`` (median of the per-repeat ratios to a bare ``mj_step`` loop on the same model):

1. the controller's compiled chain as it runs (a third party's stages recompiled with numba's
   ``boundscheck=True``: ``fuzzy_mujoco.sim.assemble.BOUNDSCHECK``);
2. the same with the bounds checks off (built-in stages are never recompiled, so for them 1 = 2);
3. the interpreted chain on a short run, for scale.

Usage::

    python scripts/bench.py --controller example_pid [--plant arm] [--steps 50000] [--repeats 7]
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

import bench  # noqa: E402

from fuzzy_mujoco.sim import assemble  # noqa: E402


def plugin_case(controller: str, plant: str, steps: int, reps: int) -> dict:
    """{"checked": measure(...), "unchecked": measure(...), "boundscheck_ratio", "interpreted_us_per_step"}."""
    cfg = bench._cfg(plant, controller, steps, None)
    out = {}
    ratios = []
    for _ in range(2):  # alternate the two settings, so the machine's drift falls on both
        for label, flag in (("checked", True), ("unchecked", False)):
            assemble.BOUNDSCHECK = flag
            out.setdefault(label, []).append(bench.measure(cfg, steps, max(5, reps // 2)))
        ratios.append(out["checked"][-1]["ratio_to_floor"] / out["unchecked"][-1]["ratio_to_floor"])
    assemble.BOUNDSCHECK = True
    res = {k: min(v, key=lambda c: c["ratio_to_floor"]) for k, v in out.items()}
    res["boundscheck_ratio"] = statistics.median(ratios)
    res["interpreted_us_per_step"] = bench.interpreted_cost(cfg, 1000)
    return res


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--controller", required=True)
    ap.add_argument("--plant", default="arm")
    ap.add_argument("--steps", type=int, default=50000)
    ap.add_argument("--repeats", type=int, default=7)
    args = ap.parse_args(argv)
    if args.controller == "example_pid":
        with tempfile.TemporaryDirectory() as tmp:
            bench._example_plugin(tmp)
            r = plugin_case(args.controller, args.plant, args.steps, args.repeats)
    else:
        r = plugin_case(args.controller, args.plant, args.steps, args.repeats)
    print(f"{args.plant}/{args.controller}, dt = {bench.DT:g} s, {args.steps} steps:")
    for label in ("checked", "unchecked"):
        c = r[label]
        print(f"  compiled, bounds {label:9s}: {c['us_per_step']:.2f} µs/step  {c['ratio_to_floor']:.2f}× floor "
              f"(cpu {c['cpu_ratio_to_floor']:.2f}×)  floor {c['floor_us_per_step']:.2f} µs  {c['status']}")
    print(f"  bounds checks cost: {r['boundscheck_ratio']:.3f}× the unchecked loop (median of 2 alternations)")
    print(f"  interpreted: {r['interpreted_us_per_step']:.0f} µs/step")
    return 0


if __name__ == "__main__":
    sys.exit(main())
