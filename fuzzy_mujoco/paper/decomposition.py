"""Lemma 2 (Costa et al.): G = Gs·D·T for a real matrix with non-zero leading principal minors (eq. 57).

Construction (no pivoting, so that the leading minors are those of G itself):

    G = L·D0·U          L unit lower, U unit upper, D0 = diag(Δ_k / Δ_{k-1}), Δ_0 = 1
    D  = sign(D0)       the ratios of the signs of consecutive leading principal minors
    Gs = L·|D0|·Lᵀ      symmetric positive definite
    T  = D·L⁻ᵀ·D·U      unit upper triangular (a product of unit upper triangular factors)

Check: Gs·D·T = L|D0|Lᵀ · D · D L⁻ᵀ D U = L |D0| D U = L D0 U = G (D² = I).

The pivots of Gaussian elimination without pivoting are exactly Δ_k / Δ_{k-1}, which is why the
decomposition exists iff every leading minor is non-zero, and why D carries the sign information that the
second controller (eq. 63) assumes known and the third (eq. 67) estimates with a Nussbaum function.
"""

from __future__ import annotations

import math

import numpy as np

MINOR_RTOL = 1e-12  # |Δ_k| <= MINOR_RTOL·‖G‖₂^k counts as a zero leading minor
CLEAR_RTOL = 1e-6
"""|Δ_k| > CLEAR_RTOL·‖G‖_F^k: a leading minor so clear of zero that :func:`sign_pattern_D` is its sign
pattern whatever the rounding (:func:`clear_sign_pattern`)."""


def _as_square(G: np.ndarray, who: str) -> np.ndarray:
    G = np.asarray(G, dtype=float)
    if G.ndim != 2 or G.shape[0] != G.shape[1] or G.shape[0] == 0:
        raise ValueError(f"{who}: G has shape {G.shape}; expected a non-empty square (p, p) matrix")
    if not np.all(np.isfinite(G)):
        i, j = np.argwhere(~np.isfinite(G))[0]
        raise ValueError(f"{who}: G[{i}, {j}] = {G[i, j]!r} is not finite")
    return G


def leading_principal_minors(G: np.ndarray) -> np.ndarray:
    """Leading principal minors Δ_k = det G[:k, :k], k = 1..p.

    Parameters
    ----------
    G
        Real (p, p) matrix, finite.

    Returns
    -------
    np.ndarray
        Shape (p,), ``[Δ_1, ..., Δ_p]`` (each by a pivoted LU determinant).

    Raises
    ------
    ValueError
        If G is not a finite square matrix.
    """
    G = _as_square(G, "leading_principal_minors")
    # LAPACK may divide by a zero or subnormal pivot of a singular block; det is 0.0 then, no warning.
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return np.array([np.linalg.det(G[:k, :k]) for k in range(1, G.shape[0] + 1)])


def _check_minors(G: np.ndarray, who: str) -> None:
    """ValueError naming the first leading minor that is zero relative to ‖G‖₂^k."""
    norm = np.linalg.norm(G, 2)
    if norm == 0.0:
        raise ValueError(
            f"{who}: G is the zero matrix, so leading principal minor Δ_1 is zero; "
            "Lemma 2 (eq. 57) needs every leading principal minor non-zero"
        )
    # Scale first: Δ_k(G/‖G‖) = Δ_k(G)/‖G‖^k, and |Δ_k(G/‖G‖)| <= 1 by Hadamard; no overflow for large G.
    scaled = leading_principal_minors(G / norm)
    for k, delta in enumerate(scaled, start=1):
        if abs(delta) <= MINOR_RTOL:
            raise ValueError(
                f"{who}: leading principal minor Δ_{k} = det G[:{k}, :{k}] is zero "
                f"(|Δ_{k}|/‖G‖₂^{k} = {abs(delta):.3g} <= {MINOR_RTOL:g}); Lemma 2 (eq. 57) "
                "needs every leading principal minor non-zero"
            )


def _ldu(G: np.ndarray, who: str) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """G = L·diag(d0)·U by Gaussian elimination without pivoting (minors already checked)."""
    p = G.shape[0]
    A = G.copy()
    L = np.eye(p)
    for k in range(p - 1):
        L[k + 1 :, k] = A[k + 1 :, k] / A[k, k]
        A[k + 1 :, k:] -= np.outer(L[k + 1 :, k], A[k, k:])
    d0 = np.diag(A).copy()
    if np.any(d0 == 0.0):  # only reachable through rounding right at the tolerance
        k = int(np.flatnonzero(d0 == 0.0)[0]) + 1
        raise ValueError(f"{who}: pivot {k} (Δ_{k}/Δ_{k - 1}) is zero in floating point")
    U = np.triu(A) / d0[:, None]
    return L, d0, U


def gsdt_decomposition(G: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lemma 2, eq. 57: G = Gs·D·T.

    Parameters
    ----------
    G
        Real (p, p) matrix, finite, every leading principal minor non-zero; need not be symmetric.

    Returns
    -------
    Gs : np.ndarray
        (p, p) symmetric (exactly) positive-definite, L·|D0|·Lᵀ.
    D : np.ndarray
        (p, p) diagonal with entries ±1, D_kk = sign(Δ_k / Δ_{k-1}) (Δ_0 = 1).
    T : np.ndarray
        (p, p) unit upper triangular (exact zeros below and ones on the diagonal), D·L⁻ᵀ·D·U.

    Raises
    ------
    ValueError
        If G is not a finite square matrix, or a leading minor satisfies |Δ_k| <= 1e-12·‖G‖₂^k
        (the message names k).
    """
    G = _as_square(G, "gsdt_decomposition")
    _check_minors(G, "gsdt_decomposition")
    L, d0, U = _ldu(G, "gsdt_decomposition")
    d = np.sign(d0)
    Gs = (L * np.abs(d0)) @ L.T
    Gs = 0.5 * (Gs + Gs.T)
    # L⁻ᵀ·(D·U) by a triangular solve; the result is upper triangular up to rounding, so clean it.
    T = d[:, None] * np.linalg.solve(L.T, d[:, None] * U)
    T = np.triu(T)
    np.fill_diagonal(T, 1.0)
    return Gs, np.diag(d), T


def sign_pattern_D(G: np.ndarray) -> np.ndarray:
    """Diagonal of D in eq. 57: sign(Δ_k / Δ_{k-1}), k = 1..p, as floats ±1.0.

    Same checks and the same pivots as :func:`gsdt_decomposition`, so the two always agree.

    Raises
    ------
    ValueError
        As :func:`gsdt_decomposition`.
    """
    G = _as_square(G, "sign_pattern_D")
    _check_minors(G, "sign_pattern_D")
    return np.sign(_ldu(G, "sign_pattern_D")[1])


def sign_pattern_of(minor_signs: np.ndarray) -> np.ndarray:
    """D_kk = sign(Δ_k / Δ_(k-1)) = sign(Δ_k)·sign(Δ_(k-1)), Δ_0 = 1 (eq. 57), from the signs of the
    leading minors (..., p): 0 where a minor is zero."""
    s = np.array(minor_signs, dtype=float)
    s[..., 1:] *= s[..., :-1].copy()
    return s


def clear_sign_pattern(G: np.ndarray) -> np.ndarray | None:
    """:func:`sign_pattern_D` of a (p, p) G, p <= 2, without its checks and elimination, when they cannot
    decide otherwise; None when they might (then call :func:`sign_pattern_D`).

    When |Δ_1| = |g11| and |Δ_2| = |g11 g22 - g12 g21| exceed :data:`CLEAR_RTOL`·‖G‖_F^k (‖G‖₂ <= ‖G‖_F),
    every scaled minor is far above :data:`MINOR_RTOL`, and the pivots of the unpivoted elimination (g11,
    then g22 - (g21/g11)·g12, rounded at most ~1e-9·‖G‖_F from Δ_2/Δ_1, itself >= 1e-6·‖G‖_F) have the
    signs of Δ_1 and Δ_2/Δ_1, as have these closed forms: D is :func:`sign_pattern_of` their signs, exactly.
    """
    G = np.asarray(G, dtype=float)
    if G.ndim != 2 or G.shape[0] != G.shape[1] or G.shape[0] not in (1, 2):
        return None
    g = G.ravel().tolist()
    if not all(math.isfinite(v) for v in g):
        return None
    norm = math.sqrt(sum(v * v for v in g))
    minors = [g[0]] if len(g) == 1 else [g[0], g[0] * g[3] - g[1] * g[2]]
    if not 1e-150 < norm < 1e150 or any(abs(m) <= CLEAR_RTOL * norm ** (k + 1) for k, m in enumerate(minors)):
        return None
    return sign_pattern_of(np.sign(minors))
