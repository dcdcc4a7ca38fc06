"""The PI law: Remark 3's explicit form solves eq. 42's algebraic loop."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.paper.adaptation_law import (
    PIGains,
    pi_delta,
    pi_integrand,
    pi_theta,
)
from fuzzy_mujoco.paper.robust_terms import robust_function
from tests.support.pi import G


def test_remark3_solves_the_implicit_eq42():
    rng = np.random.default_rng(0)
    for _ in range(200):
        g = PIGains(*rng.uniform(0.1, 600, 2), rng.uniform(0, 0.5))
        I = rng.normal(size=7) * 10
        psi = rng.dirichlet(np.ones(7))
        S = rng.normal() * 3
        theta = pi_theta(I, S, psi, g)
        # eq. 42: θ = ∫(...) - γ1 δ(θ)
        np.testing.assert_allclose(theta, I - g.gamma1 * pi_delta(theta, S, psi, g), rtol=1e-12, atol=1e-12)


def test_integrand_closed_form_and_zero_at_zero_error():
    g = PIGains(500.0, 500.0, 0.005)
    theta, psi = np.array([1.0, -2.0]), np.array([0.25, 0.75])
    np.testing.assert_allclose(
        pi_integrand(theta, 0.3, psi, g), -0.005 * 500 * 0.3 * theta + 500 * 0.3 * psi
    )
    assert np.all(pi_integrand(theta, 0.0, psi, g) == 0)
    np.testing.assert_array_equal(pi_theta(np.array([3.0, 4.0]), 0.0, psi, g), [3.0, 4.0])


def test_robust_functions():
    sign = robust_function("sign")
    assert (sign(2.0), sign(-0.1), sign(0.0)) == (1, -1, 0)
    assert abs(robust_function("tanh", k=3)(0.2) - np.tanh(0.6)) < 1e-15
    assert robust_function("sat", k=2)(0.3) == 0.6 and robust_function("sat", k=2)(1.0) == 1.0
    assert abs(robust_function("arctan", k=5)(1e9) - 1.0) < 1e-8
    assert abs(robust_function("ratio", eps=0.1)(0.1) - 0.5) < 1e-15


def _start_whole_fixture():
    from fuzzy_mujoco.paper.adaptation_law import ST_SIZE, PIParams, PIState

    fz_sys = np.array([[0, 2, 0, 5], [2, 1, 5, 3]])  # system 0: rules 0-4; system 1: rules 5-7
    gains = np.array([[500.0, 300.0, 0.05], [1.0, 1.0, 1.0]])  # γ0, γ1, σ per system
    idx = np.zeros((2, 4), dtype=np.int64)
    val = np.zeros((2, 4))
    idx[0, :2], val[0, :2] = (1, 3), (0.25, 0.75)
    st = np.full((2, ST_SIZE), 9.0)
    state = PIState(np.full(8, 7.0), st, np.array([5, 5]), idx, val, np.zeros((2, 4)), np.zeros((2, 4)),
                    np.array([2, 0]))
    return PIParams(fz_sys, gains), state


def test_theta0_mode_whole_start_makes_theta_theta0_on_every_rule():
    """pi_start_whole (theta0_mode: whole): I = θ0·c − γ1·S·ψ, so Remark 3's θ = (I + γ1 S ψ)/c is θ0 on every
    rule of system i, active or not; the other system is untouched; the scale is 1 and Q is exact."""
    from fuzzy_mujoco.paper.adaptation_law import ST_Q, ST_QMAX, ST_SCALE, pi_start_whole

    S, theta0, g1, sigma = -0.3, 0.2, 300.0, 0.05
    c = 1.0 + g1 * sigma * abs(S)
    psi = np.array([0.0, 0.25, 0.0, 0.75, 0.0])
    for fn in (pi_start_whole, pi_start_whole.py_func):
        pp, ps = _start_whole_fixture()
        fn(0, S, theta0, pp, ps)
        I = ps.J[:5]
        np.testing.assert_allclose(I, theta0 * c - g1 * S * psi, rtol=1e-15)
        np.testing.assert_allclose((I + g1 * S * psi) / c, np.full(5, theta0), rtol=1e-14)
        np.testing.assert_array_equal(ps.J[5:], 7.0)  # system 1's rules are not system 0's
        assert ps.st[0, ST_SCALE] == 1.0 and ps.st[1, ST_SCALE] == 9.0
        assert ps.st[0, ST_Q] == ps.st[0, ST_QMAX] == sum(float(v) * float(v) for v in I)  # in exact_q's order
        assert ps.cnt_q[0] == 0 and ps.cnt_q[1] == 5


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
