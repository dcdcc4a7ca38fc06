"""The sign structure of the plant's true G(x) along a run: what controllers 2 and 3 assume about it.

Controller 2 (eq. 63) needs D of Lemma 2 (eq. 57) known and constant (Assumption 2(a): the leading
principal minors of G never vanish and keep their signs); controller 3 (eq. 67) needs D = I or D = -I
(Assumption 3(a), Remark 7). :func:`gain_sign_report` checks both on recorded states, using the true
G of the plant (``Plant.gain_matrix``), which the controllers never see.
"""

from __future__ import annotations

import math
from bisect import bisect_left
from functools import lru_cache
from typing import Any, Callable

import numpy as np

from fuzzy_mujoco.paper.decomposition import clear_sign_pattern, sign_pattern_D, sign_pattern_of

DET_CLEAR = 1e-8
"""A 2×2 minor ad - bc with |ad - bc| > DET_CLEAR·(|ad| + |bc|) has the sign of LAPACK's determinant:
both are within ~4e-16·(|ad| + |bc|) of the exact value (:func:`minor_figures`)."""
TINY = 1e-290  # below this, products may be subnormal and the bound above does not hold
NEAR_MIN = 1e-5  # closed forms within this (relative) of the least are taken again by LAPACK
WELL_POSED = 0.01  # det M > WELL_POSED·m11·m22: M^-1 and its minors to ~1e-13 (inverse_minors)

Inverse = Callable[[np.ndarray], tuple[np.ndarray, float, Callable[[np.ndarray], np.ndarray]]]
"""A plant's ``gain_inverse``: xs → (M, c, gains), G = c·M⁻¹ row by row, ``gains(M[rows])`` = its G rows."""


def sample_rows(n: int, max_samples: int) -> np.ndarray:
    """Indices of at most ``max_samples`` evenly spaced rows of n, always the first and the last.

    Raises
    ------
    ValueError
        If n < 1 or max_samples < 1.
    """
    if n < 1:
        raise ValueError(f"no recorded states (n = {n}); run at least one step")
    if isinstance(max_samples, bool) or not isinstance(max_samples, (int, np.integer)) or max_samples < 1:
        raise ValueError(f"max_samples = {max_samples!r}; expected an integer >= 1")
    return _sample_rows(int(n), int(max_samples)).copy()


@lru_cache(maxsize=64)
def _sample_rows(n: int, max_samples: int) -> np.ndarray:
    """:func:`sample_rows` of checked ints, kept per (n, max_samples), read-only (a sweep's runs share it)."""
    if max_samples == 1:
        rows = np.zeros(1, dtype=int)
    else:
        rows = np.unique(np.round(np.linspace(0, n - 1, min(n, max_samples))).astype(int))
    rows.flags.writeable = False
    return rows


@lru_cache(maxsize=64)
def _row_tuple(n: int, max_samples: int) -> tuple[int, ...]:
    return tuple(_sample_rows(n, max_samples).tolist())


def definiteness(D_rows: np.ndarray) -> str:
    """Section 4.2's three cases from the sign patterns D of every sample, shape (n_samples, p).

    ``"positive"`` if D = I at every sample, ``"negative"`` if D = -I at every sample,
    ``"indefinite"`` otherwise (mixed signs, a sign change along the run, or a zero minor).
    For a non-symmetric G (the academic plant) this is the sign pattern of Lemma 2, which is what
    Assumption 3(a) uses (g = d_ii in eq. 71), not definiteness of the quadratic form xᵀGx.
    """
    if np.all(D_rows == 1.0):
        return "positive"
    if np.all(D_rows == -1.0):
        return "negative"
    return "indefinite"


def gain_sign_report(
    gain_matrix: Callable[[np.ndarray], np.ndarray], xs: np.ndarray, max_samples: int = 500
) -> dict[str, Any]:
    """Leading-minor signs of the true G(x) at up to ``max_samples`` evenly spaced recorded states.

    Parameters
    ----------
    gain_matrix
        ``x -> G(x)``, (r,) → (p, p), the plant's true control gain (e.g. ``Plant.gain_matrix``).
    xs
        (n, r) recorded states, one row per physics step (``RunResult.series["x"]``).
    max_samples
        At most this many rows are evaluated, evenly spaced, the first and last included.

    Returns
    -------
    dict
        ``true_D``: diagonal of D of eq. 57 at the first row (list of ±1.0; None if a leading minor is
        zero there); ``D_constant``: Assumption 2(a) along the run — every leading minor keeps the sign
        it has at the first row and none is zero; ``min_abs_leading_minor``: the smallest |Δ_k| over
        samples and k (float); ``definite``: ``"positive"`` | ``"negative"`` | ``"indefinite"``
        (:func:`definiteness`); ``n_samples``: rows evaluated.

    Raises
    ------
    ValueError
        If xs is not a non-empty 2-D array, or G at a sample is not a finite square matrix.
    """
    xs = np.asarray(xs, dtype=float)
    if xs.ndim != 2:
        raise ValueError(f"xs has shape {xs.shape}; expected (n_steps, r) recorded states")
    rows = sample_rows(xs.shape[0], max_samples)
    return report_from_samples(gain_matrix, xs[rows])


def leading_minors_batch(G: np.ndarray) -> np.ndarray:
    """Δ_k = det G[:k, :k], k = 1..p, of a stack of matrices: (n, p, p) → (n, p) (pivoted LU, as
    :func:`fuzzy_mujoco.paper.decomposition.leading_principal_minors` for one matrix)."""
    return _minors(_checked_stack(G))


def _minors(G: np.ndarray) -> np.ndarray:
    out = np.empty(G.shape[:2])
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        for k in range(1, G.shape[1] + 1):
            out[:, k - 1] = np.linalg.det(G[:, :k, :k])
    return out


def _checked_stack(G: np.ndarray) -> np.ndarray:
    G = np.asarray(G, dtype=float)
    if G.ndim != 3 or G.shape[1] != G.shape[2] or G.shape[1] == 0:
        raise ValueError(f"G has shape {G.shape}; expected a stack of square (n, p, p) matrices")
    # a finite sum has no inf or NaN in it (they propagate); a finite G may still overflow the sum
    with np.errstate(over="ignore", invalid="ignore"):
        total = float(G.sum())
    if not math.isfinite(total) and not np.all(np.isfinite(G)):
        raise ValueError("G is not finite at a sampled state")
    return G


def minor_figures(G: np.ndarray) -> tuple[np.ndarray, float]:
    """``np.sign(leading_minors_batch(G))`` and the least |Δ_k| of it over rows and k, the very same
    values, with fewer LAPACK calls for p <= 2.

    For p <= 2 the minors are first taken in closed form (g11 and g11 g22 - g12 g21): where that is
    clear of zero (:data:`DET_CLEAR`, :data:`TINY`) its sign is LAPACK's. The rows where it is not, and
    the rows whose closed form is within :data:`NEAR_MIN` of the least (LAPACK's determinant, sign·exp of
    its log, is within ~1e-7 relative of the closed form there), go through :func:`leading_minors_batch`,
    which gives their signs and the least value. (n, p, p) → ((n, p), float).
    """
    G = _checked_stack(G)
    n, p = G.shape[:2]
    if p > 2 or n == 0:
        minors = _minors(G)
        return np.sign(minors), float(np.min(np.abs(minors)))
    a = G[:, 0, 0]
    if p == 1:
        least = np.abs(a)
        ok = least > TINY
        signs = np.sign(G[:, :, 0])
    else:
        with np.errstate(over="ignore", invalid="ignore", under="ignore"):
            ad, bc = a * G[:, 1, 1], G[:, 0, 1] * G[:, 1, 0]
            det = ad - bc
            abs_det = np.abs(det)
            least = np.minimum(np.abs(a), abs_det)  # |ad - bc| <= |ad| + |bc|: above TINY, so is that sum
            ok = (least > TINY) & (abs_det > DET_CLEAR * (np.abs(ad) + np.abs(bc)))
        signs = np.empty((n, 2))
        np.sign(a, out=signs[:, 0])
        np.sign(det, out=signs[:, 1])
    floor = least[ok].min() if ok.any() else np.inf
    again = np.flatnonzero(~ok | (least <= floor * (1.0 + NEAR_MIN)))
    exact = _minors(G[again])
    signs[again] = np.sign(exact)
    return signs, float(np.min(np.abs(exact)))


def inverse_minors(M: np.ndarray, c: float) -> tuple[np.ndarray, np.ndarray]:
    """The leading minors of G = c·M⁻¹ in closed form from a stack of 2×2 M, (n, 2), c·m22/det M and
    c²/det M, and the rows where they have the signs of LAPACK's determinants of G as computed (inverse
    and all) and lie within ~1e-12 of them: M symmetric with 1e-100 < m11, m22 < 1e100 and det M >
    :data:`WELL_POSED`·m11·m22 (so m12² < 0.99·m11·m22: every step is well posed, no cancellation
    beyond 100x). Rows outside that are for LAPACK to take."""
    m11, m12, m21, m22 = M[:, 0, 0], M[:, 0, 1], M[:, 1, 0], M[:, 1, 1]
    with np.errstate(all="ignore"):
        d = m11 * m22 - m12 * m21
        est = np.empty((len(M), 2))
        np.divide(c * m22, d, out=est[:, 0])
        np.divide(c * c, d, out=est[:, 1])
        ok = (m12 == m21) & (m11 > 1e-100) & (m22 > 1e-100) & (m11 < 1e100) & (m22 < 1e100)
        ok &= d > WELL_POSED * (m11 * m22)
    return est, ok & (c != 0.0)


def _inverse_figures(xs: np.ndarray, inverse: Inverse) -> tuple[np.ndarray, float, np.ndarray]:
    """:func:`minor_figures` of G = c·M⁻¹ at xs, and G at the first row: G itself only at the rows
    :func:`inverse_minors` leaves to LAPACK, those near the least, and the first."""
    M, c, gains = inverse(xs)
    if M.ndim != 3 or M.shape[1:] != (2, 2):
        G = _checked_stack(gains(M))
        signs, least = minor_figures(G)
        return signs, least, G[0]
    est, ok = inverse_minors(M, c)
    near = np.minimum(np.abs(est[:, 0]), np.abs(est[:, 1]))
    floor = near[ok].min() if ok.any() else np.inf
    pick = ~ok | (near <= floor * (1.0 + NEAR_MIN))
    pick[0] = True
    again = np.flatnonzero(pick)
    G = _checked_stack(gains(M[again]))
    exact = _minors(G)
    signs = np.sign(est)
    signs[again] = np.sign(exact)
    return signs, float(np.min(np.abs(exact))), G[0]


def gains_at(
    gain_matrix: Callable[[np.ndarray], np.ndarray],
    xs: np.ndarray,
    batch: Callable[[np.ndarray], np.ndarray] | None = None,
) -> np.ndarray:
    """G(x) at each row of xs, (n, p, p): by ``batch`` (a plant's ``gain_matrices``) when given."""
    if batch is not None:
        return np.asarray(batch(xs), dtype=float)
    return np.array([gain_matrix(x) for x in xs], dtype=float)


def report_from_samples(
    gain_matrix: Callable[[np.ndarray], np.ndarray],
    xs: np.ndarray,
    batch: Callable[[np.ndarray], np.ndarray] | None = None,
    inverse: Inverse | None = None,
) -> dict[str, Any]:
    """:func:`gain_sign_report` of already sampled states xs (n_samples, r), the first row first; G by
    ``batch`` (a plant's ``gain_matrices``), or at a few rows only by ``inverse`` (its ``gain_inverse``)."""
    if inverse is not None and len(xs):
        signs, least, G0 = _inverse_figures(xs, inverse)
    else:
        G = gains_at(gain_matrix, xs, batch)
        signs, least = minor_figures(G)
        G0 = G[0]
    D_constant = bool(np.all(signs == signs[0]) and np.all(signs[0] != 0.0))
    # D of eq. 57 at every sample; when the signs are constant every row's D is the first row's, and a
    # sign change (or a zero) leaves neither D = I nor D = -I everywhere: "indefinite"
    definite = definiteness(sign_pattern_of(signs[:1])) if D_constant else "indefinite"
    return {
        "true_D": first_row_D(gain_matrix, xs[0], G0),
        "D_constant": D_constant,
        "min_abs_leading_minor": least,
        "definite": definite,
        "n_samples": len(xs),
    }


def first_row_D(gain_matrix: Callable[[np.ndarray], np.ndarray], x0: np.ndarray, G0: np.ndarray) -> list[float] | None:
    """``sign_pattern_D(gain_matrix(x0))`` as floats, None where a leading minor is zero there (Lemma 2
    does not apply). ``G0`` is G(x0) as sampled (the batch's row, equal to ``gain_matrix(x0)`` to ~1e-13):
    when its minors are clear of zero (:func:`clear_sign_pattern`) that decides, with no more G(x)."""
    D = clear_sign_pattern(G0)
    if D is None:
        try:
            D = sign_pattern_D(gain_matrix(x0))
        except ValueError:
            return None
    return [float(d) for d in D]


class SignSampler:
    """The states :func:`gain_sign_report` samples, taken chunk by chunk as a run goes (bounded memory).

    The rows are those of ``sample_rows(n_planned, max_samples)``, so a completed run gets the very
    report of its whole recorded series. A run that stops early keeps the planned rows it reached and
    its last row.
    """

    def __init__(self, n_planned: int, n_state: int, max_samples: int = 500):
        self.rows = sample_rows(max(1, int(n_planned)), max_samples)
        self._sorted = _row_tuple(max(1, int(n_planned)), int(max_samples))  # the same rows, for bisect
        self.xs = np.empty((len(self.rows), n_state))
        self.taken = 0
        self.last: np.ndarray | None = None
        self.last_row = -1

    def update(self, x: np.ndarray, lo: int) -> None:
        """Take the sampled rows among rows lo.. of the chunk of states ``x`` (n, r)."""
        n = len(x)
        if n == 0:
            return
        a, b = bisect_left(self._sorted, lo), bisect_left(self._sorted, lo + n)
        if b > a:
            self.xs[a:b] = x[self.rows[a:b] - lo]
            self.taken = int(b)
        self.last = np.array(x[-1], dtype=float)
        self.last_row = lo + n - 1

    def samples(self) -> np.ndarray:
        """The sampled states so far, (n_samples, r), with the last row reached when it was not planned."""
        xs = self.xs[: self.taken]
        if self.last is not None and (self.taken == 0 or self.rows[self.taken - 1] != self.last_row):
            xs = np.vstack([xs, self.last[None, :]])
        return xs
