"""Cost of each realism stage per call, compiled, as a ratio to one bare mj_step (same process).

Usage: ``PYTHONPATH=. python scripts/bench_stages.py [n_calls]``. Figures vary ±30 % between runs on a
shared machine; read the ratios, not the absolute times.
"""

from __future__ import annotations

import sys
import time

import mujoco
import numpy as np
from numba import njit

from fuzzy_mujoco.controllers.baselines_math import (
    computed_torque_stage,
    make_computed_torque,
    make_smc,
    smc_stage,
)
from fuzzy_mujoco.jit import call_void_pp
from fuzzy_mujoco.plants.arm import ArmParams, build_arm_model
from fuzzy_mujoco.sim.actuators import actuate, make_actuator
from fuzzy_mujoco.sim.assemble import mj_step_address
from fuzzy_mujoco.sim.disturbances import disturbance_sum, make_disturbance
from fuzzy_mujoco.sim.reference_build import make_reference
from fuzzy_mujoco.sim.sensors import make_sensor, sense
from fuzzy_mujoco.sim.trajectories import reference_eval


@njit(cache=True)
def _steps(fn, m, d, n):
    for _ in range(n):
        call_void_pp(fn, m, d)


@njit(cache=True)
def _sense(p, x, out, n):
    for _ in range(n):
        sense(p, x, out)


@njit(cache=True)
def _act(p, u, out, n):
    for _ in range(n):
        actuate(p, u, out)


@njit(cache=True)
def _dist(p, out, n):
    for k in range(n):
        disturbance_sum(p, k * 1e-3, out)


@njit(cache=True)
def _ref(p, out, n):
    for k in range(n):
        reference_eval(p, k * 1e-3, out)


@njit(cache=True)
def _law(fn_id, p_ct, p_smc, q, qd, ref, out, n):
    for _ in range(n):
        if fn_id == 0:
            computed_torque_stage(p_ct, q, qd, ref, out)
        else:
            smc_stage(p_smc, q, qd, ref, out)


def _time(f, *args):
    f(*args[:-1], 10)  # compile / warm up
    t0 = time.perf_counter()
    f(*args)
    return time.perf_counter() - t0


def main(n: int = 200_000) -> None:
    m = build_arm_model(ArmParams())
    d = mujoco.MjData(m)
    x, out4, u, out2, ref = np.array([0.3, 0.1, -0.2, 0.05]), np.zeros(4), np.ones(2), np.zeros(2), np.zeros((3, 2))
    base = _time(_steps, mj_step_address(), m._address, d._address, n)
    ct, _scratch = make_computed_torque(m, 100.0, 20.0)
    rows = [
        ("sensor: noise + 14-bit + difference", _time(_sense, make_sensor(
            {"noise": {"std": 1e-3}, "quantization": 3.835e-4, "velocity": "difference", "velocity_cutoff": 100},
            (2, 2), 1e-3), x, out4, n)),
        ("actuator: 2 ms delay + lag + clip", _time(_act, make_actuator(None, 0.002, 0.005, 10.0, 2, 1e-3), u, out2, n)),
        ("actuator: off (clip to inf)", _time(_act, make_actuator(None, None, None, None, 2, 1e-3), u, out2, n)),
        ("disturbance: square", _time(_dist, make_disturbance({"type": "square"}, 2), out2, n)),
        ("disturbance: square + white", _time(_dist, make_disturbance(
            [{"type": "square"}, {"type": "white", "std": 0.1}], 2), out2, n)),
        ("reference: sinusoid", _time(_ref, make_reference({"type": "sinusoid"}, 2), ref, n)),
        ("reference: filtered step (n = 3)", _time(_ref, make_reference(
            {"type": "step", "steps": [{"t": 1.0, "value": 1.0}]}, 2), ref, n)),
        ("computed torque (mj_inverse)", _time(_law, 0, ct, make_smc(ArmParams(), 5, 3, 0.05), x[[0, 2]],
                                                 x[[1, 3]], ref, out2, n)),
        ("smc (closed form)", _time(_law, 1, ct, make_smc(ArmParams(), 5, 3, 0.05), x[[0, 2]], x[[1, 3]],
                                    ref, out2, n)),
    ]
    print(f"bare mj_step: {1e9 * base / n:.0f} ns per step ({n} calls)")
    print("| stage | ns per call | ratio to mj_step |\n| --- | --- | --- |")
    for name, t in rows:
        print(f"| {name} | {1e9 * t / n:.0f} | {t / base:.3f} |")


if __name__ == "__main__":
    main(int(sys.argv[1]) if len(sys.argv) > 1 else 200_000)
