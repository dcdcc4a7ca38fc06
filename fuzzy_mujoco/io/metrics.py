"""Scalar figures of a run, computed from its time series (one entry per output).

The tail window (``rms_error_tail``, ``max_abs_error_tail``, the tracking verdict) is fixed before the
run starts by a :class:`MetricsPlan`: for a periodic reference, the last whole periods of its fundamental
that cover at least the last quarter of the run (:func:`whole_period_tail`); otherwise the last 25 %.
A window that is not a whole number of periods misreads a periodic error: over 15-20 s (0.80 of sin t's
2π period) a sinusoidal error's RMS reads about 10 % low or high depending on its phase.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any, Mapping

import numpy as np

from fuzzy_mujoco.io.step_response import StepSpec, StepTracker
from fuzzy_mujoco.jit import kernel

TAIL_FRACTION = 0.25  # "the last 25% of the run", and the least a whole-period window covers
TRACKING_TOLERANCE = 0.05
"""Default ``metrics.tracking_tolerance``: a run tracks when every output's tail RMS error is at most this
(rad for the arm, the plant's own units otherwise). The paper's Figs. 2-7 settle to a few hundredths."""
MAX_RATIO_DENOMINATOR = 1000
"""Frequencies are commensurate when each ratio to the lowest is p/q with q <= this (to 1e-9 relative)."""


def commensurate_period(frequencies: Sequence[float]) -> float | None:
    """The fundamental period (s) of a sum of sinusoids of these angular frequencies (rad/s).

    Parameters
    ----------
    frequencies
        ω_k of the terms with a non-zero amplitude; zero frequencies (constants) are left out.

    Returns
    -------
    float or None
        2π / ω0 with ω0 the greatest common divisor of the ω_k (ω_k = n_k ω0, n_k integers), or None when
        there is no term or the ratios are not rational with a denominator <= :data:`MAX_RATIO_DENOMINATOR`
        (an incommensurate sum is not periodic).
    """
    ws = sorted({abs(float(w)) for w in frequencies if math.isfinite(w) and w != 0.0})
    if not ws:
        return None
    base = ws[0]
    ratios = [Fraction(w / base).limit_denominator(MAX_RATIO_DENOMINATOR) for w in ws]
    if any(abs(float(r) - w / base) > 1e-9 * (w / base) for r, w in zip(ratios, ws, strict=True)):
        return None
    num = den = 0
    for r in ratios:
        num = math.gcd(num, r.numerator)
        den = den * r.denominator // math.gcd(den, r.denominator) if den else r.denominator
    return 2.0 * math.pi / (base * num / den)


def whole_period_tail(n_steps: int, dt: float, period: float | None) -> int:
    """The first row of the tail window of a run of ``n_steps`` rows (row k at t = k·dt).

    Parameters
    ----------
    n_steps
        Planned steps (rows 0 .. n_steps - 1; the rectangle sums cover [k0·dt, n_steps·dt]).
    dt
        Physics step (s).
    period
        The reference's fundamental period T (s), or None when it is not periodic.

    Returns
    -------
    int
        k0 such that rows k0 .. n_steps - 1 span m·T (to the nearest step), m = ⌈(duration/4) / T⌉ whole
        periods, the fewest covering the last quarter; the last 25 % of the rows when ``period`` is None
        or longer than the run.
    """
    duration = n_steps * dt
    if period is not None and 0.0 < period <= duration * (1.0 + 1e-12):
        m = max(1, math.ceil(TAIL_FRACTION * duration / period - 1e-9))
        m = min(m, max(1, math.floor(duration / period + 1e-9)))
        rows = int(round(m * period / dt))
    else:
        rows = int(round(TAIL_FRACTION * n_steps))
    return max(0, n_steps - max(1, min(rows, n_steps)))


@dataclass(frozen=True)
class MetricsPlan:
    """What a run's metrics are taken over, fixed from its config before it starts.

    Attributes
    ----------
    dt
        Physics step (s).
    n_steps
        Planned steps.
    tail_start
        First row of the tail window (:func:`whole_period_tail`).
    tolerance
        ``metrics.tracking_tolerance`` (output units).
    torque_limit
        ``sim.torque_limit`` per output, for ``saturated_fraction``.
    step
        The step a ``step`` reference makes, for the step-response figures.
    """

    dt: float
    n_steps: int
    tail_start: int
    tolerance: float = TRACKING_TOLERANCE
    torque_limit: np.ndarray | None = None
    step: StepSpec | None = None

    @classmethod
    def make(
        cls,
        dt: float,
        n_steps: int,
        period: float | None = None,
        tolerance: float = TRACKING_TOLERANCE,
        torque_limit: np.ndarray | None = None,
        step: StepSpec | None = None,
    ) -> MetricsPlan:
        """The plan of a run of ``n_steps`` steps of ``dt`` whose reference has fundamental ``period`` (s)."""
        start = whole_period_tail(int(n_steps), float(dt), period)
        return cls(float(dt), int(n_steps), start, float(tolerance), torque_limit, step)

    @property
    def tail_from(self) -> float:
        """Rows with t ≥ this (s) are in the tail: half a step before row ``tail_start``, so that the
        accumulated MuJoCo time (k·dt to rounding) selects exactly rows ≥ ``tail_start``."""
        return (self.tail_start - 0.5) * self.dt


def _per_output(a: np.ndarray) -> list[float]:
    v = np.asarray(a, dtype=float)  # tolist: the Python floats float(x) gives, one call
    return v.reshape(-1).tolist() if v.ndim <= 1 else [float(x) for x in v]


def compute_metrics(
    series: Mapping[str, np.ndarray],
    dt: float,
    *,
    status: str,
    t_end: float,
    message: str = "",
    torque_limit: np.ndarray | None = None,
    tracking_tolerance: float = TRACKING_TOLERANCE,
    plan: MetricsPlan | None = None,
) -> dict[str, Any]:
    """Metrics of a whole recorded run (the engine takes the same figures online, :class:`OnlineMetrics`).

    Parameters
    ----------
    series
        The recorded rows (``t``, ``e``, ``u``, ``y``, ``theta_norm``, ...), one per physics step.
    dt
        Physics step (s); integrals are rectangle sums over the steps (u is held over each step).
    status, t_end, message
        How the run ended and the simulated time reached (s).
    torque_limit, tracking_tolerance
        Used when ``plan`` is None (a plan over ``round(t_end / dt)`` steps, tail = last 25 %).
    plan
        The run's :class:`MetricsPlan` (its window, tolerance, torque limit and step).

    Returns
    -------
    dict
        ``status``, ``t_end``, ``tail_window`` [t0, t1] (s) and per output: ``rms_error``,
        ``rms_error_tail`` and ``max_abs_error_tail`` (the rows of the tail window), ``iae`` = ∫|e|dt,
        ``ise`` = ∫e²dt, ``max_abs_torque``, ``max_abs_torque_after_first_step`` (the peak once the t = 0
        kick of S(0) ≠ 0 is over), ``control_energy`` = ∫u²dt, ``theta_norm_max``,
        ``theta_norm_final`` (when the controller has θ), ``zeta_final``, ``nussbaum_max_abs`` (when it
        has ζ), ``k0_final`` (when k0 adapts), ``saturated_fraction`` (with a torque limit: the fraction
        of steps whose commanded |u_i| exceeded it), the step-response figures of
        :mod:`fuzzy_mujoco.io.step_response` (with a step), and the verdict of :func:`tracking_verdict`
        (``tracking``, ``tracking_tolerance``).
    """
    if plan is None:
        plan = MetricsPlan.make(dt, int(round(t_end / dt)), None, tracking_tolerance, torque_limit)
    acc = OnlineMetrics(plan)
    if len(series["t"]):
        acc.update(series, 0)
    return acc.result(status, t_end, message)


def tracking_verdict(metrics: Mapping[str, Any], tolerance: float = TRACKING_TOLERANCE) -> dict[str, Any]:
    """Whether the run tracks: it completed and every output's tail RMS error is at most ``tolerance``.

    Parameters
    ----------
    metrics
        At least ``status`` and ``rms_error_tail`` (one per output, in the output's units).
    tolerance
        ``metrics.tracking_tolerance`` of the config (rad for the arm).

    Returns
    -------
    dict
        ``tracking`` (bool) and ``tracking_tolerance`` (float). A diverged or interrupted run, or one
        without a finite tail error, does not track.
    """
    tail = metrics.get("rms_error_tail")
    ok = (
        metrics.get("status") == "completed"
        and tail is not None
        and len(tail) > 0
        and all(v is not None and math.isfinite(v) and v <= tolerance for v in tail)
    )
    return {"tracking": bool(ok), "tracking_tolerance": float(tolerance)}


@kernel
def chunk_moments(t, e, u, tail_from, skip_first, out, th, th_max):
    """One pass over a chunk's rows: per output i, ``out[0] = Σe²``, ``out[1] = Σ|e|``, ``out[2] = Σu²``,
    ``out[3] = Σe²`` over the rows with t ≥ ``tail_from``, ``out[4] = max|u|``, ``out[5] = max|u|``
    without row 0 when ``skip_first``, ``out[6] = max|e|`` over the tail rows; per column j of ``th``
    (rows, q), ``th_max[j]`` its max over the rows, NaN if one is NaN (``np.max(th, axis=0)``); returns
    the number of tail rows.

    Compiled: the numpy equivalent is ~15 passes over the chunk (0.2 µs a step, ~7 % of a step of the
    arm); this is one. e and u are finite here (the chain stops a run before recording a non-finite row).
    """
    n, p = e.shape
    n_tail = 0
    for i in range(p):
        s2 = s1 = su = mu = mu1 = st = mt = 0.0
        for r in range(n):
            a = e[r, i]
            b = u[r, i]
            s2 += a * a
            s1 += abs(a)
            su += b * b
            ab = abs(b)
            if ab > mu:
                mu = ab
            if (r > 0 or not skip_first) and ab > mu1:
                mu1 = ab
            if t[r] >= tail_from:
                st += a * a
                if abs(a) > mt:
                    mt = abs(a)
                if i == 0:
                    n_tail += 1
        out[0, i] = s2
        out[1, i] = s1
        out[2, i] = su
        out[3, i] = st
        out[4, i] = mu
        out[5, i] = mu1
        out[6, i] = mt
    m, q = th.shape
    for j in range(q if m > 0 else 0):
        top = th[0, j]
        for r in range(1, m):
            v = th[r, j]
            if v != v:  # NaN wins, as in np.max
                top = v
                break
            if v > top:
                top = v
        th_max[j] = top
    return n_tail


_NO_COLUMNS = np.empty((0, 0))  # chunk_moments' th without a theta_norm: no element; writable, so the
# kernel's one signature serves both (numba types a read-only array apart, a second compile)


class OnlineMetrics:
    """The figures of :func:`compute_metrics`, accumulated chunk by chunk as a run goes (flat memory).

    Parameters
    ----------
    plan
        The run's :class:`MetricsPlan`. A run that stops early (diverged, interrupted) keeps the planned
        tail window, so its tail is the part of that window it reached, or its last row if it never got
        there; ``tail_window`` says which.

    Every sum is a per-chunk numpy sum added up across chunks, so the figures equal the whole-series
    ones to rounding (about 1e-15 relative).
    """

    def __init__(self, plan: MetricsPlan):
        self.plan = plan
        self.dt, self.tail_from, self.limit = plan.dt, plan.tail_from, plan.torque_limit
        self.step = StepTracker(plan.step) if plan.step is not None else None
        self.n = 0
        self.n_tail = 0
        self.sums: dict[str, np.ndarray] = {}
        self.maxes: dict[str, np.ndarray] = {}
        self.last: dict[str, np.ndarray] = {}
        self._moments: np.ndarray | None = None  # (7, p) as chunk_moments writes them, summed or maxed
        self._after = False  # a row after the first was taken (abs_u_after)

    def _add(self, name: str, value: np.ndarray) -> None:
        self.sums[name] = self.sums[name] + value if name in self.sums else value

    def _max(self, name: str, value: np.ndarray) -> None:
        self.maxes[name] = np.maximum(self.maxes[name], value) if name in self.maxes else value

    def update(self, chunk: Mapping[str, np.ndarray], lo: int) -> None:
        """Take the rows of ``chunk`` (step ``lo`` first): ``t``, ``e``, ``u``, the diagnostics, ``u_cmd``."""
        t, e, u = chunk["t"], chunk["e"], chunk["u"]
        n = len(t)
        if n == 0:
            return
        m = np.empty((7, e.shape[1]))
        th = np.asarray(chunk["theta_norm"]) if "theta_norm" in chunk else None
        th2 = _NO_COLUMNS if th is None or th.ndim < 2 else np.ascontiguousarray(th.reshape(n, -1), dtype=float)
        th_max = np.empty(th2.shape[1])
        n_tail = chunk_moments(
            np.ascontiguousarray(t, dtype=float),
            np.ascontiguousarray(e, dtype=float),
            np.ascontiguousarray(u, dtype=float),
            self.tail_from,
            lo == 0,
            m,
            th2,
            th_max,
        )
        with np.errstate(all="ignore"):  # a diverged run's huge values give inf, reported as such
            # rows 0-3 are sums, 4-6 maxima, each >= +0.0: a chunk without tail rows adds 0.0 (no change)
            if self._moments is None:
                self._moments = m
            else:
                np.add(self._moments[:4], m[:4], out=self._moments[:4])
                np.maximum(self._moments[4:], m[4:], out=self._moments[4:])
            self._after = self._after or lo + n > 1
            self.n_tail += int(n_tail)
            if th is not None:
                self._max("theta_norm", th_max.reshape(th.shape[1:]) if th.ndim >= 2 else np.max(th, axis=0))
            if "N" in chunk:
                self._max("abs_N", np.max(np.abs(chunk["N"])))
            if self.limit is not None and "u_cmd" in chunk:
                self._add("saturated", np.sum(np.abs(chunk["u_cmd"]) > self.limit, axis=0))
        if self.step is not None and "y" in chunk:
            self.step.update(chunk["t"], chunk["y"])
        for key in ("e", "theta_norm", "zeta", "k0"):
            if key in chunk:
                self.last[key] = np.array(chunk[key][-1], dtype=float)
        self.n += n

    def result(self, status: str, t_end: float, message: str = "") -> dict[str, Any]:
        """The metrics (see :func:`compute_metrics`) of the rows taken so far, with the plan's verdict."""
        out = self._figures(status, t_end, message)
        if self.step is not None and self.n:
            out.update(self.step.result(self.dt))
        out.update(tracking_verdict(out, self.plan.tolerance))
        return out

    def tail_window(self) -> list[float]:
        """[t0, t1] (s) of the rows the tail figures are taken over: the planned window, cut where the run
        stopped; [t, t] of the last row when the run stopped before it."""
        dt, start = self.dt, self.plan.tail_start
        if self.n_tail:
            return [start * dt, self.n * dt]
        return [(self.n - 1) * dt, (self.n - 1) * dt]

    def _figures(self, status: str, t_end: float, message: str) -> dict[str, Any]:
        out: dict[str, Any] = {"status": status, "message": message, "t_end": float(t_end)}
        n, dt, s, m = self.n, self.dt, self.sums, self.maxes
        if n == 0 or self._moments is None:
            return out
        mo = self._moments
        s = dict(s, e2=mo[0], abs_e=mo[1], u2=mo[2], e2_tail=mo[3])
        m = dict(m, abs_u=mo[4], abs_e_tail=mo[6], **({"abs_u_after": mo[5]} if self._after else {}))
        out["tail_window"] = self.tail_window()
        with np.errstate(all="ignore"):
            out["rms_error"] = _per_output(np.sqrt(s["e2"] / n))
            if self.n_tail:
                out["rms_error_tail"] = _per_output(np.sqrt(s["e2_tail"] / self.n_tail))
                out["max_abs_error_tail"] = _per_output(m["abs_e_tail"])
            else:  # stopped before the tail window: its last row
                out["rms_error_tail"] = _per_output(np.sqrt(self.last["e"] ** 2))
                out["max_abs_error_tail"] = _per_output(np.abs(self.last["e"]))
            out["iae"] = _per_output(s["abs_e"] * dt)
            out["ise"] = _per_output(s["e2"] * dt)
            out["max_abs_torque"] = _per_output(m["abs_u"])
            # u(0) is set by S(0) ≠ 0 and θ's S-dependent part (issue 12: 68 N·m in Example 1, |u| ≤ 15 from t = 2 s)
            out["max_abs_torque_after_first_step"] = _per_output(m["abs_u_after"]) if "abs_u_after" in m else None
            out["control_energy"] = _per_output(s["u2"] * dt)
            if "theta_norm" in m:
                out["theta_norm_max"] = _per_output(m["theta_norm"])
                out["theta_norm_final"] = _per_output(self.last["theta_norm"])
            if "zeta" in self.last:
                out["zeta_final"] = float(np.ravel(self.last["zeta"])[-1])
                out["nussbaum_max_abs"] = float(m["abs_N"])
            if "saturated" in s:
                out["saturated_fraction"] = _per_output(s["saturated"] / n)
            if "k0" in self.last:
                out["k0_final"] = _per_output(self.last["k0"])
        return out
