"""A one-system PI state for the tests (not a test module)."""

from __future__ import annotations

import numpy as np

from fuzzy_mujoco.paper.adaptation_law import ST_Q, ST_QMAX, ST_SCALE, ST_SIZE, PIGains, PIParams, PIState

G = PIGains(gamma0=2.0, gamma1=3.0, sigma=0.5)
"""The gains of the hand-written PI tests: γ0 = 2, γ1 = 3, σ = 0.5."""


def one_system(J0=(1.0, -2.0, 0.5), gains=(2.0, 3.0, 0.5)):
    """PI state of one fuzzy system with len(J0) rules, rules 0 and 2 active with ψ = (0.25, 0.75)."""
    n = len(J0)
    fz_sys = np.array([[0, 0, 0, n]], np.int64)  # columns 2 and 3: offset and count of the rules
    st = np.zeros((1, ST_SIZE))
    st[0, ST_SCALE] = 1.0
    J = np.array(J0, float)
    st[0, ST_Q] = st[0, ST_QMAX] = float(J @ J)
    ps = PIState(J, st, np.zeros(1, np.int64), np.array([[0, 2]], np.int64), np.array([[0.25, 0.75]]),
                 np.zeros((1, 2)), np.zeros((1, 2)), np.array([2], np.int64))
    return PIParams(fz_sys, np.array([list(gains)])), ps
