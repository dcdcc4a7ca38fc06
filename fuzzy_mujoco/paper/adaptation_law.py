"""The adaptation PI law (eq. 42) in Remark 3's algebraic-loop-free form, on the active rules only.

The law defines θ_i implicitly: θ_i = ∫₀ᵗ [-σ_i γ0i |S_i| θ_i + γ0i S_i ψ_i] dτ - γ1i δ_i with
δ_i = σ_i |S_i| θ_i - S_i ψ_i. Solving for θ_i (Remark 3) gives

    θ_i = (I_i + γ1i S_i ψ_i) / c_i,   c_i = 1 + γ1i σ_i |S_i|,   İ_i = -σ_i γ0i |S_i| θ_i + γ0i S_i ψ_i,

so the adaptive state is the integral I_i alone. θ_i is an output of (I_i, S_i, ψ_i) at the start of a
step; I_i is advanced once per controller update by explicit Euler with the update's dt.

Active rules only
-----------------
With triangular sets at most two sets per input are non-zero, so ψ_i has at most 2^n non-zero entries
(:func:`fuzzy_mujoco.paper.fuzzy_basis.active_rules`). An inactive rule (ψ_j = 0) has θ_j = I_j/c and
İ_j = -σγ0|S| I_j/c, so one Euler step multiplies every inactive I_j by the same factor
f = 1 - dt·γ0σ|S|/c. Each system therefore stores I = s·J with one shared scalar s: a step multiplies s
by f and rewrites only the active entries of J, exactly. ‖θ‖² needs Σ over all rules, so Q = ‖J‖² is kept
up to date from the active entries' changes and recomputed exactly every :data:`RECOMPUTE_EVERY` updates
(and when it drops by 100x, and whenever s is folded back into J), then

    ‖θ‖² = (s/c)² (Q - Σ_active J_j²) + Σ_active θ_j²,

whose rounding error is a few ulps of ‖θ‖². The cost per step grows with 2^n, not with the rule count,
which is what makes a 16,807-rule base cost about as much as a 243-rule one.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass

import numpy as np

from fuzzy_mujoco.jit import helper, interpreted

# Per fuzzy system float state (rows of ``st``): s, Q, max Q since the last exact sum, and what
# pi_eval leaves for pi_advance (c, S, Σ_active J²).
ST_SCALE, ST_Q, ST_QMAX, ST_C, ST_S, ST_J2 = range(6)
ST_SIZE = 6

PIParams = namedtuple("PIParams", "fz_sys gains")
"""Constants of the p PI laws: ``fz_sys`` (p, 4) of :mod:`fuzzy_mujoco.paper.fuzzy_basis` (rule offsets
and counts), ``gains`` (p, 3) rows (γ0i, γ1i, σ_i)."""
PIState = namedtuple("PIState", "J st cnt_q idx val tha iaa cnt_a")
"""State of the p PI laws: ``J`` the scaled integrals of every rule, flat; ``st`` (p, ST_SIZE); ``cnt_q``
(p,) updates since the exact Q; and the step's scratch: ``idx``/``val`` (p, width) active rules and ψ,
``tha``/``iaa`` their θ and I, ``cnt_a`` (p,) how many."""

RECOMPUTE_EVERY = 1024
"""Updates between exact recomputations of Q = ‖J‖² (O(rules) each: negligible per step)."""
SCALE_LIMIT = 1e100
"""s is folded back into J (J ← s·J, s ← 1) when |s| leaves [1/SCALE_LIMIT, SCALE_LIMIT]."""


@helper
def theta_remark3(integral, gS, psi, c):
    """θ_i of Remark 3 (the PI law solved for θ_i): (I_i + γ1i S_i ψ_i) / c_i, with gS = γ1i S_i."""
    return (integral + gS * psi) / c


@helper
def integrand_eq42(theta, S, psi, gamma0, sgS):
    """İ_i, eq. 42: γ0i (S_i ψ_i - σ_i |S_i| θ_i), with sgS = σ_i |S_i| (the e-modification)."""
    return gamma0 * (S * psi - sgS * theta)


@helper
def exact_q(i, J, fz_sys):
    """Q = ‖J_i‖², summed afresh over system i's rules (``fz_sys`` of fuzzy_basis)."""
    off = fz_sys[i, 2]
    q = 0.0
    for r in range(off, off + fz_sys[i, 3]):
        q += J[r] * J[r]
    return q


@helper
def pi_eval(i, S, pp, ps):
    """θ_iᵀψ_i(z_i) and ‖θ_i‖ of the PI law (Remark 3), from the ``ps.cnt_a[i]`` active rules.

    I_i = s·J[rules of i]. Keeps for :func:`pi_advance`: θ and I of the active rules (``tha``, ``iaa``),
    c, S and Σ_active J² (``st``). Returns (θᵀψ, ‖θ‖).
    """
    J, st, idx, val, tha, iaa = ps.J, ps.st, ps.idx, ps.val, ps.tha, ps.iaa
    cnt = ps.cnt_a[i]
    g1, sg = pp.gains[i, 1], pp.gains[i, 2]
    c = 1.0 + g1 * sg * abs(S)
    gS = g1 * S
    s = st[i, ST_SCALE]
    off = pp.fz_sys[i, 2]
    out = 0.0
    th2 = 0.0
    j2 = 0.0
    for q in range(cnt):
        Jr = J[off + idx[i, q]]
        Ia = s * Jr
        th = theta_remark3(Ia, gS, val[i, q], c)
        iaa[i, q] = Ia
        tha[i, q] = th
        out += th * val[i, q]
        th2 += th * th
        j2 += Jr * Jr
    rest = st[i, ST_Q] - j2  # Σ of J² over the inactive rules
    if rest < 0.0:  # rounding of the running Q; the exact value is >= 0
        rest = 0.0
    sc = s / c
    st[i, ST_C] = c
    st[i, ST_S] = S
    st[i, ST_J2] = j2
    return out, math.sqrt(sc * sc * rest + th2)


@helper
def pi_start_whole(i, S, theta0, pp, ps):
    """I_i(0) for θ_i(0) = θ0 on every rule (``theta0_mode: whole``): Remark 3 solved for the integral,

        I_i = θ0·c_i − γ1i S_i ψ_i,   c_i = 1 + γ1i σ_i |S_i|,

    which is θ0·c_i on the inactive rules (ψ_j = 0). Uses the active rules of this step (``ps.idx``,
    ``ps.val``); rewrites all of system i's rules with s = 1 and the exact Q, so calling it twice with
    the same S and ψ gives the same state.
    """
    g1, sg = pp.gains[i, 1], pp.gains[i, 2]
    c = 1.0 + g1 * sg * abs(S)
    off = pp.fz_sys[i, 2]
    for r in range(off, off + pp.fz_sys[i, 3]):
        ps.J[r] = theta0 * c
    for q in range(ps.cnt_a[i]):
        ps.J[off + ps.idx[i, q]] = theta0 * c - g1 * S * ps.val[i, q]
    ps.st[i, ST_SCALE] = 1.0
    qv = exact_q(i, ps.J, pp.fz_sys)
    ps.st[i, ST_Q] = qv
    ps.st[i, ST_QMAX] = qv
    ps.cnt_q[i] = 0


@helper
def pi_advance(i, dt, pp, ps):
    """One explicit Euler step of the PI law for system i: s ← s·f for all rules, active entries exactly."""
    J, st, cnt_q, idx, val, tha, iaa = ps.J, ps.st, ps.cnt_q, ps.idx, ps.val, ps.tha, ps.iaa
    fz_sys = pp.fz_sys
    cnt = ps.cnt_a[i]
    g0, sg = pp.gains[i, 0], pp.gains[i, 2]
    S = st[i, ST_S]
    sgS = sg * abs(S)
    s_new = st[i, ST_SCALE] * (1.0 - dt * g0 * sgS / st[i, ST_C])
    off = fz_sys[i, 2]
    if abs(s_new) >= 1.0 / SCALE_LIMIT and abs(s_new) <= SCALE_LIMIT:
        inv = 1.0 / s_new
        j2 = 0.0
        for q in range(cnt):
            Jn = (iaa[i, q] + dt * integrand_eq42(tha[i, q], S, val[i, q], g0, sgS)) * inv
            J[off + idx[i, q]] = Jn
            j2 += Jn * Jn
        st[i, ST_SCALE] = s_new
        qv = st[i, ST_Q] + (j2 - st[i, ST_J2])
        cnt_q[i] += 1
        if cnt_q[i] < RECOMPUTE_EVERY and qv >= 0.01 * st[i, ST_QMAX]:
            st[i, ST_Q] = qv
            if qv > st[i, ST_QMAX]:
                st[i, ST_QMAX] = qv
            return
    else:
        # Fold s into J (inactive entries take their true value, 0 if f = 0), then write the active
        # entries unscaled.
        for q in range(cnt):
            iaa[i, q] = iaa[i, q] + dt * integrand_eq42(tha[i, q], S, val[i, q], g0, sgS)
        for r in range(off, off + fz_sys[i, 3]):
            J[r] *= s_new
        for q in range(cnt):
            J[off + idx[i, q]] = iaa[i, q]
        st[i, ST_SCALE] = 1.0
    qv = exact_q(i, J, fz_sys)
    st[i, ST_Q] = qv
    st[i, ST_QMAX] = qv
    cnt_q[i] = 0


# ---- the same law on whole vectors, for tests and analysis (the functions above, run interpreted) ----


@dataclass(frozen=True)
class PIGains:
    """Design constants of the PI law for one fuzzy system: γ0i, γ1i, σ_i > 0 (σ_i ≥ 0 allowed)."""

    gamma0: float
    gamma1: float
    sigma: float


def pi_theta(integral: np.ndarray, S: float, psi: np.ndarray, g: PIGains) -> np.ndarray:
    """θ_i of Remark 3 on whole vectors (:func:`theta_remark3`)."""
    c = 1.0 + g.gamma1 * g.sigma * abs(S)
    return interpreted(theta_remark3)(np.asarray(integral, float), g.gamma1 * S, np.asarray(psi, float), c)


def pi_integrand(theta: np.ndarray, S: float, psi: np.ndarray, g: PIGains) -> np.ndarray:
    """İ_i on whole vectors (:func:`integrand_eq42`)."""
    return interpreted(integrand_eq42)(np.asarray(theta, float), S, np.asarray(psi, float), g.gamma0, g.sigma * abs(S))


def pi_delta(theta: np.ndarray, S: float, psi: np.ndarray, g: PIGains) -> np.ndarray:
    """δ_i of the implicit form, the proportional term: σ_i |S_i| θ_i - S_i ψ_i."""
    return g.sigma * abs(S) * theta - S * psi
