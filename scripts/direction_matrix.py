#!/usr/bin/env python
"""What the unknown-direction controller tolerates: controller 3 for every Nussbaum function and
Table 1 choice, on both plants, for both signs of G; and controllers 1 and 2 on the flipped plants.

    python scripts/direction_matrix.py [--out docs/studies/direction_matrix.md] [--functions N1,N3] [--set KEY=VALUE ...]
        [--workers N]

Now two sweeps (fuzzy_mujoco/configs/studies/direction_matrix.yaml and direction_known_sign.yaml) and
their tables (scripts/study_tables.py); "converged" means the run completed with every tail RMS error
below ``study_tables.TRACK_TOL``.
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

from _tables import emit
from study_tables import direction

from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.study.driver import run_sweep


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", help="also write the tables to this markdown file")
    ap.add_argument("--functions", help="comma-separated Nussbaum functions (default: those of the spec)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="override of every run's config (controller.nussbaum.* reaches controller 3 only)")
    ap.add_argument("--workers", type=int, help="parallel runs (default: the sweep's)")
    args = ap.parse_args(argv)
    sets = list(args.sets)
    if args.functions:
        sets.append("grid.controller.nussbaum.function=[" + args.functions + "]")
    with tempfile.TemporaryDirectory() as tmp:
        run_sweep(config_path("studies/direction_matrix.yaml"), sets=sets, out=Path(tmp) / "c3", workers=args.workers)
        # controller.nussbaum.* (e.g. the long-horizon modification) exists for controller 3 only
        known = [s for s in args.sets if not s.startswith("controller.nussbaum.")]
        run_sweep(config_path("studies/direction_known_sign.yaml"), sets=known, out=Path(tmp) / "c12",
                  workers=args.workers)
        emit(direction(str(Path(tmp) / "c3"), str(Path(tmp) / "c12")), args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
