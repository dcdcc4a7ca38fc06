#!/usr/bin/env python
"""What the unknown-direction controller tolerates: controller 3 for every Nussbaum function and
Table 1 choice, on both plants, for both signs of G; and controllers 1 and 2 on the flipped plants.

    python scripts/direction_matrix.py [--out docs/direction_matrix.md] [--functions N1,N3] [--set KEY=VALUE ...]

"converged" means the run completed with every tail RMS error (last 25 % of the run) below 0.05 rad
(``TRACK_TOL``; the same figure is used for the academic plant's outputs).
"""

from __future__ import annotations

import argparse
import sys

from _tables import cell, emit
from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.paper.nussbaum_functions import NUSSBAUM_FUNCTIONS
from fuzzy_mujoco.io.resources import config_path

TRACK_TOL = 0.05  # rad: the tail RMS below which a run counts as tracking
PLANTS = {"arm": "ex1", "academic": "ex2"}


def verdict(m: dict) -> str:
    if m["status"] != "completed":
        return m["status"]
    return "converged" if max(m["rms_error_tail"]) < TRACK_TOL else "not tracking"


def one(plant: str, controller: int, direction: int, extra: list[str]) -> dict:
    cfg = load_config(config_path(f"paper/{PLANTS[plant]}_controller{controller}.yaml"),
                      [f"plant.control_direction={direction}", *extra])
    m = run(cfg).metrics
    return dict(verdict=verdict(m), tail=m.get("rms_error_tail"), umax=m.get("max_abs_torque"),
                zeta=m.get("zeta_final"), t_end=m["t_end"], message=m.get("message", ""))


def matrix(functions: list[str], overrides: list[str]) -> str:
    lines = ["| plant | sign of G | N | choice | result | tail RMS e | peak \\|u\\| | ζ final | t_end (s) |",
             "|---|---|---|---|---|---|---|---|---|"]
    results: dict[tuple, dict] = {}
    for plant in PLANTS:
        for direction in (1, -1):
            for fn in functions:
                for choice in (1, 2, 3, 4):
                    r = one(plant, 3, direction, [f"controller.nussbaum.function={fn}",
                                                   f"controller.nussbaum.choice={choice}", *overrides])
                    results[plant, direction, fn, choice] = r
                    lines.append(f"| {plant} | {direction:+d} | {fn} | {choice} | {r['verdict']} | {cell(r['tail'])} | "
                                 f"{cell(r['umax'])} | {cell(r['zeta'])} | {r['t_end']:.3g} |")
    summary = ["| N | " + " | ".join(f"{p}: choices that converge for both signs" for p in PLANTS)
               + " | worst peak \\|u\\| among those |", "|---|" + "---|" * (len(PLANTS) + 1)]
    for fn in functions:
        cells, peaks = [], []
        for plant in PLANTS:
            ok = [c for c in (1, 2, 3, 4)
                  if all(results[plant, d, fn, c]["verdict"] == "converged" for d in (1, -1))]
            cells.append(", ".join(map(str, ok)) if ok else "none")
            peaks += [max(results[plant, d, fn, c]["umax"]) for c in ok for d in (1, -1)]
        summary.append(f"| {fn} | " + " | ".join(cells) + f" | {cell(max(peaks)) if peaks else '–'} |")
    lines = ["Sign-agnostic in this discrete-time simulation (one Table 1 choice that converges whatever the",
             "sign of G):", "", *summary, "", *lines]
    lines += ["", "| plant | sign of G | controller | result | tail RMS e | peak \\|u\\| | t_end (s) |",
              "|---|---|---|---|---|---|---|"]
    for plant in PLANTS:
        for controller in (1, 2):
            for direction in (1, -1):
                r = one(plant, controller, direction, overrides)
                lines.append(f"| {plant} | {direction:+d} | {controller} | {r['verdict']} | {cell(r['tail'])} | "
                             f"{cell(r['umax'])} | {r['t_end']:.3g} |")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", metavar="PATH", help="also write the tables to this markdown file")
    ap.add_argument("--functions", default=",".join(NUSSBAUM_FUNCTIONS),
                    metavar="N1,N3,...",
                    help="comma-separated Nussbaum functions to try (default: all eight, N1..N4 and N1s..N4s)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key in every run, as `fuzzy-mujoco run --set` (repeatable)")
    args = ap.parse_args(argv)
    text = matrix(args.functions.split(","), args.sets)
    emit(text, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
