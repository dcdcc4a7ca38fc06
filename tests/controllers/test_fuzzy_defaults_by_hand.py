"""Controllers 1-3's shared pieces and documented defaults checked by hand on short runs (fm.run, interpreted).

- Controller 1 (eq. 39) at t = 0 with ``theta0_mode: whole``: θ_i(0) = θ0 on every rule, so
  ‖θ_i(0)‖ = |θ0|·√(rules) and, the fuzzy basis being a partition of unity (eq. 23), θ_iᵀψ_i = θ0; hence
  u_i(0) = θ0 + k1 S_i + k0 ρ(S_i) with ρ the robust term of Remark 9(a) at its documented default
  (arctan: (2/π)·arctan(10 S), ratio: S / (0.01 + |S|)).
- Remark 9(b): k̇0i = γ2i |S_i|, one explicit Euler step per update (k0 logged before each update).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import fuzzy_mujoco as fm

SHORT = {"sim.duration": 0.02, "sim.engine": "interpreted"}
S0 = 0.5  # S(0) = ė(0) + λ e(0) of Example 1: e(0) = 0 − 0.25, ė(0) = cos 0 − 0 = 1, λ = 2


def _whole_start(robust: str, theta0: float = 0.3):
    return fm.run(
        None,
        {
            **SHORT,
            "controller.type": "direct",
            "controller.robust.type": robust,
            "controller.adaptation.theta0_mode": "whole",
            "controller.adaptation.theta0": theta0,
        },
    )


@pytest.mark.parametrize(
    "robust, rho",
    [
        ("arctan", lambda S: (2.0 / math.pi) * math.atan(10.0 * S)),  # default k = 10
        ("ratio", lambda S: S / (0.01 + abs(S))),  # default ε = 0.01
        ("sign", lambda S: math.copysign(1.0, S)),
    ],
)
def test_controller1_at_t0_with_a_whole_theta0_is_eq39_with_the_default_robust_term(robust, rho):
    theta0, k1, k0 = 0.3, 0.2, 0.2
    s = _whole_start(robust, theta0).series
    assert s["S"][0].tolist() == [S0, S0]
    rules = 3**4  # 3 sets on each of q1, q̇1, q2, q̇2 (Section 5.1)
    np.testing.assert_allclose(s["theta_norm"][0], [theta0 * math.sqrt(rules)] * 2, rtol=1e-12)
    np.testing.assert_allclose(s["u"][0], [theta0 + k1 * S0 + k0 * rho(S0)] * 2, rtol=1e-12)


def test_a_whole_theta0_of_zero_leaves_theta_zero_at_t0():
    s = _whole_start("sign", 0.0).series
    assert s["theta_norm"][0].tolist() == [0.0, 0.0]
    np.testing.assert_allclose(s["u"][0], [0.2 * S0 + 0.2] * 2, rtol=1e-12)


def test_remark9b_k0_advances_by_gamma2_abs_S_once_per_update():
    gamma2 = [3.0, 0.5]
    # q̇1(0) = 2 rad/s: S1(0) = (1 − 2) + 2·(−0.25) = −1.5 < 0 < S2(0) = 0.5, so |S| and S differ
    r = fm.run(
        None,
        {
            **SHORT,
            "controller.k0_adaptive.enabled": True,
            "controller.k0_adaptive.gamma2": gamma2,
            "plant.x0": [0.25, 2.0, 0.25, 0.0],
        },
    )
    s, h = r.series, r.config["sim"]["timestep"]
    assert s["k0"][0].tolist() == [0.2, 0.2]  # k0(0) = k0i
    np.testing.assert_allclose(
        np.diff(s["k0"], axis=0), h * np.asarray(gamma2) * np.abs(s["S"][:-1]), rtol=1e-12, atol=1e-15
    )
    assert s["S"][0].tolist() == [-1.5, 0.5] and np.all(s["S"][:, 0] < -1.0)  # |S| ≠ S on joint 1


def test_without_remark9b_k0_is_not_logged():
    assert "k0" not in fm.run(None, SHORT).series
