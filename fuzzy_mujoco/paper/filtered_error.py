"""The filtered tracking error S (eq. 5-12) and the signal v (eq. 27) for any relative degree.

For output i with relative degree r_i, E_i = [e_i, ė_i, ..., e_i^(r_i - 1)] (eq. 8) and
S_i = C_iᵀ E_i with C_i the binomial coefficients of (d/dt + λ_i)^(r_i - 1) (eq. 6, 9).
Ṡ_i = C_riᵀ E_i + e_i^(r_i) (eq. 13), so v_i = C_riᵀ E_i + y_di^(r_i) (eq. 27).
"""

from __future__ import annotations

from math import comb

import numpy as np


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


def filtered_error(E: np.ndarray, c: np.ndarray) -> float:
    """S_i = C_iᵀ E_i (eq. 7)."""
    return float(c @ E)


def v_signal(E: np.ndarray, cr: np.ndarray, yd_r: float) -> float:
    """v_i = C_riᵀ E_i + y_di^(r_i) (eq. 27)."""
    return float(cr @ E) + yd_r


def split_state(x: np.ndarray, degrees: tuple[int, ...]) -> list[np.ndarray]:
    """Split x = [y_1, ẏ_1, ..., y_1^(r_1-1), ..., y_p^(r_p-1)] into per-output blocks (eq. 1)."""
    out, k = [], 0
    for r in degrees:
        out.append(x[k : k + r])
        k += r
    return out
