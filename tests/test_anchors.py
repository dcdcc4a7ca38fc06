"""Independent anchors: values written out by hand from the paper's equations, not by another code path.

Issue 13 planted bugs that the suite missed because every check compared one path with another that
shared the bug. Each test here names the equation it anchors and the planted bug it kills (see
docs/testing.md, "Planted bugs").
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.adaptation_law import (
    ST_C,
    ST_Q,
    ST_QMAX,
    ST_SCALE,
    ST_SIZE,
    PIGains,
    PIParams,
    PIState,
    pi_advance,
    pi_eval,
    pi_integrand,
    pi_theta,
)
from fuzzy_mujoco.plants.arm import ArmParams, arm_bias, arm_mass_matrix, build_arm_model
from fuzzy_mujoco.sim.disturbances import disturbance_sum, make_disturbance
from fuzzy_mujoco.sim.references import DISTURBANCE_KINDS, Disturbance, DisturbanceParams, disturbance, square_wave

# ---- eq. 42 and Remark 3 with S < 0: |S| in the e-modification (planted bug 1) -------------------------

G = PIGains(gamma0=2.0, gamma1=3.0, sigma=0.5)


@pytest.mark.parametrize("S", [0.3, -0.3])
def test_eq42_integrand_uses_abs_S_in_the_e_modification(S):
    """İ = γ0 (S ψ - σ |S| θ), written out: for S = -0.3 the decay term is still -σ·0.3·θ."""
    theta, psi = np.array([1.0, -2.0]), np.array([0.25, 0.75])
    want = 2.0 * (S * psi - 0.5 * 0.3 * theta)  # |S| = 0.3 in both cases
    np.testing.assert_allclose(pi_integrand(theta, S, psi, G), want, rtol=1e-15)
    if S < 0:  # the numbers: 2·(-0.3·0.25 - 0.15·1) = -0.45, 2·(-0.3·0.75 + 0.15·2) = 0.15
        np.testing.assert_allclose(pi_integrand(theta, S, psi, G), [-0.45, 0.15], rtol=1e-14)


@pytest.mark.parametrize("S", [0.4, -0.4])
def test_remark3_theta_uses_abs_S_in_c(S):
    """θ = (I + γ1 S ψ) / (1 + γ1 σ |S|): for |S| = 0.4, c = 1 + 3·0.5·0.4 = 1.6 whatever the sign of S."""
    I, psi = np.array([1.0, -2.0]), np.array([0.25, 0.75])
    np.testing.assert_allclose(pi_theta(I, S, psi, G), (I + 3.0 * S * psi) / 1.6, rtol=1e-15)


def _one_system(J0, gains):
    """PI state of one fuzzy system with len(J0) rules, rules 0 and 2 active with ψ = (0.25, 0.75)."""
    n = len(J0)
    fz_sys = np.array([[0, 0, 0, n]], np.int64)  # columns 2 and 3: offset and count of the rules
    st = np.zeros((1, ST_SIZE))
    st[0, ST_SCALE] = 1.0
    st[0, ST_Q] = st[0, ST_QMAX] = float(np.dot(J0, J0))
    ps = PIState(np.array(J0, float), st, np.zeros(1, np.int64), np.array([[0, 2]], np.int64),
                 np.array([[0.25, 0.75]]), np.zeros((1, 2)), np.zeros((1, 2)), np.array([2], np.int64))
    return PIParams(fz_sys, np.array([[gains.gamma0, gains.gamma1, gains.sigma]])), ps


@pytest.mark.parametrize("path", ["compiled", "interpreted"])
@pytest.mark.parametrize("S", [0.4, -0.4])
def test_shared_scale_pi_step_by_hand_with_negative_S(path, S):
    """pi_eval + pi_advance (the chain's shared-scale law) against Remark 3 and one Euler step of eq. 42
    computed here by hand, rule by rule, for S of both signs (inactive rules have ψ = 0)."""
    ev, adv = (pi_eval, pi_advance) if path == "compiled" else (interpreted(pi_eval), interpreted(pi_advance))
    J0, psi, dt = np.array([1.0, -2.0, 0.5]), np.array([0.25, 0.0, 0.75]), 0.01
    pp, ps = _one_system(J0, G)
    c = 1.0 + 3.0 * 0.5 * abs(S)  # 1.6
    theta = (J0 + 3.0 * S * psi) / c
    out, norm = ev(0, S, pp, ps)
    assert ps.st[0, ST_C] == pytest.approx(1.6, rel=1e-15)
    assert out == pytest.approx(float(theta @ psi), rel=1e-14)
    assert norm == pytest.approx(math.sqrt(float(theta @ theta)), rel=1e-14)
    adv(0, dt, pp, ps)
    I1 = J0 + dt * 2.0 * (S * psi - 0.5 * abs(S) * theta)
    np.testing.assert_allclose(ps.st[0, ST_SCALE] * ps.J, I1, rtol=1e-14)
    assert ps.st[0, ST_Q] == pytest.approx(float(ps.J @ ps.J), rel=1e-12)  # the running ‖J‖²


# ---- the square wave's phase advances the wave (planted bug 2) ----------------------------------------

# T = 4 s, phase 0.25 period: the wave is +A while (t/T + 0.25) mod 1 < 0.5, i.e. on [0, 1) and [3, 5) s,
# and -A on [1, 3) s. With the phase subtracted it would be -A on [0, 1) s and +A on [1, 3) s.
SQUARE_POINTS = [(0.5, 1.0), (0.99, 1.0), (1.01, -1.0), (2.5, -1.0), (2.99, -1.0), (3.01, 1.0), (4.5, 1.0),
                 (5.5, -1.0)]


@pytest.mark.parametrize("fn", [square_wave, square_wave.py_func], ids=["compiled", "interpreted"])
def test_square_wave_phase_is_added_closed_form(fn):
    for t, sign in SQUARE_POINTS:
        assert fn(t, 2.0, 4.0, 0.25) == 2.0 * sign, t


def test_disturbance_stages_phase_is_added_closed_form():
    """The same closed form through Disturbance, the ``disturbance`` stage and ``disturbance_sum``."""
    dist = Disturbance("square", np.array([2.0, 1.0]), np.array([4.0, 4.0]), np.array([0.25, 0.0]))
    dp = DisturbanceParams(DISTURBANCE_KINDS.index("square"), np.array([2.0, 1.0]), np.array([4.0, 4.0]),
                           np.array([0.25, 0.0]))
    ds = make_disturbance({"type": "square", "amplitude": [2.0, 1.0], "period": [4.0, 4.0], "phase": [0.25, 0.0]},
                          2)
    for t, sign in SQUARE_POINTS:
        zero_phase = 1.0 if (t / 4.0) % 1.0 < 0.5 else -1.0
        want = [2.0 * sign, zero_phase]
        d1, d2 = np.empty(2), np.empty(2)
        disturbance(dp, t, d1)
        disturbance_sum(ds, t, d2)
        for got in (dist(t), d1, d2):
            np.testing.assert_array_equal(got, want, err_msg=f"t = {t}")


def test_sinusoid_disturbance_phase_closed_form():
    """``sinusoid``: A sin(2π t / T + φ), φ in radians; at t = 0 it is A sin φ."""
    ds = make_disturbance({"type": "sinusoid", "amplitude": [2.0, 1.0], "period": [4.0, 4.0],
                           "phase": [math.pi / 2, -math.pi / 6]}, 2)
    for t in (0.0, 0.3, 1.0, 2.7):
        out = np.empty(2)
        disturbance_sum(ds, t, out)
        np.testing.assert_allclose(out, [2.0 * math.cos(math.pi * t / 2), math.sin(math.pi * t / 2 - math.pi / 6)],
                                   rtol=1e-14, atol=1e-15)
    out = np.empty(2)
    disturbance_sum(ds, 0.0, out)
    np.testing.assert_allclose(out, [2.0, -0.5], rtol=1e-14)


# ---- RK4 holds u over the step (zero-order hold of the torque) -----------------------------------------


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


# ---- controller 1, eq. 39, by hand ---------------------------------------------------------------------


def test_controller1_torque_is_eq39_by_hand():
    """u_i = θ_iᵀψ_i(x) + k1i S_i + k0i Sign(S_i), θ_i from Remark 3, ψ_i from the basis of x (eq. 39)."""
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.controllers.fuzzy_terms import build_basis
    from fuzzy_mujoco.sim.experiment import Experiment

    cfg = load_config(overrides=["controller.type=direct"])
    exp = Experiment.from_config(cfg)
    ctrl, c = exp.controller, cfg["controller"]
    rng = np.random.default_rng(7)
    ctrl.integrals = [rng.uniform(-3.0, 3.0, I.shape) for I in ctrl.integrals]
    t, x = 0.7, np.array([0.3, -0.4, 0.1, 0.7])
    obs = exp.tracker.observe(t, x.copy())
    a = c["adaptation"]
    want = np.zeros(2)
    for i in range(2):
        psi = build_basis(c["fuzzy"]["inputs"][i], c["fuzzy"]["universes"]).psi(x)
        S = obs.S[i]
        theta = (ctrl.integrals[i] + a["gamma1"][i] * S * psi) / (1.0 + a["gamma1"][i] * a["sigma"][i] * abs(S))
        want[i] = theta @ psi + c["k1"][i] * S + c["k0"][i] * np.sign(S)
    assert np.all(obs.S != 0.0)
    np.testing.assert_allclose(ctrl.torque(obs), want, rtol=1e-13, atol=1e-13)
