"""All realism stages in one compiled loop around mj_step: it compiles, and the interpreted twin agrees.

This is the wiring the signal chain needs, in miniature: reference → sensor → computed torque (every K
steps, held) → actuator (delay, lag, clip) → disturbance → events → mj_step, each stage over its named
tuple, with mj_step and mj_inverse called through their C addresses.
"""

import ctypes
import types

import mujoco
import numpy as np
from numba import njit

from fuzzy_mujoco.controllers.baselines_math import (
    ct_torque,
    make_baseline,
    make_computed_torque,
)
from fuzzy_mujoco.plants.arm import ArmParams
from fuzzy_mujoco.plants.unmodelled import (
    apply_due_events,
    build_unmodelled_arm,
    event_arrays,
    event_schedule,
    event_views,
    unmodelled_from_config,
)
from fuzzy_mujoco.sim.actuators import actuate, make_actuator
from fuzzy_mujoco.sim.disturbances import disturbance_sum, make_disturbance
from fuzzy_mujoco.sim.reference_build import make_reference
from fuzzy_mujoco.sim.sensors import make_sensor, sense
from fuzzy_mujoco.sim.trajectories import reference_eval

try:
    from fuzzy_mujoco.jit import call_void_pp
except ImportError:  # before the chain is merged
    from fuzzy_mujoco.jit import call_void_pp
try:
    from fuzzy_mujoco.sim.assemble import mj_step_address, time_view
except ImportError:  # before the chain is merged
    from fuzzy_mujoco.sim.assemble import mj_step_address, time_view

DT, N, EVERY = 1e-3, 3000, 2


def _loop(ref, sens, ctrl, act, dist, ev, cursor, views, qpos, qvel, ctrl_out, qfrc, tview,
          addr, x, xs, yd, sig, u, ua, dv, log):
    for k in range(log.shape[0]):
        apply_due_events(k, ev[0], ev[1], ev[2], ev[3], cursor, views)
        t = tview[0]
        x[0], x[1], x[2], x[3] = qpos[0], qvel[0], qpos[1], qvel[1]
        reference_eval(ref, t, yd)
        sense(sens, x, xs)
        for j in range(4):
            sig[j] = xs[j]
        if k % EVERY == 0:
            ct_torque(ctrl, 0, t, sig, u, u)
        actuate(act, u, ua)
        disturbance_sum(dist, t, dv)
        for i in range(2):
            ctrl_out[i] = ua[i]
            qfrc[i] = dv[i]
        log[k, 0] = yd[0, 0] - x[0]
        log[k, 1] = yd[0, 1] - x[2]
        log[k, 2] = ua[0]
        call_void_pp(addr[0], addr[1], addr[2])  # mj_step


_compiled_loop = njit(cache=True)(_loop)
_STAGES = (apply_due_events, reference_eval, sense, ct_torque, actuate, disturbance_sum)


def _c_call(fn, m, d):
    ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)(int(fn))(int(m), int(d))


_interpreted_loop = types.FunctionType(
    _loop.__code__, {**globals(), **{f.__name__: f.py_func for f in _STAGES}, "call_void_pp": _c_call},
    "_interpreted_loop")
"""The same loop run by CPython, with each stage's own source (``py_func``) in place of its dispatcher."""


def _run(compiled):
    events = [{"t": 1.0, "set": {"plant.payload.mass": 1.0}}]
    model = build_unmodelled_arm(ArmParams(), 1, DT, "Euler",
                                 unmodelled_from_config({"damping": 0.05}, {"offset": [0.0, 0.0]}, events))
    data = mujoco.MjData(model)
    data.qpos[:] = (0.25, 0.25)
    ref = make_reference({"type": "step", "steps": [{"t": 0.5, "value": [0.5, -0.5]}], "bandwidth": 10.0}, 2)
    sens = make_sensor({"noise": {"std": 1e-4, "seed": 3}, "quantization": 1e-4, "velocity": "difference",
                        "velocity_cutoff": 100.0}, (2, 2), DT)
    law, scratch = make_computed_torque(model, 100.0, 20.0)
    ctrl = make_baseline(law, make_reference({"type": "step", "steps": [{"t": 0.5, "value": [0.5, -0.5]}],
                                              "bandwidth": 10.0}, 2), [0, 2], [1, 3])
    act = make_actuator(2 * DT, 0.002, 0.005, 50.0, 2, DT)
    dist = make_disturbance([{"type": "white", "std": 0.1, "seed": 1}, {"type": "step", "amplitude": 0.5,
                                                                       "time": 2.0}], 2)
    ev = event_arrays(event_schedule(events, model, DT))
    log = np.zeros((N, 3))
    addr = np.array([mj_step_address(), model._address, data._address], np.int64)
    args = (ref, sens, ctrl, act, dist, ev, np.zeros(1, np.int64), event_views(model), data.qpos, data.qvel,
            data.ctrl, data.qfrc_applied, time_view(data), addr, np.zeros(4), np.zeros(4), np.zeros((3, 2)),
            np.zeros(4), np.zeros(2), np.zeros(2), np.zeros(2), log)
    if compiled:
        _compiled_loop(*args)
    else:
        _interpreted_loop(*args)
    del scratch
    return log, model.body_mass[-1]


def test_all_stages_compose_and_the_interpreted_loop_agrees():
    a, mass = _run(True)
    b, _ = _run(False)
    assert mass == 1.0  # the event fired
    assert np.all(np.isfinite(a))
    assert np.array_equal(a[:2, 2], [0.0, 0.0])  # 2 ms of delay: zeros first
    assert np.max(np.abs(a[-500:, :2])) < 0.02  # tracks the filtered step under all of it
    np.testing.assert_array_equal(a, b)
