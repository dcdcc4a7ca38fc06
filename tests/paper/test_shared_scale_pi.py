"""The chain's shared-scale PI law (paper/adaptation_law.py: pi_eval, pi_advance) against Remark 3 and eq. 42 by hand."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.adaptation_law import (
    ST_C,
    ST_Q,
    ST_QMAX,
    ST_SCALE,
    ST_SIZE,
    PIParams,
    PIState,
    pi_advance,
    pi_eval,
)
from tests.support.pi import G


def _one_system(J0, gains):
    """PI state of one fuzzy system with len(J0) rules, rules 0 and 2 active with ψ = (0.25, 0.75)."""
    n = len(J0)
    fz_sys = np.array([[0, 0, 0, n]], np.int64)  # columns 2 and 3: offset and count of the rules
    st = np.zeros((1, ST_SIZE))
    st[0, ST_SCALE] = 1.0
    st[0, ST_Q] = st[0, ST_QMAX] = float(np.dot(J0, J0))
    ps = PIState(
        np.array(J0, float),
        st,
        np.zeros(1, np.int64),
        np.array([[0, 2]], np.int64),
        np.array([[0.25, 0.75]]),
        np.zeros((1, 2)),
        np.zeros((1, 2)),
        np.array([2], np.int64),
    )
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


def test_running_q_is_recomputed_exactly_every_RECOMPUTE_EVERY_updates():
    """cnt_q counts updates since the exact ‖J‖²; the RECOMPUTE_EVERY-th update resets it to 0."""
    from fuzzy_mujoco.paper.adaptation_law import RECOMPUTE_EVERY, pi_advance, pi_eval
    from tests.support.pi import one_system

    pp, ps = one_system()
    for k in range(1, RECOMPUTE_EVERY + 1):
        pi_eval(0, 0.01, pp, ps)
        pi_advance(0, 1e-6, pp, ps)
        assert ps.cnt_q[0] == (k % RECOMPUTE_EVERY), k  # mutants: += 1 → -= 1, < → <=
