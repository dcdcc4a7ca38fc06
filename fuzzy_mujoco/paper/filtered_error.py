"""The filtered tracking error S (eq. 5-12) and the signal v (eq. 27) for any relative degree.

For output i with relative degree r_i, E_i = [e_i, ė_i, ..., e_i^(r_i - 1)] (eq. 8) and
S_i = C_iᵀ E_i with C_i the binomial coefficients of (d/dt + λ_i)^(r_i - 1) (eq. 6, 9).
Ṡ_i = C_riᵀ E_i + e_i^(r_i) (eq. 13), so v_i = C_riᵀ E_i + y_di^(r_i) (eq. 27).
:func:`track` is the chain's per-step tracker; the coefficient functions build its constants.
"""

from __future__ import annotations

from collections import namedtuple
from math import comb

import numpy as np

from fuzzy_mujoco.jit import helper

TrackerParams = namedtuple("TrackerParams", "deg xoff C Cr nx p")
"""Constants of :func:`track`: relative degrees (p,), index of y_i in x (p,), C and C_r zero-padded to
(p, r_max), the state size and p."""


def filter_coefficients(lam: float, r: int) -> np.ndarray:
    """C_i of eq. 9: coefficient of e^(j) in S_i is binom(r-1, j) λ^(r-1-j), j = 0..r-1.

    Eq. 6 prints the middle terms as (r-1)λ^(r-2)…; for r ≤ 3 that equals the binomial
    expansion of (d/dt + λ)^(r-1) that eq. 5 defines, and for larger r the binomial form is
    the one whose roots are all at -λ (the property the paper relies on).
    """
    if r < 1:
        raise ValueError(f"relative degree must be >= 1, got {r}")
    return np.array([comb(r - 1, j) * lam ** (r - 1 - j) for j in range(r)], dtype=float)


def derivative_coefficients(lam: float, r: int) -> np.ndarray:
    """C_ri of eq. 14: Ṡ_i = C_riᵀ E_i + e_i^(r_i), i.e. C_i shifted by one derivative."""
    c = filter_coefficients(lam, r)
    return np.concatenate(([0.0], c[:-1]))


def tracker_params(lam: np.ndarray, degrees: tuple[int, ...], nx: int) -> TrackerParams:
    """The constants of :func:`track` for λ (p,) and the relative degrees."""
    p, rmax = len(degrees), max(degrees)
    C, Cr = np.zeros((p, rmax)), np.zeros((p, rmax))
    for i, r in enumerate(degrees):
        C[i, :r] = filter_coefficients(float(lam[i]), r)
        Cr[i, :r] = derivative_coefficients(float(lam[i]), r)
    xoff = np.cumsum((0,) + tuple(degrees))[:-1].astype(np.int64)
    return TrackerParams(np.array(degrees, np.int64), xoff, C, Cr, int(nx), int(p))


@helper
def track(tp, x, yd, sig):
    """e = y_d - y (eq. 3), ė, S_i = C_iᵀE_i (eq. 7) and v_i = C_riᵀE_i + y_di^(r_i) (eq. 27).

    ``yd`` (r_max + 1, p) holds y_d and its derivatives; writes e, ė, S, v, y_d, ẏ_d and ÿ_d into ``sig``
    after the nx entries of x (the layout of :class:`fuzzy_mujoco.controllers.controller.PlantInfo`); ė is
    0 for an output of relative degree 1, and ÿ_d is 0 when every output has relative degree 1.
    """
    nx, p = tp.nx, tp.p
    for j in range(nx):
        sig[j] = x[j]
    for i in range(p):
        r = tp.deg[i]
        o = tp.xoff[i]
        s = 0.0
        v = 0.0
        for j in range(r):
            Ej = yd[j, i] - x[o + j]
            s += tp.C[i, j] * Ej
            v += tp.Cr[i, j] * Ej
        sig[nx + i] = yd[0, i] - x[o]
        sig[nx + p + i] = (yd[1, i] - x[o + 1]) if r > 1 else 0.0
        sig[nx + 2 * p + i] = s
        sig[nx + 3 * p + i] = v + yd[r, i]
        sig[nx + 4 * p + i] = yd[0, i]
        # after the controller's u slots (nx + 5p): ẏ_d and ÿ_d, for controllers that use them
        sig[nx + 6 * p + i] = yd[1, i]
        sig[nx + 7 * p + i] = yd[2, i] if yd.shape[0] > 2 else 0.0
