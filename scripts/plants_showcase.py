"""Every controller on the two example plants: the 6-joint MJCF arm and the 3-link plugin plant.

Writes docs/mjcf_showcase.md: per (plant, controller), the status, the end time, the tail RMS error of
each output (last 25 % of the run) and the peak |u| after the first step. The fuzzy controllers run in
the ``joint`` form (controller.fuzzy.inputs: joint); controller 3 at the step its timestep advice gives
for the arm (2e-4 s), since it diverges at 1 ms on the 6-joint arm. The 3-link plugin is installed with
pip into a temporary folder when it is not importable.

Usage::

    python scripts/plants_showcase.py [--duration 20] [--out docs/mjcf_showcase.md]
"""

from __future__ import annotations

import argparse
import importlib
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import yaml

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fuzzy_mujoco.config.loader import resolve_config  # noqa: E402
from fuzzy_mujoco.sim.engine import run  # noqa: E402

ARM6 = ROOT / "examples" / "mjcf_arm"
CONTROLLERS = ("direct", "indirect", "nussbaum", "computed_torque", "smc")


def _install_plugin(tmp: str) -> None:
    try:
        importlib.import_module("fm_example_three_link")
    except ImportError:
        subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", tmp,
                        str(ROOT / "examples" / "custom_plant")], check=True)
        sys.path.insert(0, tmp)
        importlib.invalidate_caches()


def arm6_raw(ctrl: str) -> dict:
    """The 6-joint arm's config with controller ``ctrl``: the example's own gains for controller 1."""
    raw = yaml.safe_load((ARM6 / "arm6_direct_joint.yaml").read_text())
    if ctrl == "direct":
        return raw
    c = raw["controller"]
    raw["controller"] = {"type": ctrl}
    if ctrl in ("indirect", "nussbaum"):  # the same gains and joint form as controller 1
        raw["controller"].update({k: c[k] for k in ("lambda", "k1", "k0", "adaptation", "fuzzy")})
    if ctrl == "nussbaum":
        raw["sim"]["timestep"] = 2e-4
    return raw


def three_link_raw(ctrl: str, form: str = "joint") -> dict:
    """The 3-link plugin with the package defaults (y_d = sin t per joint, the Section 5 square disturbance)."""
    raw: dict = {"plant": {"type": "example_three_link"}, "controller": {"type": ctrl}, "sim": {}}
    if ctrl in ("direct", "indirect", "nussbaum"):
        raw["controller"]["fuzzy"] = {"inputs": form}
    if ctrl == "nussbaum":
        raw["sim"]["timestep"] = 2e-4
    return raw


def row(name: str, raw: dict, duration: float) -> str:
    form = (raw["controller"].get("fuzzy") or {}).get("inputs", "")
    raw["sim"]["duration"] = duration
    cfg = resolve_config(raw, base_dir=ARM6)
    res = run(cfg)
    e = res.series["e"]
    tail = e[-max(1, len(e) // 4):]
    rms = np.sqrt((tail**2).mean(axis=0))
    peak = np.abs(res.series["u"][1:]).max(axis=0) if len(e) > 1 else np.full(e.shape[1], np.nan)
    fmt = lambda v: "[" + ", ".join(f"{x:.2g}" for x in v) + "]"  # noqa: E731
    return (f"| {name} | {cfg['controller']['type']} | {form or '-'} | {cfg['sim']['timestep']:g} | {res.status} | "
            f"{res.metrics['t_end']:.3g} | {fmt(rms)} | {fmt(peak)} |")


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--duration", type=float, default=20.0)
    ap.add_argument("--out", default=str(ROOT / "docs" / "mjcf_showcase.md"))
    args = ap.parse_args(argv)
    lines = [
        "# Every controller on the 6-joint MJCF arm and on the 3-link plugin plant",
        "",
        f"Made by `python scripts/plants_showcase.py --duration {args.duration:g}` (do not edit by hand). "
        "Fuzzy controllers in the `joint` form unless said; tail = last 25 % of the run; e in rad, u in N·m.",
        "",
        "| plant | controller | fuzzy inputs | dt (s) | status | t_end (s) | tail RMS e per joint | peak abs(u) per joint |",
        "| --- | --- | --- | --- | --- | --- | --- | --- |",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        _install_plugin(tmp)
        for ctrl in CONTROLLERS:
            lines.append(row("6-joint arm (mjcf)", arm6_raw(ctrl), args.duration))
            print(lines[-1], flush=True)
        for ctrl in CONTROLLERS:
            lines.append(row("3-link plugin", three_link_raw(ctrl), args.duration))
            print(lines[-1], flush=True)
        for ctrl in ("direct", "indirect"):  # p = 3: the paper's inputs are feasible (729 and 6561 rules)
            lines.append(row("3-link plugin", three_link_raw(ctrl, "full"), args.duration))
            print(lines[-1], flush=True)
    Path(args.out).write_text("\n".join(lines) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
