"""The PI law: Remark 3's explicit form solves eq. 42's algebraic loop."""

from __future__ import annotations

import numpy as np

from fuzzy_mujoco.paper.adaptation_law import PIGains, pi_delta, pi_integrand, pi_theta
from fuzzy_mujoco.paper.robust_terms import robust_function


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
