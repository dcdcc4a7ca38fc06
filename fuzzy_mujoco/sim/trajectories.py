"""The reference stage: y_d(t) and its derivatives 0..R for ``reference.type``.

All types share one parameter bundle (:class:`RefParams`) and one stage, :func:`reference_eval`, which
writes ``out[m, i] = d^m y_di / dt^m`` (m = 0..R, R = ``out.shape[0] − 1``) without allocating. The
controllers of the paper need R = r = 2 (y_d, ẏ_d, ÿ_d of eq. 19).

- ``sinusoid`` / ``multisine``: ``y_di = Σ_k A_ik sin(ω_ik t + φ_ik) + c_i``; the m-th derivative is
  ``Σ_k A_ik ω_ik^m sin(ω_ik t + φ_ik + m π/2)`` in closed form (a sinusoid is one term).
- ``step``: ``y_di = y0_i + Σ_j h_ij P_n(t − t_j)``, steps of heights h_ij at times t_j, each smoothed by
  the critically damped filter (a/(s + a))^n of order n and bandwidth a (rad/s). Its unit-step response
  is the Erlang distribution function ``P_n(t) = 1 − e^{−at} Σ_{l<n} (at)^l / l!`` (t ≥ 0, else 0).
  Because ``P_n' = a (P_{n−1} − P_n)`` with ``P_0 = 1`` for t ≥ 0, the m-th derivative is
  ``a^m Σ_{l=0..m} C(m, l) (−1)^l P_{n−m+l}``, continuous at t_j when n ≥ m + 1. So n ≥ R + 1 = 3 gives
  a continuous ÿ_d, zero derivatives at each step time and the final value y0 + Σ h.
- ``file``: a table read by :mod:`fuzzy_mujoco.sim.reference_file` — per output, a cubic (smoothing)
  spline through the samples (knots t, values g, second derivatives γ; ÿ_d is piecewise linear and
  continuous) or, when the file gives ẏ_d and ÿ_d columns, the quintic Hermite interpolant of
  (y, ẏ, ÿ) at the samples (C², derivatives consistent by construction). Outside [t_0, t_N] the value
  is held at the end sample with zero derivatives; the builder refuses a run longer than the table.

Derivatives above what a type supports (order > 3 for a spline, > 5 for quintic Hermite) are zero.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from fuzzy_mujoco.jit import helper as _jit
from fuzzy_mujoco.jit import stage as _stage
from fuzzy_mujoco.sim.references import ipow, sinusoid_derivative

REF_MULTISINE, REF_STEP, REF_SPLINE, REF_HERMITE = range(4)
REFERENCE_TYPES = ("sinusoid", "multisine", "step", "file")

RefParams = namedtuple("RefParams", "kind amp freq phase offset times heights order bandwidth knots table")
RefParams.__doc__ = """Parameters of :func:`reference_eval`; arrays a type does not use have length 0.

kind : int
    REF_MULTISINE, REF_STEP, REF_SPLINE or REF_HERMITE.
amp, freq, phase : float64 (p, K)
    Multisine terms A (output units), ω (rad/s), φ (rad); unused terms have A = 0.
offset : float64 (p,)
    c_i (multisine) or y0_i (step).
times : float64 (J,); heights : float64 (J, p)
    Step times (s) and height increments (output units).
order : int; bandwidth : float
    Filter order n and bandwidth a (rad/s) of the step.
knots : float64 (N,)
    Sample times of a file (s), strictly increasing.
table : float64 (p, 3, N)
    Spline: rows (g, γ, unused); Hermite: rows (y, ẏ, ÿ) at the knots.
"""


def _empty(*shape):
    return np.zeros(shape)


def multisine_params(amp, freq, phase, offset) -> RefParams:
    """RefParams of ``Σ_k A_ik sin(ω_ik t + φ_ik) + c_i``; arrays (p, K) and (p,)."""
    a, w, f = (np.atleast_2d(np.asarray(v, float)) for v in (amp, freq, phase))
    p = a.shape[0]
    return RefParams(
        REF_MULTISINE,
        a,
        w,
        f,
        np.asarray(offset, float).reshape(p),
        _empty(0),
        _empty(0, p),
        0,
        0.0,
        _empty(0),
        _empty(p, 3, 0),
    )


def step_params(initial, times, levels, order, bandwidth) -> RefParams:
    """RefParams of steps to absolute ``levels`` (J, p) at ``times`` (J,) from ``initial`` (p,)."""
    y0 = np.asarray(initial, float)
    lv = np.asarray(levels, float).reshape(len(times), y0.shape[0])
    heights = np.diff(np.vstack([y0, lv]), axis=0)
    p = y0.shape[0]
    return RefParams(
        REF_STEP,
        _empty(p, 0),
        _empty(p, 0),
        _empty(p, 0),
        y0,
        np.asarray(times, float),
        heights,
        int(order),
        float(bandwidth),
        _empty(0),
        _empty(p, 3, 0),
    )


def table_params(kind: int, knots: np.ndarray, table: np.ndarray) -> RefParams:
    """RefParams of a file reference (REF_SPLINE or REF_HERMITE) from its knots and table (p, 3, N)."""
    p = table.shape[0]
    return RefParams(
        kind,
        _empty(p, 0),
        _empty(p, 0),
        _empty(p, 0),
        _empty(p),
        _empty(0),
        _empty(0, p),
        0,
        0.0,
        np.ascontiguousarray(knots, float),
        np.ascontiguousarray(table, float),
    )


@_jit
def _erlang_cdf(n, x):
    """P_n at x = a (t − t_j): 0 for x < 0; 1 for n ≤ 0 and x ≥ 0."""
    if x < 0.0:
        return 0.0
    if n <= 0:
        return 1.0
    term, acc = 1.0, 1.0
    for l_ in range(1, n):
        term *= x / l_
        acc += term
    return 1.0 - math.exp(-x) * acc


@_jit
def _binom(m, l_):
    c = 1.0
    for j in range(l_):
        c = c * (m - j) / (j + 1)
    return c


@_jit
def _multisine(p, t, out):
    for i in range(out.shape[1]):
        for m in range(out.shape[0]):
            acc = p.offset[i] if m == 0 else 0.0
            for k in range(p.amp.shape[1]):
                w = p.freq[i, k]
                acc += sinusoid_derivative(p.amp[i, k], w, w * t + p.phase[i, k], m)
            out[m, i] = acc


@_jit
def _steps(p, t, out):
    n, a = p.order, p.bandwidth
    for i in range(out.shape[1]):
        for m in range(out.shape[0]):
            out[m, i] = p.offset[i] if m == 0 else 0.0
    for j in range(p.times.shape[0]):
        x = a * (t - p.times[j])
        if x < 0.0:
            continue
        for m in range(out.shape[0]):
            d = 0.0
            for l_ in range(m + 1):
                sign = 1.0 if l_ % 2 == 0 else -1.0
                d += _binom(m, l_) * sign * _erlang_cdf(n - m + l_, x)
            d *= ipow(a, m)
            for i in range(out.shape[1]):
                out[m, i] += p.heights[j, i] * d


@_jit
def _interval(knots, t):
    """Index j with knots[j] ≤ t < knots[j + 1] (binary search, no allocation)."""
    lo, hi = 0, knots.shape[0] - 1
    while hi - lo > 1:
        mid = (lo + hi) // 2
        if knots[mid] <= t:
            lo = mid
        else:
            hi = mid
    return lo


@_jit
def _spline(p, j, t, i, out):
    """Natural cubic through (knots, g) with second derivatives γ (Numerical Recipes form)."""
    h = p.knots[j + 1] - p.knots[j]
    a = (p.knots[j + 1] - t) / h
    b = 1.0 - a
    g0, g1 = p.table[i, 0, j], p.table[i, 0, j + 1]
    c0, c1 = p.table[i, 1, j], p.table[i, 1, j + 1]
    vals = (
        a * g0 + b * g1 + ((a * a * a - a) * c0 + (b * b * b - b) * c1) * h * h / 6.0,
        (g1 - g0) / h - (3.0 * a * a - 1.0) * h * c0 / 6.0 + (3.0 * b * b - 1.0) * h * c1 / 6.0,
        a * c0 + b * c1,
        (c1 - c0) / h,
    )
    for m in range(out.shape[0]):
        out[m, i] = vals[m] if m < 4 else 0.0


@_jit
def _hermite(p, j, t, i, out):
    """Quintic Hermite on [t_j, t_j+1] matching (y, ẏ, ÿ) at both ends; out rows m ≤ 5."""
    h = p.knots[j + 1] - p.knots[j]
    s = (t - p.knots[j]) / h
    y0, y1 = p.table[i, 0, j], p.table[i, 0, j + 1]
    v0, v1 = p.table[i, 1, j] * h, p.table[i, 1, j + 1] * h
    a0, a1 = p.table[i, 2, j] * h * h, p.table[i, 2, j + 1] * h * h
    # coefficients c0..c5 of the polynomial in s that matches the six end conditions
    c0, c1, c2 = y0, v0, 0.5 * a0
    c3 = 10.0 * (y1 - y0) - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1
    c4 = -15.0 * (y1 - y0) + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1
    c5 = 6.0 * (y1 - y0) - 3.0 * (v0 + v1) - 0.5 * (a0 - a1)
    cs = (c0, c1, c2, c3, c4, c5)
    for m in range(out.shape[0]):
        acc = 0.0
        if m <= 5:
            for q in range(5, m - 1, -1):  # Horner on the m-th derivative
                fall = 1.0
                for r in range(m):
                    fall *= q - r
                acc = acc * s + fall * cs[q]
            acc /= ipow(h, m)
        out[m, i] = acc


@_jit
def _table(p, t, out):
    n = p.knots.shape[0]
    for i in range(out.shape[1]):
        if t < p.knots[0] or t > p.knots[n - 1]:
            end = 0 if t < p.knots[0] else n - 1
            out[0, i] = p.table[i, 0, end]  # g (spline) or y (Hermite) at the end sample
            for m in range(1, out.shape[0]):
                out[m, i] = 0.0
            continue
        j = _interval(p.knots, t)
        if p.kind == REF_SPLINE:
            _spline(p, j, t, i, out)
        else:
            _hermite(p, j, t, i, out)


@_stage
def reference_eval(p, t, out):
    """Write y_d and its derivatives at time ``t`` (s) into ``out`` (R + 1, p)."""
    if p.kind == REF_MULTISINE:
        _multisine(p, t, out)
    elif p.kind == REF_STEP:
        _steps(p, t, out)
    else:
        _table(p, t, out)
