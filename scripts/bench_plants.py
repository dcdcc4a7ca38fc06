"""Per-step cost on the 6-joint MJCF arm against a bare ``mj_step`` of that model, and how the fuzzy
systems scale with joints (``controller.fuzzy.inputs: full | joint``).

Measured in one process, CPU time of this thread (``time.thread_time``; the machine is shared), per
physics step, median over ``--repeats``:

1. the floor: a bare Python loop of ``mujoco.mj_step`` on the plant's compiled model (the example arm
   with the six motors fuzzy-mujoco adds), the same model and data the chain steps;
2. the compiled chain (``RunResult.extra["timing"]["kernel_cpu_s"]``) of controller 1 in the joint form
   (examples/mjcf_arm/arm6_direct_joint.yaml), computed torque and SMC, as ratios to the floor measured
   back to back;
3. controller 1 on p = 2, 3, 6 joints of the same arm (``plant.joints``), in both forms: rules per output,
   the bytes of the controller's arrays (parameters and adaptive state), µs per step. With 3 sets per
   input, ``full`` has 3^(2p) rules per output: 81, 729, 531,441;
4. the Gymnasium environment (``fm.make_env``, needs the gym extra): CPU time per physics step of
   ``env.step`` with a zero residual on controller 1 (the arm, Example 1) against the chain's own run of the
   same config, with one physics step per controller update (K = 1) and with ``controller.period`` 10 ms
   (K = 10 steps per env step).

Usage::

    python scripts/bench_plants.py [--steps 5000] [--repeats 3] [--out docs/bench_plants.txt]
"""

from __future__ import annotations

import argparse
import os
import statistics
import sys
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from fuzzy_mujoco.config.loader import load_config  # noqa: E402
from fuzzy_mujoco.sim import engine  # noqa: E402
from fuzzy_mujoco.sim.experiment import Experiment  # noqa: E402

ARM6 = ROOT / "examples" / "mjcf_arm"
SUBSETS = {2: ["shoulder_lift", "elbow"], 3: ["shoulder_pan", "shoulder_lift", "elbow"], 6: None}


def _floor(cfg, steps: int) -> float:
    plant = Experiment.from_config(cfg).plant
    m, d, step = plant.model, plant.data, mujoco.mj_step
    t = time.thread_time()
    for _ in range(steps):
        step(m, d)
    return (time.thread_time() - t) / steps * 1e6


def _chain(cfg) -> tuple[float, str]:
    exp = Experiment.from_config(cfg)
    res = engine.run(cfg, experiment=exp, engine="compiled")
    n = max(1, res.metrics["n_steps"])
    return res.extra["timing"]["kernel_cpu_s"] / n * 1e6, res.status


def ratio(cfg, steps: int, repeats: int) -> tuple[float, float, float, str]:
    """(chain µs/step, floor µs/step, median per-repeat ratio, status)."""
    _chain(cfg)  # warm-up: compiles or loads the kernels
    lo, fl, ra, status = [], [], [], ""
    for _ in range(repeats):
        f = _floor(cfg, steps)
        c, status = _chain(cfg)
        lo.append(c)
        fl.append(f)
        ra.append(c / f)
    return statistics.median(lo), statistics.median(fl), statistics.median(ra), status


def _nbytes(obj) -> int:
    if isinstance(obj, np.ndarray):
        return obj.nbytes
    if isinstance(obj, tuple):
        return sum(_nbytes(o) for o in obj)
    return 0


def arm6(name: str, steps: int, extra: list[str]):
    cfg = load_config(ARM6 / name, overrides=[f"sim.duration={steps * 1e-3:g}", *extra])
    return cfg


def env_rows(steps: int, repeats: int) -> list[str]:
    import fuzzy_mujoco as fm

    rows = ["## fm.make_env (residual 0 on controller 1, the arm): env.step vs the chain, CPU time per physics step"]
    for period in (None, 0.01):
        over = {"sim.duration": steps * 1e-3}
        if period:
            over["controller.period"] = period
        cfg = load_config(overrides=[f"{k}={v}" for k, v in over.items()])
        env = fm.make_env(cfg, action="residual")
        zero = np.zeros(2)
        k = round((period or 1e-3) / 1e-3)
        ratios, env_us, chain_us = [], [], []
        for _ in range(repeats + 1):
            env.reset()
            env.step(zero)  # loads the kernel
            t, n = time.thread_time(), 0
            while True:
                _, _, term, trunc, _ = env.step(zero)
                n += 1
                if term or trunc:
                    break
            e = (time.thread_time() - t) / (n * k) * 1e6
            c, _ = _chain(cfg)
            env_us.append(e)
            chain_us.append(c)
            ratios.append(e / c)
        rows.append(
            f"K = {k:<3} env {statistics.median(env_us[1:]):7.2f} us/physics step  chain "
            f"{statistics.median(chain_us[1:]):6.2f} us  ratio {statistics.median(ratios[1:]):6.2f}"
        )
        print(rows[-1], flush=True)
    return rows


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--steps", type=int, default=5000)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--out", default=None)
    args = ap.parse_args(argv)
    out = [f"# python scripts/bench_plants.py --steps {args.steps} --repeats {args.repeats}; load {os.getloadavg()[0]:.1f}"]
    out.append("## 6-joint MJCF arm: compiled chain vs bare mj_step of the same model (CPU time per step)")
    for name in ("arm6_direct_joint.yaml", "arm6_computed_torque.yaml", "arm6_smc.yaml"):
        c, f, r, st = ratio(arm6(name, args.steps, []), args.steps, args.repeats)
        out.append(f"{name:<28} {c:8.2f} us/step  floor {f:6.2f} us  ratio {r:5.2f}  ({st})")
        print(out[-1], flush=True)
    out.append("## controller 1 on p joints of the arm: rules per output, controller arrays, cost per step")
    for p, joints in SUBSETS.items():
        for form in ("joint", "full"):
            steps = args.steps if form == "joint" or p < 6 else max(20, args.steps // 100)
            extra = [f"controller.fuzzy.inputs={form}", f"sim.duration={steps * 1e-3:g}"]
            if joints is not None:
                extra += [f"plant.joints=[{','.join(joints)}]", "plant.x0=[" + ",".join(["0"] * (2 * p)) + "]"]
                scalars = {"controller.k1": 20, "controller.k0": 1, "controller.adaptation.gamma0": 500,
                           "controller.adaptation.gamma1": 500, "reference.amplitude": 0.5,
                           "reference.frequency": 0.5, "reference.offset": 0}  # broadcast to the p joints
                extra += [f"{k}={v}" for k, v in scalars.items()]
            t0 = time.perf_counter()
            cfg = arm6("arm6_direct_joint.yaml", steps, extra)
            ctrl = Experiment.from_config(cfg).controller
            build_s = time.perf_counter() - t0
            mem = _nbytes(ctrl.params) + _nbytes(ctrl.state)
            c, f, r, st = ratio(cfg, steps, 1 if steps < args.steps else args.repeats)
            out.append(
                f"p = {p}  {form:<5} rules/output {ctrl.bases[0].n_rules:>7}  arrays {mem / 1e6:9.3f} MB  "
                f"{c:10.2f} us/step  ratio to floor {r:8.2f}  build {build_s:5.2f} s  ({st}, {steps} steps)"
            )
            print(out[-1], flush=True)
    out += env_rows(args.steps, args.repeats)
    out.append(f"# load at the end {os.getloadavg()[0]:.1f}")
    if args.out:
        Path(args.out).write_text("\n".join(out) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
