"""MuJoCo's arm against the closed forms of eq. (76)-(77) (Boulkroune et al. 2009, Section 5.1)."""

from __future__ import annotations

import dataclasses
import math

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.errors import AssetError, ConfigError
from fuzzy_mujoco.io.resources import asset_path
from fuzzy_mujoco.plants import arm as plant
from fuzzy_mujoco.plants.arm import (
    ArmParams,
    arm_bias,
    arm_coefficients,
    arm_coriolis_matrix,
    arm_F_G,
    arm_h,
    arm_mass_matrix,
    build_arm_model,
    build_arm_spec,
)

N_STATES = 128
RTOL, ATOL = 1e-9, 1e-12

PARAM_SETS = {
    "paper": ArmParams(),
    "other": ArmParams(m1=1.7, me=0.8, l1=0.7, lc1=0.3, lce=0.45, I1=0.05, Ie=0.09, delta_e_deg=-20.0),
}
params = pytest.mark.parametrize("p", list(PARAM_SETS.values()), ids=list(PARAM_SETS))


def random_states(seed: int, n: int = N_STATES) -> tuple[np.ndarray, np.ndarray]:
    rng = np.random.default_rng(seed)
    return rng.uniform(-np.pi, np.pi, size=(n, 2)), rng.uniform(-5.0, 5.0, size=(n, 2))


def forward(m: mujoco.MjModel, d: mujoco.MjData, q, qd, u=(0.0, 0.0)) -> np.ndarray:
    """Set the state and ctrl, run mj_forward, return MuJoCo's dense inertia matrix."""
    d.qpos[:], d.qvel[:], d.ctrl[:] = q, qd, u
    d.qfrc_applied[:] = 0.0
    mujoco.mj_forward(m, d)
    M = np.zeros((m.nv, m.nv))
    mujoco.mj_fullM(m, d, M)
    return M


def test_paper_coefficients_closed_form():
    a1, a2, a3, a4 = arm_coefficients(ArmParams())
    # Section 5.1 numbers, written out from the formulas of eq. (76).
    assert a1 == pytest.approx(0.12 + 1 * 0.5**2 + 0.25 + 2 * 0.6**2 + 2 * 1**2)
    assert a2 == pytest.approx(0.25 + 2 * 0.6**2)
    assert a3 == pytest.approx(2 * 1 * 0.6 * math.cos(math.pi / 6))
    assert a4 == pytest.approx(2 * 1 * 0.6 * math.sin(math.pi / 6))


@params
def test_closed_forms_are_eq76(p):
    a1, a2, a3, a4 = arm_coefficients(p)
    q, qd = np.array([0.4, -1.3]), np.array([2.0, -0.7])
    c, s = math.cos(q[1]), math.sin(q[1])
    np.testing.assert_allclose(
        arm_mass_matrix(q, p),
        [[a1 + 2 * a3 * c + 2 * a4 * s, a2 + a3 * c + a4 * s], [a2 + a3 * c + a4 * s, a2]],
        rtol=RTOL,
    )
    h = a3 * s - a4 * c
    assert arm_h(q[1], p) == pytest.approx(h, rel=RTOL)
    C = [[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]]
    np.testing.assert_allclose(arm_coriolis_matrix(q, qd, p), C, rtol=RTOL, atol=ATOL)
    np.testing.assert_allclose(arm_bias(q, qd, p), np.array(C) @ qd, rtol=RTOL)


@params
def test_mujoco_mass_matrix_and_bias_match_eq76(p):
    m = build_arm_model(p)
    d = mujoco.MjData(m)
    qs, qds = random_states(seed=76)
    for q, qd in zip(qs, qds):
        M = forward(m, d, q, qd)
        np.testing.assert_allclose(M, arm_mass_matrix(q, p), rtol=RTOL, atol=ATOL)
        np.testing.assert_allclose(d.qfrc_bias, arm_bias(q, qd, p), rtol=RTOL, atol=ATOL)


@params
def test_gravity_does_no_work(p):
    m = build_arm_model(p)
    assert np.linalg.norm(m.opt.gravity) > 9.0  # gravity is on, so a zero bias means the axes are vertical
    d = mujoco.MjData(m)
    qs, _ = random_states(seed=9)
    for q in qs:
        forward(m, d, q, np.zeros(2))
        np.testing.assert_allclose(d.qfrc_bias, 0.0, atol=ATOL)


def test_xml_numbers_are_the_paper_defaults():
    """The XML's own numbers equal ArmParams() written in by build_arm_spec."""
    raw = mujoco.MjModel.from_xml_path(str(asset_path("two_link_arm.xml")))
    built = build_arm_model(ArmParams())
    for field in ("body_mass", "body_ipos", "body_inertia", "body_pos", "geom_size", "geom_pos", "actuator_gear"):
        np.testing.assert_allclose(getattr(raw, field), getattr(built, field), rtol=1e-12, atol=ATOL, err_msg=field)


def test_model_structure():
    m = build_arm_model()
    for obj, names in [
        (mujoco.mjtObj.mjOBJ_JOINT, ["shoulder", "elbow"]),
        (mujoco.mjtObj.mjOBJ_BODY, ["link1", "link2"]),
        (mujoco.mjtObj.mjOBJ_ACTUATOR, ["shoulder_motor", "elbow_motor"]),
        (mujoco.mjtObj.mjOBJ_SITE, ["end_point"]),
    ]:
        assert all(mujoco.mj_name2id(m, obj, n) >= 0 for n in names), names
    assert m.nq == m.nv == m.nu == 2
    assert not m.jnt_limited.any() and not m.actuator_ctrllimited.any()
    np.testing.assert_array_equal(m.dof_armature, 0.0)
    np.testing.assert_array_equal(m.dof_damping, 0.0)
    np.testing.assert_array_equal(m.dof_frictionloss, 0.0)
    np.testing.assert_array_equal(m.geom_contype, 0)
    np.testing.assert_array_equal(m.geom_conaffinity, 0)
    key = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")
    assert key >= 0
    np.testing.assert_array_equal(m.key_qpos[key], 0.0)


def test_visual_geoms_follow_l1():
    p = PARAM_SETS["other"]
    m = build_arm_model(p)
    g = mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_GEOM, "link1_visual")
    assert m.geom_size[g, 1] == pytest.approx(p.l1 / 2)  # capsule half-length
    np.testing.assert_allclose(m.geom_pos[g], [p.l1 / 2, 0.0, 0.0])
    np.testing.assert_allclose(m.body_pos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_BODY, "link2")], [p.l1, 0, 0])


@pytest.mark.parametrize("integrator", ["Euler", "implicitfast", "implicit", "RK4"])
@params
def test_steps_1000_without_warnings(p, integrator):
    m = build_arm_model(p, timestep=1e-3, integrator=integrator)
    assert m.opt.integrator == plant._INTEGRATORS[integrator]
    assert m.opt.timestep == 1e-3
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, 0)
    q_start = d.qpos.copy()
    for i in range(1000):
        t = i * m.opt.timestep
        d.ctrl[:] = [2.0 * math.sin(t), -1.5 * math.cos(2 * t)]
        mujoco.mj_step(m, d)
    assert all(d.warning[i].number == 0 for i in range(len(d.warning)))
    assert np.isfinite(d.qpos).all() and np.isfinite(d.qvel).all()
    assert not np.allclose(d.qpos, q_start)  # the torques moved the arm


@pytest.mark.parametrize("direction", [1, -1])
@params
def test_control_direction_flips_gear(p, direction):
    m = build_arm_model(p, control_direction=direction)
    np.testing.assert_array_equal(m.actuator_gear[:, 0], direction)
    d = mujoco.MjData(m)
    rng = np.random.default_rng(3)
    for _ in range(N_STATES):
        q, u = rng.uniform(-np.pi, np.pi, 2), rng.uniform(-10.0, 10.0, 2)
        forward(m, d, q, np.zeros(2), u)
        np.testing.assert_allclose(d.qacc, direction * np.linalg.solve(arm_mass_matrix(q, p), u), rtol=RTOL, atol=ATOL)


@pytest.mark.parametrize("name", ["m1", "me", "l1", "lc1", "lce", "I1", "Ie"])
@pytest.mark.parametrize("bad", [0.0, -1.0, math.nan, math.inf])
def test_invalid_params_raise(name, bad):
    p = dataclasses.replace(ArmParams(), **{name: bad})
    with pytest.raises(ConfigError) as err:
        p.validate()
    assert err.value.key == f"plant.params.{name}"
    with pytest.raises(ConfigError):
        build_arm_model(p)


@pytest.mark.parametrize("bad", [math.nan, math.inf, "30"])
def test_invalid_delta_e_raises(bad):
    with pytest.raises(ConfigError, match="plant.params.delta_e_deg"):
        ArmParams(delta_e_deg=bad).validate()


def test_any_finite_delta_e_is_valid():
    p = ArmParams(delta_e_deg=-200.0)
    assert p.validate() is p
    assert p.delta_e == pytest.approx(math.radians(-200.0))


@pytest.mark.parametrize("bad", [0, 2, -2, True, 0.5])
def test_invalid_control_direction_raises(bad):
    with pytest.raises(ConfigError) as err:
        build_arm_spec(ArmParams(), control_direction=bad)
    assert err.value.key == "plant.control_direction"


def test_invalid_sim_options_raise():
    with pytest.raises(ConfigError, match="sim.integrator"):
        build_arm_model(integrator="euler")
    for bad in (0.0, -1e-3, math.nan):
        with pytest.raises(ConfigError, match="sim.timestep"):
            build_arm_model(timestep=bad)


def test_compile_failure_is_asset_error(tmp_path, monkeypatch):
    xml = asset_path("two_link_arm.xml").read_text().replace('joint="elbow"/>', 'joint="no_such_joint"/>')
    broken = tmp_path / "two_link_arm.xml"
    broken.write_text(xml)
    monkeypatch.setattr(plant, "asset_path", lambda name: broken)
    with pytest.raises(AssetError, match="does not compile") as err:
        build_arm_model()
    assert "\n" not in str(err.value)


@params
def test_G_is_symmetric_positive_definite(p):
    qs, qds = random_states(seed=1)
    for q, qd in zip(qs, qds):
        _, G = arm_F_G(np.array([q[0], qd[0], q[1], qd[1]]), p)
        np.testing.assert_array_equal(G, G.T)
        assert np.linalg.eigvalsh(G).min() > 0.0


@pytest.mark.parametrize("direction", [1, -1])
@params
def test_F_G_reproduce_mujoco_qacc(p, direction):
    m = build_arm_model(p, control_direction=direction)
    d = mujoco.MjData(m)
    qs, qds = random_states(seed=77)
    rng = np.random.default_rng(770)
    for q, qd in zip(qs, qds):
        u = rng.uniform(-10.0, 10.0, 2)
        forward(m, d, q, qd, u)
        F, G = arm_F_G(np.array([q[0], qd[0], q[1], qd[1]]), p)
        np.testing.assert_allclose(d.qacc, F + G @ (direction * u), rtol=RTOL, atol=ATOL)


def _arm_rhs(x, u, p):
    q, qd = x[:2], x[2:]
    return np.concatenate([qd, np.linalg.solve(arm_mass_matrix(q, p), u - arm_bias(q, qd, p))])


def test_rk4_holds_u_constant_across_its_substeps():
    """One MuJoCo RK4 step of the arm equals a classic RK4 of eq. 76 written here with u held at its
    start-of-step value in all four stages; re-evaluating a feedback u at the stages would differ."""
    p, h = ArmParams(), 1e-2
    m = build_arm_model(p, timestep=h, integrator="RK4")
    d = mujoco.MjData(m)
    x0 = np.array([0.4, -0.7, 1.5, -2.0])
    u = np.array([3.0, -1.0])
    d.qpos[:], d.qvel[:], d.ctrl[:] = x0[:2], x0[2:], u
    mujoco.mj_step(m, d)
    k1 = _arm_rhs(x0, u, p)
    k2 = _arm_rhs(x0 + h / 2 * k1, u, p)
    k3 = _arm_rhs(x0 + h / 2 * k2, u, p)
    k4 = _arm_rhs(x0 + h * k3, u, p)
    held = x0 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    got = np.concatenate([d.qpos, d.qvel])
    np.testing.assert_allclose(got, held, rtol=1e-9, atol=1e-12)

    def fb(x):  # a state feedback evaluated at every stage: what "not held" would compute
        return u - 5.0 * x[2:]

    k1 = _arm_rhs(x0, fb(x0), p)
    k2 = _arm_rhs(x0 + h / 2 * k1, fb(x0 + h / 2 * k1), p)
    k3 = _arm_rhs(x0 + h / 2 * k2, fb(x0 + h / 2 * k2), p)
    k4 = _arm_rhs(x0 + h * k3, fb(x0 + h * k3), p)
    moving = x0 + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)
    d2 = mujoco.MjData(m)
    d2.qpos[:], d2.qvel[:], d2.ctrl[:] = x0[:2], x0[2:], fb(x0)
    mujoco.mj_step(m, d2)
    got2 = np.concatenate([d2.qpos, d2.qvel])
    assert np.max(np.abs(got2 - moving)) > 1e3 * np.max(np.abs(got - held)) + 1e-9


@pytest.mark.parametrize("direction", [1, -1])
def test_arm_plant_from_config_is_eq76_with_its_params(direction):
    """ArmPlant built from a config: its params reach the model, its state follows STATE_LAYOUT, and
    gain_matrix is control_direction·M(q)⁻¹ of eq. 76."""
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.config.plan_builder import build_plan
    from fuzzy_mujoco.plants.arm import ArmParams, arm_mass_matrix, rigid_params
    from fuzzy_mujoco.plants.plant import build_plant

    cfg = load_config(overrides=["plant.params.m1=1.7", "plant.params.l1=0.7", f"plant.control_direction={direction}"])
    plant = build_plant(build_plan(cfg))
    assert plant.model.body_mass[1] == 1.7
    x = np.array([0.3, -0.4, 0.1, 0.7])
    plant.reset(x)
    np.testing.assert_array_equal(plant.state(), x)
    np.testing.assert_array_equal(plant.data.qpos, [0.3, 0.1])
    p = ArmParams(**rigid_params(cfg["plant"]["params"]))  # eq. 76's own; damping etc. are not in it
    np.testing.assert_allclose(plant.gain_matrix(x), direction * np.linalg.inv(arm_mass_matrix(x[[0, 2]], p)),
                               rtol=1e-12)
