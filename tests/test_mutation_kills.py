"""Tests written to kill the mutants that scripts/mutation_score.py found alive (docs/testing.md).

Each test names the property it checks; the comment says which mutant it was written for.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_mujoco.paper.robust_terms import ROBUST_KINDS, robust_function

# ---- robust terms (eq. 39, Remark 9(a)) ----------------------------------------------------------------


def test_sign_is_plus_minus_one_for_small_and_fractional_S():
    sign = robust_function("sign")  # mutants: s > 0.0 → s > 1.0, s < 0.0 → s < 1.0
    assert [sign(s) for s in (0.5, 1e-300, -0.5, -1e-300, 0.0)] == [1.0, 1.0, -1.0, -1.0, 0.0]


def test_sat_clips_at_both_ends():
    sat = robust_function("sat", k=2)  # mutants: the lower clip -1.0 → -2.0, the upper 1.0 → 2.0
    assert (sat(-1.0), sat(-0.25), sat(0.25), sat(1.0)) == (-1.0, -0.5, 0.5, 1.0)


def test_arctan_and_ratio_closed_forms_at_moderate_S():
    """(2/π) atan(kS) and S/(ε + |S|) away from the points where they coincide (kS = 1 gives both 0.5)."""
    assert robust_function("arctan", k=5)(0.1) == pytest.approx(2 / math.pi * math.atan(0.5), rel=1e-15)
    assert robust_function("arctan", k=5)(-0.3) == pytest.approx(-2 / math.pi * math.atan(1.5), rel=1e-15)
    assert robust_function("ratio", eps=0.1)(0.3) == pytest.approx(0.75, rel=1e-15)
    assert robust_function("ratio", eps=0.1)(-0.3) == pytest.approx(-0.75, rel=1e-15)
    assert robust_function("tanh", k=3)(-0.2) == pytest.approx(math.tanh(-0.6), rel=1e-15)


def test_robust_function_defaults_are_k_10_and_eps_0_01():
    assert robust_function("tanh")(0.05) == pytest.approx(math.tanh(0.5), rel=1e-15)
    assert robust_function("sat")(0.05) == pytest.approx(0.5, rel=1e-15)
    assert robust_function("ratio")(0.01) == pytest.approx(0.5, rel=1e-15)


def test_unknown_robust_kind_names_the_choices():
    with pytest.raises(ValueError) as info:
        robust_function("sgn")
    assert str(info.value) == f"unknown robust term 'sgn'; expected one of {', '.join(ROBUST_KINDS)}"
    assert "sign, tanh, sat, arctan, ratio" in str(info.value)
    assert np.isfinite(robust_function("sign")(1.0))


# ---- fuzzy basis (eq. 22-23) ---------------------------------------------------------------------------


def test_two_fuzzy_sets_are_a_valid_universe():
    from fuzzy_mujoco.paper.fuzzy_basis import InputUniverse

    u = InputUniverse(-1.0, 3.0, 2)  # mutant: n < 2 → n < 3
    np.testing.assert_array_equal(u.centres, [-1.0, 3.0])


def test_many_sets_take_the_bisection_path_and_match_the_closed_form():
    """n > 16 triangular sets use the bisection branch: (k, w) still the two sets around x."""
    from fuzzy_mujoco.paper.fuzzy_basis import FuzzyBasis, InputUniverse

    u = InputUniverse(0.0, 20.0, 21)  # centres 0, 1, ..., 20
    basis = FuzzyBasis([u])
    for x, k, w in ((3.25, 3, 0.75), (0.0, 0, 1.0), (19.5, 19, 0.5), (-5.0, 0, 1.0), (25.0, 19, 0.0)):
        psi = basis.psi(np.array([x]))
        want = np.zeros(21)
        want[k], want[k + 1] = w, 1.0 - w
        np.testing.assert_allclose(psi, want, atol=1e-15, err_msg=f"x = {x}")


def test_too_wide_a_universe_says_how_to_fix_it():
    from fuzzy_mujoco.errors import ConfigError
    from fuzzy_mujoco.paper.fuzzy_basis import InputUniverse

    with pytest.raises(ConfigError, match="choose bounds of moderate size and spread"):
        InputUniverse(-1e308, 1e308, 5).validate("controller.fuzzy.universes.q1")


# ---- the PI law's running ‖J‖² (adaptation_law.pi_advance) ----------------------------------------------


def test_running_q_is_recomputed_exactly_every_RECOMPUTE_EVERY_updates():
    """cnt_q counts updates since the exact ‖J‖²; the RECOMPUTE_EVERY-th update resets it to 0."""
    from tests_support_pi import one_system

    from fuzzy_mujoco.paper.adaptation_law import RECOMPUTE_EVERY, pi_advance, pi_eval

    pp, ps = one_system()
    for k in range(1, RECOMPUTE_EVERY + 1):
        pi_eval(0, 0.01, pp, ps)
        pi_advance(0, 1e-6, pp, ps)
        assert ps.cnt_q[0] == (k % RECOMPUTE_EVERY), k  # mutants: += 1 → -= 1, < → <=


# ---- Nussbaum functions: every code of nussbaum_value is its named function ------------------------------


def test_nussbaum_value_dispatches_every_code_to_its_function():
    from fuzzy_mujoco.paper.nussbaum_functions import NUSSBAUM_CODES, NUSSBAUM_FUNCTIONS, nussbaum_value

    assert len(NUSSBAUM_CODES) == len(NUSSBAUM_FUNCTIONS) == 8
    for name, code in NUSSBAUM_CODES.items():
        f = NUSSBAUM_FUNCTIONS[name]
        for z in (0.3, 1.7, -2.4, 5.5):
            assert nussbaum_value.py_func(code, z) == f(z), (name, z)
            assert nussbaum_value(code, z) == f(z), (name, z)


# ---- controllers, plants ---------------------------------------------------------------------------------


def test_controller3_on_the_arm_defaults_to_its_recommended_step():
    from fuzzy_mujoco.config.loader import load_config

    assert load_config(overrides=["controller.type=nussbaum"])["sim"]["timestep"] == 2e-4
    assert load_config(overrides=["controller.type=nussbaum", "plant.type=academic"])["sim"]["timestep"] == 5e-4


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


def test_academic_F_accepts_any_shape_of_four_numbers():
    from fuzzy_mujoco.plants.academic import academic_F, academic_G

    x = np.array([0.5, -0.2, 1.0, 0.3])
    for shaped in (x.reshape(4, 1), x.reshape(1, 4), list(x)):
        np.testing.assert_array_equal(academic_F(shaped), academic_F(x))
        np.testing.assert_array_equal(academic_G(shaped), academic_G(x))


def test_pd_torque_is_kp_e_plus_kd_edot_by_hand():
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.sim.experiment import Experiment

    cfg = load_config(overrides=["controller.type=pd", "controller.kp=[30, 40]", "controller.kd=[5, 6]"])
    exp = Experiment.from_config(cfg)
    obs = exp.tracker.observe(0.7, np.array([0.3, -0.4, 0.1, 0.7]))
    np.testing.assert_allclose(exp.controller.torque(obs), [30, 40] * obs.e + np.array([5, 6]) * obs.e_dot,
                               rtol=1e-14)
    assert np.all(obs.e != 0.0) and np.all(obs.e_dot != 0.0)


@pytest.mark.parametrize("key", ["robust.eps", "robust.k", "lambda"])
def test_fuzzy_controller_positive_keys_refuse_zero(key):
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.errors import ConfigError

    with pytest.raises(ConfigError) as info:
        load_config(overrides=[f"controller.{key}=0"])
    assert info.value.key.startswith(f"controller.{key}")


def test_fuzzy_controllers_default_to_a_1_ms_step():
    from fuzzy_mujoco.config.loader import load_config

    for ctrl in ("direct", "indirect"):
        for plant in ("arm", "academic"):
            cfg = load_config(overrides=[f"controller.type={ctrl}", f"plant.type={plant}"])
            assert cfg["sim"]["timestep"] == 1e-3, (ctrl, plant)


# ---- decomposition (Lemma 2, eq. 57) -------------------------------------------------------------------


def test_an_integer_matrix_decomposes_like_its_float_copy():
    from fuzzy_mujoco.paper.decomposition import gsdt_decomposition

    G = np.array([[2, 1], [3, -4]])  # ints: the elimination must work in floats
    for a, b in zip(gsdt_decomposition(G), gsdt_decomposition(G.astype(float))):
        np.testing.assert_array_equal(a, b)
    Gs, D, T = gsdt_decomposition(G)
    np.testing.assert_allclose(Gs @ D @ T, G, rtol=1e-14)


def test_zero_and_singular_matrices_cite_lemma_2():
    from fuzzy_mujoco.paper.decomposition import gsdt_decomposition

    for G in (np.zeros((2, 2)), np.array([[0.0, 1.0], [1.0, 0.0]])):
        with pytest.raises(ValueError, match=r"Lemma 2 \(eq\. 57\) needs every leading principal minor non-zero$"):
            gsdt_decomposition(G)


def test_decomposition_errors_name_the_function():
    from fuzzy_mujoco.paper.decomposition import gsdt_decomposition, leading_principal_minors, sign_pattern_D

    for f in (gsdt_decomposition, sign_pattern_D):
        with pytest.raises(ValueError, match=rf"^{f.__name__}: leading principal minor Δ_1 = det G\[:1, :1\] is zero"):
            f(np.array([[0.0, 1.0], [1.0, 0.0]]))
    for f in (gsdt_decomposition, sign_pattern_D, leading_principal_minors):
        with pytest.raises(ValueError, match=rf"^{f.__name__}: "):
            f(np.ones((2, 3)))


# ---- the chain: the torque limit clips the applied u and records the commanded one -----------------------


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
