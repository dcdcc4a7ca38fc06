"""Unmodelled dynamics through MjSpec: eq. 76 stays exact, a payload adds its closed form, events act."""

import math

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.plants.arm import ArmParams, arm_mass_matrix, build_arm_model
from fuzzy_mujoco.plants.unmodelled import (
    Unmodelled,
    build_unmodelled_arm,
    event_arrays,
    event_schedule,
    event_views,
    payload_mass_matrix,
    unmodelled_from_config,
)
from fuzzy_mujoco.sim import chain as C

RTOL, ATOL = 1e-12, 1e-13
P = ArmParams()
QS = [(0.0, 0.0), (0.3, -1.2), (-2.0, 2.5), (1.0, math.pi)]


def _fullM(m, q, qd=(0.0, 0.0)):
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = q, qd
    mujoco.mj_forward(m, d)
    M = np.zeros((2, 2))
    mujoco.mj_fullM(m, d, M)
    return M, d


def test_paper_parameters_without_payload_are_eq76():
    for reserve in (False, True):  # a reserved massless payload body changes nothing
        m = build_unmodelled_arm(P, 1, 1e-3, "Euler", Unmodelled(payload_body=reserve))
        assert m.nbody == (4 if reserve else 3)
        for q in QS:
            M, _ = _fullM(m, q)
            np.testing.assert_allclose(M, arm_mass_matrix(np.array(q), P), rtol=RTOL, atol=ATOL)
            assert np.array_equal(M, _fullM(build_arm_model(P), q)[0])


def test_payload_adds_the_point_mass_closed_form():
    u = unmodelled_from_config(None, {"mass": 1.5, "offset": [0.1, -0.05, 0.02]})
    m = build_unmodelled_arm(P, 1, 1e-3, "Euler", u)
    r = (1.0 + 0.1, -0.05)  # end_point (1, 0, 0) plus the offset, link-2 axes from the elbow
    for q in QS:
        M, _ = _fullM(m, q)
        np.testing.assert_allclose(M, payload_mass_matrix(np.array(q), P, 1.5, r), rtol=RTOL, atol=ATOL)
        assert not np.allclose(M, arm_mass_matrix(np.array(q), P))


def test_armature_and_damping_enter_as_documented():
    u = unmodelled_from_config({"armature": [0.01, 0.02], "damping": [0.5, 0.3]}, None)
    m = build_unmodelled_arm(P, 1, 1e-3, "Euler", u)
    M, d = _fullM(m, (0.4, 0.7), qd=(1.5, -2.0))
    np.testing.assert_allclose(M, payload_mass_matrix(np.array([0.4, 0.7]), P, 0.0, (0, 0), (0.01, 0.02)),
                               rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(d.qfrc_passive, [-0.5 * 1.5, 0.3 * 2.0], rtol=RTOL)


def test_frictionloss_holds_the_arm_below_its_level():
    u = unmodelled_from_config({"frictionloss": 0.5}, None)
    m = build_unmodelled_arm(P, 1, 1e-3, "Euler", u)
    for torque, moves in ((0.3, False), (2.0, True)):
        d = mujoco.MjData(m)
        for _ in range(200):
            d.ctrl[:] = torque
            mujoco.mj_step(m, d)
        assert (abs(d.qpos[0]) > 1e-3) == moves


def test_an_event_changes_body_mass_at_its_step():
    events = [{"t": 0.010, "set": {"plant.payload.mass": 1.5, "plant.params.damping": [0.1, 0.2]}},
              {"t": 0.0205, "set": {"plant.payload.offset": [0.0, 0.1]}}]
    u = unmodelled_from_config(None, None, events)
    assert u.payload_body and u.payload_mass == 0.0
    m = build_unmodelled_arm(P, 1, 1e-3, "Euler", u)
    sched = event_schedule(events, m, 1e-3, duration=1.0)
    assert [e[0] for e in sched] == [10, 10, 10, 21, 21, 21]
    ep = C.EventParams(*event_arrays(sched), np.zeros(1, np.int64), event_views(m))  # the chain's events stage
    d = mujoco.MjData(m)
    q = (0.3, -0.4)
    d.qpos[:] = q
    masses, Ms = [], []
    for k in range(30):
        (C.apply_events if k % 2 else interpreted(C.apply_events))(ep, k)
        masses.append(m.body_mass[3])
        mujoco.mj_forward(m, d)
        M = np.zeros((2, 2))
        mujoco.mj_fullM(m, d, M)
        Ms.append(M)
    assert masses == [0.0] * 10 + [1.5] * 20
    np.testing.assert_allclose(Ms[9], arm_mass_matrix(np.array(q), P), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(Ms[10], payload_mass_matrix(np.array(q), P, 1.5, (1.0, 0.0)), rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(Ms[21], payload_mass_matrix(np.array(q), P, 1.5, (1.0, 0.1)), rtol=RTOL, atol=ATOL)
    assert list(m.dof_damping) == [0.1, 0.2]


@pytest.mark.parametrize("events,key", [
    ([{"t": 1.0, "set": {"plant.params.lce": 0.7}}], r"events\[0\]\.set\.plant\.params\.lce"),
    ([{"t": 1.0, "set": {"sim.timestep": 0.1}}], r"events\[0\]\.set\.sim\.timestep"),
    ([{"t": 1.0, "set": {"plant.payload.mass": -1}}], r"events\[0\]\.set\.plant\.payload\.mass"),
    ([{"t": 1.0, "set": {"plant.params.damping": [1, 2, 3]}}], r"plant\.params\.damping"),
    ([{"t": -1.0, "set": {}}], r"events\[0\]\.t"),
    ([{"t": 99.0, "set": {}}], r"events\[0\]\.t"),
    ([{"at": 1.0}], r"events\[0\]"),
])
def test_anything_else_is_refused_naming_the_key(events, key):
    m = build_unmodelled_arm(P, 1, 1e-3, "Euler", Unmodelled(payload_body=True))
    with pytest.raises(ConfigError, match=key):
        event_schedule(events, m, 1e-3, duration=20.0)


def test_payload_event_without_its_body_is_refused():
    m = build_arm_model(P)
    with pytest.raises(ConfigError, match="no body 'payload'"):
        event_schedule([{"t": 1.0, "set": {"plant.payload.mass": 1.0}}], m, 1e-3)


@pytest.mark.parametrize("extra,payload,key", [
    ({"damping": -1}, None, "plant.params.damping"),
    ({"armature": [1, 2, 3]}, None, "plant.params.armature"),
    (None, {"mass": "heavy"}, "plant.payload.mass"),
    (None, {"mass": 1, "offset": 0.1}, "plant.payload.offset"),
])
def test_bad_unmodelled_values_name_the_key(extra, payload, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        unmodelled_from_config(extra, payload)


def test_defaults_and_a_massless_payload_body_leave_the_trajectory_bit_identical():
    runs = []
    for model in (build_arm_model(P), build_unmodelled_arm(P, 1, 1e-3, "Euler", Unmodelled()),
                  build_unmodelled_arm(P, 1, 1e-3, "Euler", Unmodelled(payload_body=True))):
        d = mujoco.MjData(model)
        d.qpos[:] = (0.25, 0.25)
        for k in range(2000):
            d.ctrl[:] = (3 * math.sin(k * 1e-3), math.cos(k * 1e-3))
            d.qfrc_applied[:] = (1.0, -1.0)
            mujoco.mj_step(model, d)
        runs.append(np.concatenate([d.qpos, d.qvel]))
    assert np.array_equal(runs[0], runs[1]) and np.array_equal(runs[0], runs[2])
