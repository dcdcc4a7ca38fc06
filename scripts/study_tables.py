#!/usr/bin/env python
"""Markdown tables of the example studies (fuzzy_mujoco/configs/studies/) from their sweep folders.

    python scripts/study_tables.py payload SWEEP_DIR        # per controller and payload bin
    python scripts/study_tables.py direction SWEEP_DIR [KNOWN_SIGN_DIR]
    python scripts/study_tables.py timestep SWEEP_DIR
    python scripts/study_tables.py gain SWEEP_DIR

"converged" = the run completed with every tail RMS error below ``TRACK_TOL`` (as the scripts it
replaces: scripts/direction_matrix.py and scripts/timestep_study.py).
"""

from __future__ import annotations

import statistics
import sys
from typing import Any

from fuzzy_mujoco.study.results import read_table

TRACK_TOL = 0.05  # rad
ME_BINS = ((1.0, 1.5), (1.5, 2.0), (2.0, 2.5), (2.5, 3.0), (3.0, 3.5), (3.5, 4.0))


def tail(r: dict[str, Any]) -> float:
    """The worst output's tail RMS error (rad); inf for a run without it."""
    vals = [v for k, v in r.items() if k.startswith("rms_error_tail.") and isinstance(v, (int, float))]
    return max(vals) if vals else float("inf")


def verdict(r: dict[str, Any]) -> str:
    if r["status"] != "completed":
        return r["status"]
    return "converged" if tail(r) < TRACK_TOL else "not tracking"


def short(base: str) -> str:
    return str(base).rsplit("/", 1)[-1]


def payload(folder: str) -> str:
    rows = read_table(folder)
    bases = list(dict.fromkeys(r["base"] for r in rows))
    head = "| controller | " + " | ".join(f"me ∈ [{lo:g}, {hi:g})" for lo, hi in ME_BINS) + " | all 50 |"
    lines = [("Median of the worst output's tail RMS error (rad) per payload bin; runs that did not complete "
              "are counted as `n diverged`."), "", head, "|---|" + "---|" * (len(ME_BINS) + 1)]
    for b in bases:
        cells = []
        for lo, hi in (*ME_BINS, (0.0, 99.0)):
            sel = [r for r in rows if r["base"] == b and lo <= r["plant.params.me"] < hi]
            ok = [tail(r) for r in sel if r["status"] == "completed"]
            bad = len(sel) - len(ok)
            cell = f"{statistics.median(ok):.3g}" if ok else "–"
            cells.append(cell + (f" ({bad}/{len(sel)} diverged)" if bad else "") + ("" if sel else " (no run)"))
        lines.append(f"| {short(b)} | " + " | ".join(cells) + " |")
    lines += ["", ("| controller | completed | median tail RMS | max tail RMS | lightest me that diverged (kg) | "
                   "peak \\|u\\| median (N·m) |"), "|---|---|---|---|---|---|"]
    for b in bases:
        sel = [r for r in rows if r["base"] == b]
        ok = [r for r in sel if r["status"] == "completed"]
        div = [r["plant.params.me"] for r in sel if r["status"] != "completed"]
        umax = [max(r.get("max_abs_torque.1") or 0, r.get("max_abs_torque.2") or 0) for r in ok]
        lines.append(f"| {short(b)} | {len(ok)}/{len(sel)} | {statistics.median(map(tail, ok)):.3g} | "
                     f"{max(map(tail, ok)):.3g} | {min(div):.3g} | {statistics.median(umax):.3g} |"
                     if div else
                     f"| {short(b)} | {len(ok)}/{len(sel)} | {statistics.median(map(tail, ok)):.3g} | "
                     f"{max(map(tail, ok)):.3g} | none | {statistics.median(umax):.3g} |")
    return "\n".join(lines) + "\n"


def direction(folder: str, known: str | None = None) -> str:
    rows = read_table(folder)
    lines = ["| plant | sign of G | N | choice | result | tail RMS e (worst output) | t_end (s) |",
             "|---|---|---|---|---|---|---|"]
    res: dict[tuple, str] = {}
    for r in rows:
        plant = "arm" if "ex1" in r["base"] else "academic"
        v = verdict(r)
        res[plant, r["plant.control_direction"], r["controller.nussbaum.function"], r["controller.nussbaum.choice"]] = v
        lines.append(f"| {plant} | {r['plant.control_direction']:+d} | {r['controller.nussbaum.function']} | "
                     f"{r['controller.nussbaum.choice']} | {v} | {tail(r):.3g} | {r['t_end']:.4g} |")
    fns = list(dict.fromkeys(k[2] for k in res))
    summary = ["| N | arm: choices that converge for both signs | academic: choices that converge for both signs |",
               "|---|---|---|"]
    for fn in fns:
        cells = []
        for plant in ("arm", "academic"):
            ok = [c for c in (1, 2, 3, 4) if all(res.get((plant, d, fn, c)) == "converged" for d in (1, -1))]
            cells.append(", ".join(map(str, ok)) or "none")
        summary.append(f"| {fn} | " + " | ".join(cells) + " |")
    out = [("Controller 3 (sign-agnostic in this discrete-time simulation when one Table 1 choice converges for "
            "both signs of G):"), "", *summary, "", *lines]
    if known:
        out += ["", "Controllers 1 and 2 (which assume the sign of G is known):", "",
                "| experiment | sign of G | result | tail RMS e | t_end (s) | message |", "|---|---|---|---|---|---|"]
        for r in read_table(known):
            out.append(f"| {short(r['base'])} | {r['plant.control_direction']:+d} | {verdict(r)} | {tail(r):.3g} | "
                       f"{r['t_end']:.4g} | {r.get('message') or ''} |")
    return "\n".join(out) + "\n"


def timestep(folder: str) -> str:
    rows = read_table(folder)
    lines = ["| experiment | largest converging dt (s) | first failing dt (s) | what failed |", "|---|---|---|---|"]
    for b in dict.fromkeys(r["base"] for r in rows):
        sel = sorted((r for r in rows if r["base"] == b), key=lambda r: r["sim.timestep"])
        best = fail = None
        why = ""
        for r in sel:
            if verdict(r) != "converged":
                fail = r["sim.timestep"]
                why = (f"{r['status']} at t = {r['t_end']:.3g} s" if r["status"] != "completed"
                       else f"tail RMS {tail(r):.2g}")
                break
            best = r["sim.timestep"]
        lines.append(f"| {short(b)} | {best if best is not None else '< ' + str(sel[0]['sim.timestep'])} | "
                     f"{fail if fail is not None else '> ' + str(sel[-1]['sim.timestep'])} | {why} |")
    return "\n".join(lines) + "\n"


def gain(folder: str) -> str:
    rows = read_table(folder)
    sig = sorted({r["controller.adaptation.sigma"] for r in rows})
    lines = [("Worst output's tail RMS error (rad) of controller 1 on Example 1; rows γ0 = γ1, columns σ, one "
              "table per k0."), ""]
    for k0 in sorted({r["controller.k0"] for r in rows}):
        lines += [f"k0 = {k0:g}:", "", "| γ \\ σ | " + " | ".join(f"{s:g}" for s in sig) + " |",
                  "|---|" + "---|" * len(sig)]
        for g in sorted({r["controller.adaptation.gamma0"] for r in rows}):
            cells = []
            for s in sig:
                r = next(r for r in rows if r["controller.k0"] == k0 and r["controller.adaptation.gamma0"] == g
                         and r["controller.adaptation.sigma"] == s)
                cells.append(f"{tail(r):.3g}" if r["status"] == "completed" else r["status"])
            lines.append(f"| {g:g} | " + " | ".join(cells) + " |")
        lines.append("")
    return "\n".join(lines)


def main(argv: list[str]) -> int:
    kinds = {"payload": payload, "direction": direction, "timestep": timestep, "gain": gain}
    if len(argv) < 2 or argv[0] not in kinds:
        print(__doc__, file=sys.stderr)
        return 2
    sys.stdout.write(kinds[argv[0]](*argv[1:]))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
