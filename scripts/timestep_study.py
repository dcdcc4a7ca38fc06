#!/usr/bin/env python
"""The largest physics step at which each experiment of Section 5 converges.

    python scripts/timestep_study.py [--experiments ex1_controller3,...] [--out docs/timesteps.md]

For each experiment, the steps of ``GRID`` (0.1 ms to 10 ms) are tried from the smallest up; the answer
is the largest step such that it and every smaller one converge: the run completes over the config's
duration with every tail RMS error (last 25 % of the run) below 0.05 rad (``TRACK_TOL``). The discrete
loop's stability depends on the step because the effective gain (γ1 for the PI law's proportional term,
times |N(ζ)| for controller 3) is large.
"""

from __future__ import annotations

import argparse
import sys

from _tables import emit
from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.io.resources import config_path

TRACK_TOL = 0.05  # rad
GRID = (1e-4, 2e-4, 2.5e-4, 3e-4, 4e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2)
EXPERIMENTS = ("ex1_controller1", "ex1_controller2", "ex1_controller3",
               "ex2_controller1", "ex2_controller2", "ex2_controller3")


def converges(name: str, dt: float, overrides: list[str]) -> tuple[bool, str]:
    cfg = load_config(config_path(f"paper/{name}.yaml"), [f"sim.timestep={dt!r}", *overrides])
    m = run(cfg).metrics
    if m["status"] != "completed":
        return False, f"{m['status']} at t = {m['t_end']:.3g} s"
    tail = max(m["rms_error_tail"])
    return tail < TRACK_TOL, f"tail RMS {tail:.2g}"


def study(names, overrides) -> str:
    lines = ["| experiment | largest converging dt (s) | first failing dt (s) | what failed |", "|---|---|---|---|"]
    print("\n".join(lines), flush=True)  # the header first: the rows are printed as they come
    for name in names:
        best, fail, why = None, None, ""
        for dt in GRID:
            ok, note = converges(name, dt, overrides)
            if not ok:
                fail, why = dt, note
                break
            best = dt
        lines.append(f"| {name} | {best if best is not None else '< ' + str(GRID[0])} | "
                     f"{fail if fail is not None else '> ' + str(GRID[-1])} | {why} |")
        print(lines[-1], flush=True)
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--experiments", default=",".join(EXPERIMENTS), metavar="NAME,...",
                    help="comma-separated configs of configs/paper/, without .yaml (default: all six)")
    ap.add_argument("--out", metavar="PATH", help="also write the table to this markdown file")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key in every run, as `fuzzy-mujoco run --set` (repeatable)")
    args = ap.parse_args(argv)
    text = study(args.experiments.split(","), args.sets)
    emit(text, args.out, echo=False)  # rows were printed as they came
    return 0


if __name__ == "__main__":
    sys.exit(main())
