#!/usr/bin/env python
"""Run the six experiments of Section 5 and write a markdown table of their metrics.

    python scripts/reproduce_paper.py [--out docs/reproduction.md] [--set KEY=VALUE ...]

Each row is one config of ``configs/paper/``; the table sits beside the paper's qualitative claims
(Table 2 and Section 5.3). Overrides apply to every experiment (e.g. ``--set sim.duration=5``).

The tail figures are the run's own (``metrics.json``): over the whole periods of y_d that cover the last
quarter of the run (``tail_window``, issue 16). A second table gives, from the same runs' series, the tail
RMS over the last 25 % (15-20 s, the window used before) beside it, so the move is measured, not typed.
With ``--out`` an existing file keeps everything outside its ``<!-- results:start -->`` /
``<!-- results:end -->`` markers.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path

import numpy as np
from _tables import cell, emit

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.sim.engine import run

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
        transient = quarter = None
        if len(res.series["t"]):
            t, e = np.asarray(res.series["t"]), np.asarray(res.series["e"])
            first = t < 2.0  # the first 2 s: the transient Section 5.3 talks about
            transient = list(np.max(np.abs(e[first]), axis=0))
            dt = cfg["sim"]["timestep"]
            last = t >= 0.75 * m["t_end"] - 0.5 * dt  # the last 25 % of the rows: the window used before
            quarter = list(np.sqrt(np.mean(e[last] ** 2, axis=0)))
        out.append({"name": name, "title": title, "claim": claim, "status": m["status"], "dt": cfg["sim"]["timestep"],
                        "tail": m.get("rms_error_tail"), "maxtail": m.get("max_abs_error_tail"), "transient": transient,
                        "umax": m.get("max_abs_torque"), "theta": m.get("theta_norm_max"),
                        "Nmax": m.get("nussbaum_max_abs"), "zeta": m.get("zeta_final"), "D": m.get("true_D"),
                        "wall": m.get("wall_time_s"), "window": m.get("tail_window"), "quarter": quarter,
                        "tracking": m.get("tracking"), "tol": m.get("tracking_tolerance")})
    return out


def markdown(rs: list[dict]) -> str:
    head = ("| experiment | dt (s) | status | tail window (s) | tail RMS e1, e2 (rad) | tail max \\|e\\| | "
            "max \\|e\\| in first 2 s | peak \\|u\\| | max ‖θ‖ | max \\|N(ζ)\\| | ζ final | true D | tracks | "
            "paper says |\n" + "|---" * 14 + "|\n")
    body = "".join(
        f"| {r['title']} | {r['dt']:g} | {r['status']} | {cell(r['window'], '{:.3f}')} | {cell(r['tail'])} | "
        f"{cell(r['maxtail'])} | {cell(r['transient'])} | {cell(r['umax'])} | {cell(r['theta'])} | "
        f"{cell(r['Nmax'])} | {cell(r['zeta'])} | {cell(r['D'], '{:+.0f}')} | {_verdict(r)} | {r['claim']} |\n"
        for r in rs
    )
    return head + body + "\n" + moved(rs)


def _verdict(r: dict) -> str:
    return "–" if r["tracking"] is None else ("yes" if r["tracking"] else "**no**") + f" (≤ {r['tol']:g})"


def moved(rs: list[dict]) -> str:
    """The tail RMS over the last 25 % (15-20 s, the window before issue 16) beside the whole-period one."""
    head = ("| experiment | tail RMS e1, e2 over the last 25 % | over whole periods | change e1, e2 | "
            "tracks (last 25 % → whole periods) |\n" + "|---" * 5 + "|\n")
    out = []
    for r in rs:
        if r["quarter"] is None or not r["tail"]:
            continue
        change = [100.0 * (a / b - 1.0) for a, b in zip(r["tail"], r["quarter"])]
        before = all(v <= r["tol"] for v in r["quarter"]) and r["status"] == "completed"
        word = {True: "yes", False: "**no**"}
        out.append(f"| {r['title']} | {cell(r['quarter'])} | {cell(r['tail'])} | {cell(change, '{:+.1f} %')} | "
                   f"{word[before]} → {word[bool(r['tracking'])]} |\n")
    return head + "".join(out)


def write_between_markers(path: Path, table: str) -> None:
    """Put ``table`` between the results markers of ``path`` (the whole file when it has none)."""
    start, end = "<!-- results:start (written by scripts/reproduce_paper.py) -->", "<!-- results:end -->"
    text = path.read_text() if path.exists() else ""
    if start in text and end in text:
        pattern = re.compile(re.escape(start) + ".*?" + re.escape(end), re.S)
        text = pattern.sub(lambda _: f"{start}\n{table}{end}", text, count=1)
    else:
        text = f"{start}\n{table}{end}\n"
    path.write_text(text)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", metavar="PATH", help="also write the table to this markdown file")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key in every run, as `fuzzy-mujoco run --set` (repeatable)")
    args = ap.parse_args(argv)
    table = markdown(rows(args.sets))
    emit(table, None)
    if args.out:
        write_between_markers(Path(args.out), table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
