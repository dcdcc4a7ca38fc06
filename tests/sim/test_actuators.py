"""The actuator stages: ZOH once per period, exact delay, exact first-order lag, clip."""



import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim.actuators import actuate, make_actuator, zoh_due


def _drive(params, commands, interpreted=False):
    """Applied torque per step for a command per step (the chain's order: ZOH, then actuate)."""
    zoh, act = (zoh_due.py_func, actuate.py_func) if interpreted else (zoh_due, actuate)
    out = np.empty_like(commands)
    held = np.zeros(commands.shape[1])
    updates = []
    for k, u in enumerate(commands):
        if zoh(k, params.period):
            updates.append(k)
            held[:] = u
        act(params, held, out[k])
    return out, updates


def test_delay_shifts_by_exactly_the_delay_with_zeros_first():
    dt = 1e-3
    p = make_actuator(None, 0.002, None, None, 2, dt)
    assert p.delay == 2
    u = np.random.default_rng(0).normal(size=(50, 2))
    out, _ = _drive(p, u)
    assert np.array_equal(out[:2], np.zeros((2, 2)))
    assert np.array_equal(out[2:], u[:-2])


def test_zoh_holds_over_the_period_and_updates_once_per_period():
    dt = 1e-4
    p = make_actuator(1e-3, None, None, None, 2, dt)
    assert p.period == 10
    u = np.random.default_rng(1).normal(size=(95, 2))
    out, updates = _drive(p, u)
    assert updates == list(range(0, 95, 10))
    for k in range(95):
        assert np.array_equal(out[k], u[10 * (k // 10)])


def test_lag_step_response_is_exact_at_the_samples():
    dt, tau = 1e-3, 0.02
    p = make_actuator(None, None, tau, None, 2, dt)
    out, _ = _drive(p, np.ones((200, 2)))
    t = np.arange(200) * dt
    assert np.allclose(out[:, 0], 1 - np.exp(-t / tau), rtol=0, atol=1e-15)
    o2, _ = _drive(make_actuator(None, None, tau, None, 2, dt), np.ones((200, 2)), interpreted=True)
    assert np.array_equal(out, o2)


def test_lag_equals_mujoco_filterexact():
    """The docstring's claim: MuJoCo's dyntype=filterexact gives the same applied force."""
    dt, tau = 1e-3, 0.015
    xml = f"""<mujoco><option timestep="{dt}"/><worldbody><body><joint name="j" axis="0 0 1"/>
      <inertial pos="0 0 0" mass="1" diaginertia="1 1 1"/></body></worldbody>
      <actuator><general joint="j" dyntype="filterexact" dynprm="{tau}" gainprm="1"/></actuator></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    p = make_actuator(None, None, tau, None, 1, dt)
    cmd = np.sin(np.arange(300) * 0.05)[:, None]
    ours, _ = _drive(p, cmd)
    theirs = np.empty(300)
    for k in range(300):
        d.ctrl[0] = cmd[k, 0]
        mujoco.mj_step(m, d)
        theirs[k] = d.actuator_force[0]
    assert np.allclose(ours[:, 0], theirs, rtol=1e-12, atol=1e-15)


def test_clip_last_and_off_means_identity():
    p = make_actuator(None, None, None, [1.0, 2.0], 2, 1e-3)
    out, _ = _drive(p, np.array([[3.0, -3.0], [0.5, 1.5]]))
    assert np.array_equal(out, [[1.0, -2.0], [0.5, 1.5]])
    p = make_actuator(None, None, None, None, 2, 1e-3)
    u = np.random.default_rng(2).normal(size=(20, 2))
    assert np.array_equal(_drive(p, u)[0], u)


@pytest.mark.parametrize("args,key", [
    ((0.0015, None, None, None), "controller.period"),
    ((0.0, None, None, None), "controller.period"),
    ((None, 0.0005, None, None), "actuator.delay"),
    ((None, None, -1.0, None), "actuator.time_constant"),
    ((None, None, None, [1.0]), "sim.torque_limit"),
])
def test_bad_values_name_the_key(args, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        make_actuator(*args, 2, 1e-3)


def test_clip_actuator_closed_form():
    from collections import namedtuple

    from fuzzy_mujoco.sim.chain import clip_actuator

    ActuatorParams = namedtuple("ActuatorParams", "use_limit limit")  # the fields clip_actuator reads

    ap = ActuatorParams(True, np.array([1.0, 2.0]))
    for fn in (clip_actuator, clip_actuator.py_func):
        for u, want in (([3.0, -3.0], [1.0, -2.0]), ([-0.5, 1.5], [-0.5, 1.5]), ([-7.0, 9.0], [-1.0, 2.0])):
            ua = np.empty(2)
            fn(ap, np.array(u), ua)
            np.testing.assert_array_equal(ua, want)
        ua = np.empty(2)
        fn(ActuatorParams(False, np.array([1.0, 2.0])), np.array([3.0, -3.0]), ua)
        np.testing.assert_array_equal(ua, [3.0, -3.0])


def test_a_run_with_a_torque_limit_records_u_clipped_and_u_cmd():
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.sim.engine import run

    res = run(load_config(overrides=["sim.torque_limit=0.5", "sim.duration=0.05"]))
    s = res.series
    assert np.max(np.abs(s["u_cmd"])) > 0.5
    np.testing.assert_array_equal(s["u"], np.clip(s["u_cmd"], -0.5, 0.5))
