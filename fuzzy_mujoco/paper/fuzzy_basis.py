"""The fuzzy logic system of Section 3: rules (21), output θᵀψ (22) and fuzzy basis functions (23).

Each input j has a universe [lo_j, hi_j] covered by n_j uniformly spaced fuzzy sets with centres
``linspace(lo_j, hi_j, n_j)``. A rule picks one set per input, so there are m = ∏ n_j rules. With a
singleton fuzzifier, product inference and the center-average defuzzifier (eq. 22), the basis is

    ψ^i(z) = ∏_j μ_{j, i_j}(z_j) / Σ_rules ∏_j μ_{j, i_j}(z_j)                         (23)

and, because the rule base is the full grid, the denominator factorises: Σ_rules ∏_j μ = ∏_j Σ_k μ_{j,k}.
So ψ = kron(μ̄_1, μ̄_2, ..., μ̄_n) with μ̄_j the per-input memberships normalised to sum 1. This is exact
algebra, not an approximation, and it needs no m-term sum for the denominator.

Rule order: row-major multi-index with the FIRST input slowest, i.e. rule r has multi-index
``np.unravel_index(r, (n_1, ..., n_n))`` — the order of ``np.kron`` over the inputs in input order and of
:meth:`FuzzyBasis.rule_centres`. Consequent vectors θ (eq. 22) must use the same order.

The paper's examples (Section 5) use three triangular sets per input uniformly spread on [-2, 2]
(and [-25, 25] for u₂), which is ``InputUniverse(-2.0, 2.0)``.
"""

from __future__ import annotations

import math
import numbers
from dataclasses import dataclass
from typing import Sequence

import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.rule_base import (  # noqa: F401  (re-exported: the compiled core and its layout)
    IN_KIND,
    IN_NSETS,
    IN_SRC,
    KIND_GAUSSIAN,
    KIND_TRIANGULAR,
    MEMBERSHIP_KINDS,
    SYS_IN_OFF,
    SYS_N_IN,
    SYS_N_RULES,
    SYS_RULE_OFF,
    active_rules,
    gaussian_total,
    gaussian_weight,
    triangular_pair,
)


def _check_universe(lo: float, hi: float, n: int) -> np.ndarray:
    """Centres of a valid universe; ValueError naming the fault otherwise."""
    if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 2:
        raise ValueError(f"n = {n!r} fuzzy sets; expected an integer >= 2")
    if not (math.isfinite(lo) and math.isfinite(hi) and lo < hi):
        raise ValueError(f"universe [{lo!r}, {hi!r}]; expected finite lo < hi")
    centres = np.linspace(lo, hi, int(n)) if math.isfinite(hi - lo) else np.full(2, math.nan)
    if not np.all(np.diff(centres) > 0.0):  # span overflows float64, or centres collide
        raise ValueError(f"universe [{lo!r}, {hi!r}] cannot hold {n} distinct centres in float64")
    return centres


def _check_x(x: float) -> float:
    x = float(x)
    if not math.isfinite(x):
        raise ValueError(f"input x = {x!r} is not finite")
    return x


def _pack_one(centres: Sequence[np.ndarray], kinds: Sequence[str]) -> tuple[np.ndarray, ...]:
    """A packed rule base of one system whose inputs are sig[0..n-1] (for the numpy API)."""
    n_max = max(len(c) for c in centres)
    cen = np.zeros((len(centres), n_max))
    for j, c in enumerate(centres):
        cen[j, : len(c)] = c
    fz_in = np.array(
        [(j, len(c), MEMBERSHIP_KINDS.index(k)) for j, (c, k) in enumerate(zip(centres, kinds))], np.int64
    ).reshape(-1, 3)
    fz_sys = np.array([[0, len(centres), 0, math.prod(len(c) for c in centres)]], np.int64)
    return fz_sys, fz_in, cen


def _active(x: float, centres: np.ndarray) -> tuple[int, float]:
    """(k, w) for a finite x and strictly increasing centres, by the compiled core run interpreted."""
    k, w = interpreted(triangular_pair)(float(x), np.asarray(centres, float)[None, :], 0, len(centres))
    return int(k), float(w)


def _triangular_vector(x: float, centres: np.ndarray) -> np.ndarray:
    k, w = _active(x, centres)
    mu = np.zeros(len(centres))
    mu[k] = w
    mu[k + 1] = 1.0 - w
    return mu


def _gaussian_vector(x: float, centres: np.ndarray) -> np.ndarray:
    c2, f = np.asarray(centres, float)[None, :], interpreted(gaussian_weight)
    return np.array([f(float(x), c2, 0, len(centres), a) for a in range(len(centres))])


def triangular_active(x: float, lo: float, hi: float, n: int) -> tuple[int, float]:
    """The two active triangular sets of one input, in compact form.

    With centres c = linspace(lo, hi, n) and x clipped to [lo, hi] (the edge sets are shoulders), k is the
    largest index in [0, n-2] with c_k <= x, and the memberships are μ_k = w = (c_{k+1} - x)/(c_{k+1} - c_k),
    μ_{k+1} = 1 - w, all others 0. At a centre c_j (j < n-1) this gives (j, 1.0); at hi it gives (n-2, 0.0).

    Parameters
    ----------
    x
        Input value; any finite float.
    lo, hi
        Universe bounds, the first and last centres (finite, lo < hi).
    n
        Number of sets, >= 2.

    Returns
    -------
    k : int
        Index of the lower active set, 0 <= k <= n-2.
    w : float
        Membership of set k, in [0, 1]; set k+1 has 1 - w.

    Raises
    ------
    ValueError
        If x is not finite or the universe is invalid.
    """
    centres = _check_universe(lo, hi, n)
    return _active(_check_x(x), centres)


def triangular_memberships(x: float, lo: float, hi: float, n: int) -> np.ndarray:
    """Memberships of x in n uniformly spaced triangular sets with shoulders (the μ of eq. 22-23).

    Set j has centre c_j = linspace(lo, hi, n)[j] and feet at its neighbours' centres:
    μ_j(x) = max(0, 1 - |x - c_j| / h), h = (hi - lo)/(n - 1); the two edge sets are shoulders
    (μ_0 = 1 for x <= lo, μ_{n-1} = 1 for x >= hi). Hence for any finite x at most two neighbouring sets
    are non-zero and they sum to 1, so at least one rule always fires (the assumption after eq. 23).

    Parameters
    ----------
    x
        Input value; any finite float.
    lo, hi
        Universe bounds (finite, lo < hi).
    n
        Number of sets, >= 2.

    Returns
    -------
    np.ndarray
        Shape (n,), entries in [0, 1] summing to 1.

    Raises
    ------
    ValueError
        If x is not finite or the universe is invalid.
    """
    centres = _check_universe(lo, hi, n)
    return _triangular_vector(_check_x(x), centres)


def gaussian_memberships(x: float, lo: float, hi: float, n: int) -> np.ndarray:
    """Memberships of x in n uniformly spaced gaussian sets (the μ of eq. 22-23).

    μ_j(x) = exp(-(x - c_j)² / (2σ²)) with c = linspace(lo, hi, n) and σ = h / (2·sqrt(2 ln 2)),
    h = (hi - lo)/(n - 1): the full width at half maximum is h, so neighbouring sets cross at 0.5.

    x is clipped to [lo, hi] first. Without the clip every membership underflows to 0 for inputs a few
    widths outside the universe and eq. 23 becomes 0/0; with it the edge sets act as shoulders like the
    triangular ones, the largest membership is always >= 0.5 (the nearest centre is within h/2) and the
    basis is constant outside the universe.

    Parameters
    ----------
    x
        Input value; any finite float.
    lo, hi
        Universe bounds (finite, lo < hi).
    n
        Number of sets, >= 2.

    Returns
    -------
    np.ndarray
        Shape (n,), entries in (0, 1]; not normalised (FuzzyBasis normalises, eq. 23).

    Raises
    ------
    ValueError
        If x is not finite or the universe is invalid.
    """
    centres = _check_universe(lo, hi, n)
    return _gaussian_vector(_check_x(x), centres)


@dataclass(frozen=True)
class InputUniverse:
    """The fuzzy partition of one input: n_sets uniformly spaced sets on [lo, hi].

    Parameters
    ----------
    lo, hi
        First and last set centres, in the input's units.
    n_sets
        Number of fuzzy sets, >= 2 (the paper uses 3).
    kind
        ``"triangular"`` (the paper's choice) or ``"gaussian"``.
    """

    lo: float
    hi: float
    n_sets: int = 3
    kind: str = "triangular"

    @property
    def centres(self) -> np.ndarray:
        """Set centres, ``np.linspace(lo, hi, n_sets)``."""
        return np.linspace(self.lo, self.hi, self.n_sets)

    def validate(self, key: str) -> None:
        """Check the fields; raise :class:`ConfigError` with ``key=f"{key}.<field>"`` on the first fault."""
        for field in ("lo", "hi"):
            v = getattr(self, field)
            if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v):
                raise ConfigError(f"expected a finite number, got {v!r}", key=f"{key}.{field}")
        if not self.lo < self.hi:
            raise ConfigError(
                f"must be greater than lo = {self.lo!r}, got {self.hi!r}; swap or widen the bounds", key=f"{key}.hi"
            )
        n = self.n_sets
        if isinstance(n, bool) or not isinstance(n, numbers.Integral) or n < 2:
            raise ConfigError(f"expected an integer >= 2, got {n!r}", key=f"{key}.n_sets")
        if self.kind not in MEMBERSHIP_KINDS:
            raise ConfigError(
                f"unknown membership kind {self.kind!r}; expected one of {', '.join(MEMBERSHIP_KINDS)}",
                key=f"{key}.kind",
            )
        if not math.isfinite(self.hi - self.lo) or not np.all(np.diff(self.centres) > 0.0):
            raise ConfigError(
                f"[{self.lo!r}, {self.hi!r}] cannot hold {n} distinct float64 centres; "
                "choose bounds of moderate size and spread",
                key=f"{key}.hi",
            )


class FuzzyBasis:
    """Fuzzy basis functions ψ(z) of eq. 23 over the full grid of rules (21).

    Parameters
    ----------
    universes
        One :class:`InputUniverse` per input, in input order. Each is validated with key
        ``universes[j]`` (a :class:`ConfigError`, which is a ValueError).
    """

    def __init__(self, universes: Sequence[InputUniverse]):
        universes = tuple(universes)
        if not universes:
            raise ValueError("FuzzyBasis needs at least one input universe")
        for j, u in enumerate(universes):
            if not isinstance(u, InputUniverse):
                raise TypeError(f"universes[{j}] is {type(u).__name__}; expected InputUniverse")
            u.validate(f"universes[{j}]")
        self.universes = universes
        self._centres = [u.centres for u in universes]
        for c in self._centres:
            c.flags.writeable = False  # shared by every user of this basis (input_centres)
        self._packed = _pack_one(self._centres, [u.kind for u in universes])
        self._n_sets = tuple(u.n_sets for u in universes)
        self._triangular = all(u.kind == "triangular" for u in universes)

    @property
    def n_inputs(self) -> int:
        """Number of inputs n."""
        return len(self.universes)

    @property
    def input_centres(self) -> tuple[np.ndarray, ...]:
        """Each input's set centres, ``universes[j].centres``, computed once (read-only arrays)."""
        return tuple(self._centres)

    @property
    def n_rules(self) -> int:
        """Number of rules m = ∏_j n_sets_j."""
        return math.prod(self._n_sets)

    def _inputs(self, z: np.ndarray) -> list[float]:
        z = np.asarray(z, dtype=float)
        if z.shape != (self.n_inputs,):
            raise ValueError(f"fuzzy basis input z has shape {z.shape}; expected ({self.n_inputs},)")
        values = z.tolist()
        for j, v in enumerate(values):
            if not math.isfinite(v):
                raise ValueError(f"fuzzy basis input z[{j}] = {v!r} is not finite")
        return values

    def psi(self, z: np.ndarray) -> np.ndarray:
        """ψ(z) of eq. 23 by product inference and center-average normalisation.

        Parameters
        ----------
        z
            Shape (n_inputs,), finite entries (outside a universe the edge sets saturate).

        Returns
        -------
        np.ndarray
            Shape (n_rules,), ψ >= 0, Σψ = 1; rule order is row-major with the first input slowest,
            ``kron(μ̄_1, ..., μ̄_n)`` (see the module docstring).

        Raises
        ------
        ValueError
            If z has the wrong shape or a non-finite entry (the message names the index).
        """
        idx, vals = self._expand(self._inputs(z))
        out = np.zeros(self.n_rules)
        out[idx] = vals
        return out

    def _expand(self, values: list[float]) -> tuple[np.ndarray, np.ndarray]:
        """The compiled core :func:`active_rules`, run interpreted on z."""
        fz_sys, fz_in, cen = self._packed
        width = math.prod(2 if u.kind == "triangular" else u.n_sets for u in self.universes)
        idx, val = np.zeros((1, width), np.int64), np.zeros((1, width))
        cnt = interpreted(active_rules)(0, np.asarray(values, float), fz_sys, fz_in, cen, idx, val)
        return idx[0, :cnt].copy(), val[0, :cnt].copy()

    def rule_centres(self) -> np.ndarray:
        """Centres of the sets each rule uses, shape (n_rules, n_inputs), in the order of :meth:`psi`."""
        grids = np.meshgrid(*self._centres, indexing="ij")
        return np.stack([g.ravel() for g in grids], axis=1)

    def active_rules(self, z: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The 2**n_inputs rules that can be non-zero at z, for an all-triangular basis.

        Parameters
        ----------
        z
            Shape (n_inputs,), finite entries.

        Returns
        -------
        idx : np.ndarray
            Shape (2**n_inputs,), int64, strictly increasing rule indices (distinct since k_j <= n_j - 2).
        vals : np.ndarray
            Shape (2**n_inputs,), ψ(z)[idx] (some may be 0, e.g. at a set centre); ψ is 0 elsewhere.

        Raises
        ------
        ValueError
            If z is invalid (as :meth:`psi`) or an input is gaussian (every gaussian rule is non-zero).
        """
        if not self._triangular:
            j = next(j for j, u in enumerate(self.universes) if u.kind != "triangular")
            raise ValueError(
                f"active_rules needs an all-triangular basis; input {j} is {self.universes[j].kind}, use psi instead"
            )
        return self._expand(self._inputs(z))
