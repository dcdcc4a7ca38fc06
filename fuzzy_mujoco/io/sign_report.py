"""The sign structure of the plant's true G(x) along a run: what controllers 2 and 3 assume about it.

Controller 2 (eq. 63) needs D of Lemma 2 (eq. 57) known and constant (Assumption 2(a): the leading
principal minors of G never vanish and keep their signs); controller 3 (eq. 67) needs D = I or D = -I
(Assumption 3(a), Remark 7). :func:`gain_sign_report` checks both on recorded states, using the true
G of the plant (``Plant.gain_matrix``), which the controllers never see.
"""

from __future__ import annotations

from typing import Any, Callable

import numpy as np

from fuzzy_mujoco.paper.decomposition import sign_pattern_D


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
    if max_samples == 1:
        return np.zeros(1, dtype=int)
    return np.unique(np.round(np.linspace(0, n - 1, min(n, int(max_samples)))).astype(int))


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
    G = np.asarray(G, dtype=float)
    if G.ndim != 3 or G.shape[1] != G.shape[2] or G.shape[1] == 0:
        raise ValueError(f"G has shape {G.shape}; expected a stack of square (n, p, p) matrices")
    if not np.all(np.isfinite(G)):
        raise ValueError("G is not finite at a sampled state")
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        return np.stack([np.linalg.det(G[:, :k, :k]) for k in range(1, G.shape[1] + 1)], axis=1)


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
) -> dict[str, Any]:
    """:func:`gain_sign_report` of already sampled states xs (n_samples, r), the first row first."""
    minors = leading_minors_batch(gains_at(gain_matrix, xs, batch))
    signs = np.sign(minors)
    # D_kk = sign(Δ_k / Δ_(k-1)) = sign(Δ_k)·sign(Δ_(k-1)), Δ_0 = 1 (eq. 57); 0 where a minor is zero.
    D_rows = signs * np.concatenate([np.ones((len(xs), 1)), signs[:, :-1]], axis=1)
    try:
        true_D = [float(d) for d in sign_pattern_D(gain_matrix(xs[0]))]
    except ValueError:  # a zero leading minor at the first row: Lemma 2 does not apply there
        true_D = None
    D_constant = bool(np.all(signs != 0.0) and np.all(signs == signs[0]))
    return {
        "true_D": true_D,
        "D_constant": D_constant,
        "min_abs_leading_minor": float(np.min(np.abs(minors))),
        "definite": definiteness(D_rows),
        "n_samples": len(xs),
    }


class SignSampler:
    """The states :func:`gain_sign_report` samples, taken chunk by chunk as a run goes (bounded memory).

    The rows are those of ``sample_rows(n_planned, max_samples)``, so a completed run gets the very
    report of its whole recorded series. A run that stops early keeps the planned rows it reached and
    its last row.
    """

    def __init__(self, n_planned: int, n_state: int, max_samples: int = 500):
        self.rows = sample_rows(max(1, int(n_planned)), max_samples)
        self.xs = np.empty((len(self.rows), n_state))
        self.taken = 0
        self.last: np.ndarray | None = None
        self.last_row = -1

    def update(self, x: np.ndarray, lo: int) -> None:
        """Take the sampled rows among rows lo.. of the chunk of states ``x`` (n, r)."""
        n = len(x)
        if n == 0:
            return
        a, b = np.searchsorted(self.rows, [lo, lo + n])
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
