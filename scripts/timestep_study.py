#!/usr/bin/env python
"""The largest physics step at which each experiment of Section 5 converges.

    python scripts/timestep_study.py [--experiments ex1_controller3,...] [--out docs/studies/timestep.md] [--workers N]

Now the sweep fuzzy_mujoco/configs/studies/timestep.yaml and its table (scripts/study_tables.py): for
each experiment, the largest step of the grid such that it and every smaller one converge (run
completes over the config's duration with every tail RMS error below ``study_tables.TRACK_TOL``).
The discrete loop's stability depends on the step because the effective gain (γ1 for the PI law's
proportional term, times |N(ζ)| for controller 3) is large.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from _tables import emit
from study_tables import timestep

from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.study.driver import run_sweep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--experiments", help="comma-separated paper configs (default: the six of the spec)")
    ap.add_argument("--out")
    ap.add_argument("--set", dest="sets", action="append", default=[])
    ap.add_argument("--workers", type=int)
    args = ap.parse_args(argv)
    sets = list(args.sets)
    if args.experiments:
        sets.append("grid.base=[" + ", ".join(f"paper/{e}" for e in args.experiments.split(",")) + "]")
    with tempfile.TemporaryDirectory() as tmp:
        run_sweep(config_path("studies/timestep.yaml"), sets=sets, out=Path(tmp) / "s", workers=args.workers)
        emit(timestep(str(Path(tmp) / "s")), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
