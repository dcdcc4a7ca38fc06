#!/usr/bin/env python
"""Run the six experiments of Section 5 and write a markdown table of their metrics.

    python scripts/reproduce_paper.py [--out docs/reproduction.md] [--set KEY=VALUE ...]

Each row is one config of ``configs/paper/``; the table sits beside the paper's qualitative claims
(Table 2 and Section 5.3). Overrides apply to every experiment (e.g. ``--set sim.duration=5``).
"""

from __future__ import annotations

import argparse
import sys

import numpy as np

from _tables import cell, emit
from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.io.resources import config_path

EXPERIMENTS = [
    ("ex1_controller1", "Example 1 (arm), controller 1 — Fig. 2", "good tracking, all signals bounded"),
    ("ex1_controller2", "Example 1 (arm), controller 2 — Fig. 3", "same as controller 1"),
    ("ex1_controller3", "Example 1 (arm), controller 3 — Fig. 4", "very good steady state, average transient; N(ζ) amplifies u"),
    ("ex2_controller1", "Example 2 (academic), controller 1 — Fig. 5", "fairly good tracking"),
    ("ex2_controller2", "Example 2 (academic), controller 2 — Fig. 6", "satisfactory, same as controller 1"),
    ("ex2_controller3", "Example 2 (academic), controller 3 — Fig. 7", "very good steady state, average transient"),
]


def rows(overrides: list[str]) -> list[dict]:
    out = []
    for name, title, claim in EXPERIMENTS:
        cfg = load_config(config_path(f"paper/{name}.yaml"), overrides)
        res = run(cfg)
        m = res.metrics
        transient = None
        if len(res.series["t"]):
            first = res.series["t"] < 2.0  # the first 2 s: the transient Section 5.3 talks about
            transient = list(np.max(np.abs(res.series["e"][first]), axis=0))
        out.append(dict(name=name, title=title, claim=claim, status=m["status"], dt=cfg["sim"]["timestep"],
                        tail=m.get("rms_error_tail"), maxtail=m.get("max_abs_error_tail"), transient=transient,
                        umax=m.get("max_abs_torque"), theta=m.get("theta_norm_max"),
                        Nmax=m.get("nussbaum_max_abs"), zeta=m.get("zeta_final"), D=m.get("true_D"),
                        wall=m.get("wall_time_s")))
    return out


def markdown(rs: list[dict]) -> str:
    head = ("| experiment | dt (s) | status | tail RMS e1, e2 (rad) | tail max \\|e\\| | max \\|e\\| in first 2 s | "
            "peak \\|u\\| | max ‖θ‖ | max \\|N(ζ)\\| | ζ final | true D | paper says |\n" + "|---" * 12 + "|\n")
    body = "".join(
        f"| {r['title']} | {r['dt']:g} | {r['status']} | {cell(r['tail'])} | {cell(r['maxtail'])} | {cell(r['transient'])} | "
        f"{cell(r['umax'])} | {cell(r['theta'])} | {cell(r['Nmax'])} | {cell(r['zeta'])} | {cell(r['D'], '{:+.0f}')} | {r['claim']} |\n"
        for r in rs
    )
    return head + body


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", metavar="PATH", help="also write the table to this markdown file")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key in every run, as `fuzzy-mujoco run --set` (repeatable)")
    args = ap.parse_args(argv)
    table = markdown(rows(args.sets))
    emit(table, args.out)
    return 0


if __name__ == "__main__":
    sys.exit(main())
