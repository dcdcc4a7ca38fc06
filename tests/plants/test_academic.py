"""The academic MIMO plant of eq. (78)-(79) (Boulkroune et al. 2009, Section 5.2) and its MuJoCo model."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.plants.academic import AcademicPlant, academic_F, academic_G, build_academic_model
from fuzzy_mujoco.plants.plant import get_plant_class

N_STATES = 256
DT = 1e-3


def random_states(seed: int, n: int = N_STATES, scale: float = 3.0) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-scale, scale, size=(n, 4))


# Eq. (78) re-typed from the paper, independently of fuzzy_mujoco.plants.academic.
def F_ref(x):
    x11, x12, x21, x22 = x
    return np.array([x21 - 0.3 * np.sin(x11 * x12) + x12 * x12, x22 * x22 + x11 + x12 * x12])


def G_ref(x):
    x11, _, x21, _ = x
    return np.array([[3 + np.cos(x11), 1 + x21 * x21], [-1.0, 1 + x21 * x21]])


def make(control_direction=1, integrator="Euler", timestep=DT) -> AcademicPlant:
    return AcademicPlant({}, control_direction, timestep, integrator)


# ---- closed forms ---------------------------------------------------------------------------------


def test_F_G_match_eq78_at_random_states():
    for x in random_states(0):
        np.testing.assert_allclose(academic_F(x), F_ref(x), rtol=1e-14, atol=1e-14)
        np.testing.assert_allclose(academic_G(x), G_ref(x), rtol=1e-14, atol=1e-14)
        assert academic_F(x).shape == (2,) and academic_G(x).shape == (2, 2)


@pytest.mark.parametrize(
    "x, F, G",
    [
        ((0, 0, 0, 0), (0, 0), ((4, 1), (-1, 1))),
        ((math.pi, 0, 2, 0), (2, math.pi), ((2, 5), (-1, 5))),
        # x12 = 2, x22 = 3 tell x12² from x22² in F2; x11 x12 = 2 inside the sine.
        ((1, 2, 0, 3), (-0.3 * math.sin(2) + 4, 9 + 1 + 4), ((3 + math.cos(1), 1), (-1, 1))),
        ((0.5, 0, 0.5, 0), (0.5, 0.5), ((3 + math.cos(0.5), 1.25), (-1, 1.25))),
    ],
)
def test_F_G_hand_values(x, F, G):
    np.testing.assert_allclose(academic_F(np.array(x, float)), F, rtol=0, atol=1e-15)
    np.testing.assert_allclose(academic_G(np.array(x, float)), G, rtol=0, atol=1e-15)


def test_G_is_not_symmetric():
    # Section 5.2: "the control gain matrix is not symmetric" — g12 = 1 + x21² >= 1 but g21 = -1.
    for x in random_states(1):
        G = academic_G(x)
        assert G[0, 1] - G[1, 0] >= 2.0


def test_leading_principal_minors_positive_so_D_is_identity():
    from fuzzy_mujoco.paper.decomposition import sign_pattern_D

    xs = np.vstack([random_states(2, scale=10.0), [[math.pi, 0, 0, 0], [-math.pi, 5, 0, -5]]])
    for x in xs:
        G = academic_G(x)
        d1, d2 = G[0, 0], np.linalg.det(G)
        assert d1 == pytest.approx(3 + math.cos(x[0]), abs=1e-15) and d1 >= 2.0
        assert d2 == pytest.approx((1 + x[2] ** 2) * (4 + math.cos(x[0])), rel=1e-12) and d2 >= 3.0 - 1e-12
        # D = diag(sign Δ1, sign Δ2/Δ1) = I (Lemma 2, eq. 57; Section 5.2).
        np.testing.assert_array_equal(np.sign([d1, d2 / d1]), [1.0, 1.0])
        np.testing.assert_array_equal(sign_pattern_D(G), [1.0, 1.0])


# ---- the MuJoCo model ----------------------------------------------------------------------------


def test_model_is_two_unit_masses_on_slides():
    m = build_academic_model()
    assert (m.nq, m.nv, m.nu) == (2, 2, 0)
    assert [m.joint(i).name for i in range(m.njnt)] == ["y1", "y2"]
    assert m.opt.integrator == mujoco.mjtIntegrator.mjINT_EULER and m.opt.timestep == DT
    np.testing.assert_array_equal(m.opt.gravity, 0.0)
    np.testing.assert_array_equal(m.dof_damping, 0.0)
    np.testing.assert_array_equal(m.dof_armature, 0.0)
    np.testing.assert_array_equal(m.body_mass[1:], [1.0, 1.0])
    d = mujoco.MjData(m)
    d.qpos[:], d.qvel[:] = (0.3, -1.2), (2.0, -0.7)
    mujoco.mj_forward(m, d)
    M = np.zeros((2, 2))
    mujoco.mj_fullM(m, d, M)
    np.testing.assert_array_equal(M, np.eye(2))
    np.testing.assert_array_equal(d.qfrc_bias, 0.0)
    assert d.ncon == 0


def test_interface_and_registration():
    assert get_plant_class("academic") is AcademicPlant
    assert AcademicPlant.P == 2 and AcademicPlant.DEGREES == (2, 2)
    assert AcademicPlant.STATE_NAMES == ("x11", "x12", "x21", "x22")
    assert AcademicPlant.X0_DEFAULT == paper.EX2_X0 == (0.5, 0.0, 0.5, 0.0)
    assert AcademicPlant.PARAM_DEFAULTS == {}


def test_reset_and_state_follow_the_state_convention():
    p = make()
    p.reset(np.array([0.1, 0.2, 0.3, 0.4]))
    np.testing.assert_array_equal(p.data.qpos, [0.1, 0.3])
    np.testing.assert_array_equal(p.data.qvel, [0.2, 0.4])
    x = p.state()
    np.testing.assert_array_equal(x, [0.1, 0.2, 0.3, 0.4])
    x[0] = 99.0  # a copy
    assert p.data.qpos[0] == 0.1


@pytest.mark.parametrize("control_direction", [1, -1])
@pytest.mark.parametrize("seed", range(8))
def test_one_euler_step_is_semi_implicit_euler_of_eq79(seed, control_direction):
    rng = np.random.default_rng(100 + seed)
    x, u, dist = rng.uniform(-2, 2, 4), rng.uniform(-3, 3, 2), rng.uniform(-1, 1, 2)
    p = make(control_direction)
    p.reset(x)
    p.apply(u, dist)
    mujoco.mj_step(p.model, p.data)
    qvel0, qpos0 = x[[1, 3]], x[[0, 2]]
    acc = F_ref(x) + control_direction * G_ref(x) @ u + dist
    qvel1 = qvel0 + DT * acc
    qpos1 = qpos0 + DT * qvel1
    np.testing.assert_allclose(p.data.qacc, acc, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p.data.qvel, qvel1, rtol=0, atol=1e-12)
    np.testing.assert_allclose(p.data.qpos, qpos1, rtol=0, atol=1e-12)


def test_control_direction_flips_only_the_G_u_part():
    rng = np.random.default_rng(7)
    x, u, dist = rng.uniform(-2, 2, 4), rng.uniform(-3, 3, 2), rng.uniform(-1, 1, 2)
    qfrc = {}
    for cd in (1, -1):
        p = make(cd)
        p.reset(x)
        p.apply(u, dist)
        qfrc[cd] = p.data.qfrc_applied.copy()
        np.testing.assert_array_equal(p.gain_matrix(x), cd * G_ref(x))
    Gu = G_ref(x) @ u
    assert np.linalg.norm(Gu) > 0.1
    np.testing.assert_allclose(qfrc[1] - qfrc[-1], 2 * Gu, atol=1e-12)
    np.testing.assert_allclose(qfrc[1] + qfrc[-1], 2 * (F_ref(x) + dist), atol=1e-12)


def test_apply_reads_the_current_state():
    # The held force is F(x) + G(x)u of the state at the moment apply is called, not at reset.
    p = make()
    p.reset(np.zeros(4))
    p.data.qpos[:], p.data.qvel[:] = (1.0, 2.0), (3.0, -1.0)
    p.apply(np.array([1.0, -2.0]), np.zeros(2))
    x = np.array([1.0, 3.0, 2.0, -1.0])
    np.testing.assert_allclose(p.data.qfrc_applied, F_ref(x) + G_ref(x) @ [1.0, -2.0], atol=1e-12)


@pytest.mark.parametrize("integrator", ["implicitfast", "implicit"])
def test_implicit_integrators_match_euler(integrator):
    # No velocity-dependent forces in the model, so the implicit integrators reduce to Euler.
    rng = np.random.default_rng(11)
    x, u, dist = rng.uniform(-2, 2, 4), rng.uniform(-3, 3, 2), rng.uniform(-1, 1, 2)
    out = []
    for name in ("Euler", integrator):
        p = make(integrator=name)
        p.reset(x)
        p.apply(u, dist)
        mujoco.mj_step(p.model, p.data)
        out.append(p.state())
    np.testing.assert_allclose(out[1], out[0], rtol=0, atol=1e-12)


def test_no_mujoco_warnings_over_1000_steps():
    rng = np.random.default_rng(3)
    p = make()
    p.reset(np.array(paper.EX2_X0))
    for k in range(1000):
        p.state()
        p.apply(rng.uniform(-0.1, 0.1, 2), np.full(2, 0.1 if k < 500 else -0.1))
        mujoco.mj_step(p.model, p.data)
    counts = [int(p.data.warning[i].number) for i in range(mujoco.mjtWarning.mjNWARNING)]
    assert counts == [0] * len(counts), counts
    assert np.all(np.isfinite(p.state()))
    assert p.data.time == pytest.approx(1000 * DT)
    assert not np.allclose(p.state(), paper.EX2_X0)  # it did move


def test_params_raise_config_error():
    with pytest.raises(ConfigError, match="no parameters") as exc:
        AcademicPlant.validate_params({"mass": 1.0, "other": 2})
    assert exc.value.key == "plant.params.mass"
    with pytest.raises(ConfigError) as exc:
        AcademicPlant({"k": 1}, 1, DT, "Euler")
    assert exc.value.key == "plant.params.k"
    AcademicPlant.validate_params({})  # no error


@pytest.mark.parametrize(
    "kwargs, key",
    [
        ({"control_direction": 0}, "plant.control_direction"),
        ({"control_direction": True}, "plant.control_direction"),
        ({"timestep": 0.0}, "sim.timestep"),
        ({"timestep": float("nan")}, "sim.timestep"),
        ({"integrator": "leapfrog"}, "sim.integrator"),
    ],
)
def test_bad_construction_arguments(kwargs, key):
    args = {"control_direction": 1, "timestep": DT, "integrator": "Euler", **kwargs}
    with pytest.raises(ConfigError) as exc:
        AcademicPlant({}, args["control_direction"], args["timestep"], args["integrator"])
    assert exc.value.key == key


def test_academic_F_accepts_any_shape_of_four_numbers():
    from fuzzy_mujoco.plants.academic import academic_F, academic_G

    x = np.array([0.5, -0.2, 1.0, 0.3])
    for shaped in (x.reshape(4, 1), x.reshape(1, 4), list(x)):
        np.testing.assert_array_equal(academic_F(shaped), academic_F(x))
        np.testing.assert_array_equal(academic_G(shaped), academic_G(x))
