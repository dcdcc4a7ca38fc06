#!/usr/bin/env python
"""Controller 3 over long horizons: the drift of ζ under the paper's law (eq. 69) and the opt-in fixes.

    python scripts/controller3_long_horizon.py drift  [--out FILE.md]   # ζ̇'s mean and its parts, per step/robust term
    python scripts/controller3_long_horizon.py figure [--out docs/controller3_drift.png]
    python scripts/controller3_long_horizon.py widths [--out FILE.md]   # tracking cost of the dead-zone width δ
    python scripts/controller3_long_horizon.py long   [--out FILE.md] [--duration 3600]  # the configs/robust runs
    python scripts/controller3_long_horizon.py matrix [--out FILE.md] [--duration 120] [--functions N1,N3]
        # the direction matrix (configs/studies/direction_matrix.yaml), paper law vs dead zone, side by side

Every run goes through ``fuzzy_mujoco.run`` (the compiled chain); see docs/controller3_long_horizon.md
for what the numbers mean.

Example 1's one-hour config is 18 M steps at 0.2 ms, beyond the loader's cap on recorded steps
(``config.schema.MAX_STEPS``, 10 M, because every step is kept in memory). Until decimated recording
(``output.timeseries``) exists, ``long`` raises that cap in this process only; the run then holds about
4 GB of series.
"""

from __future__ import annotations

import argparse
import sys

import numpy as np
from _tables import cell, emit

import fuzzy_mujoco as fm
from fuzzy_mujoco.config import schema
from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.paper.robust_terms import robust_function
from fuzzy_mujoco.sim.experiment import Experiment


def run(cfg):
    """One run through the public API (no run folder)."""
    return fm.run(cfg)

PAPER = {"ex1": "paper/ex1_controller3.yaml", "ex2": "paper/ex2_controller3.yaml"}
LONG = {"ex1": "robust/ex1_controller3_long.yaml", "ex2": "robust/ex2_controller3_long.yaml"}
DEAD_ZONE = ["controller.nussbaum.modification=dead_zone", "controller.nussbaum.dead_zone_width=0.01"]
LEAKAGE = ["controller.nussbaum.modification=leakage", "controller.nussbaum.leakage_rate=0.01"]


def summary(res) -> dict:
    """The long-run figures of one result: status, t_end, final and max ζ, max |N|, tail errors, peak |u|."""
    m, s = res.metrics, res.series
    z, N = s["zeta"], s["N"]
    moving = np.flatnonzero(s["zeta_dot"] != 0.0)
    th = s["theta_norm"]
    half = len(th) // 2
    return {"status": res.status, "t_end": m["t_end"], "zeta_final": float(z[-1]), "zeta_max": float(np.max(np.abs(z))),
                "N_max": float(np.max(np.abs(N))), "tail": m["rms_error_tail"], "tail_max": m["max_abs_error_tail"],
                "u_max": m["max_abs_torque"], "message": res.message,
                "t_last_move": float(s["t"][moving[-1]]) if len(moving) else 0.0,
                "theta_max_1st_half": list(np.max(th[:half], axis=0)), "theta_max_2nd_half": list(np.max(th[half:], axis=0))}


def zeta_dot_parts(cfg, series, a: float, b: float, every: int = 20) -> dict:
    """Means over a ≤ t < b of ζ̇ and of its parts, Σ_i of k1 S², k0 S·R(S), γ1 S²‖ψ‖²/c and S Iᵀψ/c.

    With θ = (I + γ1 S ψ)/c, c = 1 + γ1σ|S| (eq. 42, Remark 3), S·B = k1 S² + k0 S R(S) + γ1 S²‖ψ‖²/c + S Iᵀψ/c:
    the first three are ≥ 0 at every step, the last is the only one of either sign. It is obtained here
    as the remainder ζ̇ − (the other three), ‖ψ‖² from the recorded state and u on every ``every``-th step.
    """
    ctrl = Experiment.from_config(cfg).controller
    c = ctrl.cfg
    t, S = series["t"], series["S"]
    idx = np.flatnonzero((t >= a) & (t < b))[::every]
    R = robust_function(c["robust"]["type"], c["robust"]["k"], c["robust"]["eps"])
    rob = np.array([[R(float(v)) for v in row] for row in S[idx]])
    k1S2 = (np.asarray(c["k1"]) * S[idx] ** 2).sum(1)
    k0SR = (np.asarray(c["k0"]) * S[idx] * rob).sum(1)
    g1S2 = np.zeros(len(idx))
    for i, basis in enumerate(ctrl.bases):
        _, g1, sg = ctrl.gains[i]
        for n, k in enumerate(idx):
            z = np.array([series[src][k, j] for src, j in ctrl.sources[i]])
            psi = basis.psi(z)
            Si = S[k, i]
            g1S2[n] += g1 * Si * Si * float(psi @ psi) / (1.0 + g1 * sg * abs(Si))
    total = series["zeta_dot"][idx]
    return {"total": total.mean(), "k1S2": k1S2.mean(), "k0SR": k0SR.mean(), "g1S2": g1S2.mean(),
                "SI": (total - k1S2 - k0SR - g1S2).mean()}


def drift_table() -> str:
    lines = [("| example | robust term | dt (s) | ζ(10 s) | ζ(50 s) | mean ζ̇ (1/s) | k1S² | k0 S·R(S) | γ1S²‖ψ‖²/c "
              "| S·Iᵀψ/c | RMS S (10-50 s) |"), "|---|---|---|---|---|---|---|---|---|---|---|"]
    for ex, dts in (("ex1", (2e-4, 1e-4, 5e-5)), ("ex2", (5e-4, 2.5e-4, 1e-4))):
        for rob in ("sign", "tanh"):
            for dt in dts:
                cfg = load_config(config_path(PAPER[ex]), ["sim.duration=50", f"sim.timestep={dt}",
                                                            f"controller.robust.type={rob}"])
                res = run(cfg)
                s = res.series
                t, z = s["t"], s["zeta"]
                w = (t >= 10.0) & (t < 50.0)
                P = zeta_dot_parts(cfg, s, 10.0, 50.0, every=max(1, round(4e-3 / dt)))
                rms_s = np.sqrt(np.mean(s["S"][w] ** 2, axis=0))
                lines.append(f"| {ex} | {rob} | {dt:g} | {z[w][0]:.4f} | {z[w][-1]:.4f} | {P['total']:.3g} | "
                             f"{P['k1S2']:.2g} | {P['k0SR']:.2g} | {P['g1S2']:.2g} | {P['SI']:.2g} | {cell(list(rms_s))} |")
                print(lines[-1], flush=True)
    return "\n".join(lines) + "\n"


def _envelope(t: np.ndarray, y: np.ndarray, width: float) -> tuple[np.ndarray, np.ndarray]:
    """max of y over consecutive windows of ``width`` seconds (for plotting millions of steps)."""
    k = max(1, round(width / (t[1] - t[0])))
    n = len(y) // k
    if n == 0:
        return t[:1], y[:1]
    return t[: n * k: k], y[: n * k].reshape(n, k).max(axis=1)


def figure(out: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    horizons = {"ex1": 100.0, "ex2": 650.0}
    variants = (("paper law (eq. 69)", [], "C3"), ("dead zone δ = 0.01", DEAD_ZONE, "C0"),
                ("leakage σ_ζ = 0.01 /s", LEAKAGE, "C2"))
    fig, axes = plt.subplots(3, 2, figsize=(13, 9), sharex="col")
    for col, ex in enumerate(("ex1", "ex2")):
        for label, sets, color in variants:
            cfg = load_config(config_path(PAPER[ex]), [f"sim.duration={horizons[ex]}", *sets])
            res = run(cfg)
            s = res.series
            t = s["t"]
            end = "" if res.status == "completed" else f", {res.status} at {res.metrics['t_end']:.4g} s"
            w = 0.5 if ex == "ex1" else 2.0
            axes[0, col].plot(*_envelope(t, s["zeta"], w), color=color, label=label + end)
            axes[1, col].semilogy(*_envelope(t, np.abs(s["N"]), w), color=color)
            axes[2, col].semilogy(*_envelope(t, np.abs(s["e"]).max(axis=1), w), color=color)
            if res.status != "completed":
                for ax in axes[:, col]:
                    ax.axvline(res.metrics["t_end"], color=color, ls=":", lw=1)
            print(ex, label, summary(res), flush=True)
        name = "Example 1 (arm, dt 0.2 ms)" if ex == "ex1" else "Example 2 (academic, dt 0.5 ms)"
        axes[0, col].set_title(f"{name}: controller 3, N3, choice 1")
        axes[0, col].axhline(3.0, color="k", ls="--", lw=0.8)
        axes[0, col].text(0.5, 3.03, "ζ = 3: N3 changes sign (the wrong direction beyond)", fontsize=8, va="bottom",
                          ha="center", transform=axes[0, col].get_yaxis_transform())
        axes[0, col].set_ylim(1.2, 3.3)
        axes[0, col].set_ylabel("ζ")
        axes[1, col].set_ylabel("|N(ζ)| (max over window)")
        axes[2, col].set_ylabel("max_i |e_i| (rad, max over window)")
        axes[2, col].set_xlabel("t (s)")
        axes[0, col].legend(fontsize=8, loc="center left")
        for ax in axes[:, col]:
            ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    fig.savefig(out, dpi=110)
    print("wrote", out)


def widths_table(duration: dict[str, float]) -> str:
    lines = [("| example | horizon (s) | modification | status | t_end (s) | ζ final | max \\|N\\| | tail RMS e (rad) "
              "| tail max \\|e\\| (rad) | peak \\|u\\| |"), "|---|---|---|---|---|---|---|---|---|---|"]
    rows = [("none", [])] + [(f"dead zone δ = {d:g}", ["controller.nussbaum.modification=dead_zone",
                                                         f"controller.nussbaum.dead_zone_width={d}"])
                             for d in (0.002, 0.005, 0.01, 0.02, 0.05)]
    rows += [(f"leakage σ_ζ = {r:g}", ["controller.nussbaum.modification=leakage",
                                       f"controller.nussbaum.leakage_rate={r}"]) for r in (0.001, 0.01, 0.1)]
    for ex in ("ex1", "ex2"):
        for label, sets in rows:
            cfg = load_config(config_path(PAPER[ex]), [f"sim.duration={duration[ex]}", *sets])
            r = summary(run(cfg))
            lines.append(f"| {ex} | {duration[ex]:g} | {label} | {r['status']} | {r['t_end']:.4g} | {r['zeta_final']:.4g} | "
                         f"{r['N_max']:.3g} | {cell(r['tail'])} | {cell(r['tail_max'])} | {cell(r['u_max'])} |")
            print(lines[-1], flush=True)
    return "\n".join(lines) + "\n"


def long_table(duration: float | None) -> str:
    lines = [("| config | law | status | t_end (s) | ζ final | max \\|ζ\\| | ζ last moved at (s) | max \\|N\\| "
              "| tail RMS e (rad) | tail max \\|e\\| (rad) | peak \\|u\\| | max ‖θ_i‖ 1st half / 2nd half | wall (s) |"),
             "|---|---|---|---|---|---|---|---|---|---|---|---|---|"]
    schema.MAX_STEPS = max(schema.MAX_STEPS, 20_000_000)  # see the module docstring
    for ex in ("ex2", "ex1"):
        for label, sets in (("dead zone (config)", []), ("paper (modification=none)",
                                                          ["controller.nussbaum.modification=none"])):
            extra = [f"sim.duration={duration}"] if duration else []
            cfg = load_config(config_path(LONG[ex]), [*extra, *sets])
            res = run(cfg)
            r = summary(res)
            lines.append(f"| {LONG[ex]} | {label} | {r['status']} | {r['t_end']:.5g} | {r['zeta_final']:.4g} | "
                         f"{r['zeta_max']:.4g} | {r['t_last_move']:.4g} | {r['N_max']:.3g} | {cell(r['tail'])} | "
                         f"{cell(r['tail_max'])} | {cell(r['u_max'])} | {cell(r['theta_max_1st_half'])} / "
                         f"{cell(r['theta_max_2nd_half'])} | {res.metrics['wall_time_s']:.0f} |")
            print(lines[-1], flush=True)
            del res
    return "\n".join(lines) + "\n"


def matrix_table(duration: float, functions: str | None, set_: list[str] | None = None) -> str:
    """The direction-matrix sweep under the paper's law and under ``set_`` (default: the dead zone), one row
    per case: both verdicts, t_end and the modified law's tail RMS e ("converged": study_tables.verdict)."""
    import tempfile
    from pathlib import Path

    from study_tables import tail, verdict

    from fuzzy_mujoco.study.driver import run_sweep
    from fuzzy_mujoco.study.results import read_table

    sets = [f"sim.duration={duration}"] + ([f"grid.controller.nussbaum.function=[{functions}]"] if functions else [])
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for label, extra in (("paper", []), ("modified", set_ or DEAD_ZONE)):
            run_sweep(config_path("studies/direction_matrix.yaml"), sets=[*sets, *extra], out=Path(tmp) / label)
            out[label] = {(r["base"], r["plant.control_direction"], r["controller.nussbaum.function"],
                           r["controller.nussbaum.choice"]): r for r in read_table(str(Path(tmp) / label))}
    lines = [("| plant | sign of G | N | choice | paper law (eq. 69) | t_end (s) | modified | t_end (s) "
              "| tail RMS e, modified (worst output) |"), "|---|---|---|---|---|---|---|---|---|"]
    same = 0
    for key, a in out["paper"].items():
        b = out["modified"][key]
        same += verdict(a) == verdict(b)
        plant = "arm" if "ex1" in key[0] else "academic"
        lines.append(f"| {plant} | {key[1]:+d} | {key[2]} | {key[3]} | {verdict(a)} | {a['t_end']:.4g} | "
                     f"{verdict(b)} | {b['t_end']:.4g} | {tail(b):.3g} |")
    lines.insert(0, f"Same verdict in {same} of {len(out['paper'])} cases ({duration:g} s; "
                    f"modified: {' '.join(set_ or DEAD_ZONE)}).\n")
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("what", choices=("drift", "figure", "widths", "long", "matrix"),
                    help="drift: ζ̇ and its parts per step and robust term; figure: ζ, |N|, |e| over 100 s / 650 s; "
                         "widths: the cost of δ and σ_ζ; long: the configs/robust one-hour runs; matrix: the direction "
                         "matrix, paper law vs a modification")
    ap.add_argument("--out", help="write the table (or, for figure, the PNG) here")
    ap.add_argument("--duration", type=float, help="long: override sim.duration (default: the configs' 3600 s); "
                                                   "matrix: the horizon (default 120 s)")
    ap.add_argument("--functions", help="matrix: comma-separated Nussbaum functions (default: all eight)")
    ap.add_argument("--set", dest="sets", action="append", metavar="KEY=VALUE",
                    help="matrix: the modification to compare (default: the dead zone, δ = 0.01)")
    args = ap.parse_args(argv)
    if args.what == "figure":
        figure(args.out or "docs/controller3_drift.png")
        return 0
    if args.what == "drift":
        text = drift_table()
    elif args.what == "widths":
        text = widths_table({"ex1": 300.0, "ex2": 1000.0})
    elif args.what == "matrix":
        text = matrix_table(args.duration or 120.0, args.functions, args.sets)
    else:
        text = long_table(args.duration)
    emit(text, args.out, echo=False)
    return 0


if __name__ == "__main__":
    sys.exit(main())
