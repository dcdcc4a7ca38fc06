"""Step-response figures of a run whose reference is a step: overshoot, rise time, settling time per output.

Per output i the figures are those of the response y_i to the first step that changes y_di (from the level
``before`` to ``after`` at t_s), over [t_s, next step time) or to the end of the run. They are taken on the
plant's output y, so they include the smoothing of the reference itself (``reference.filter_order`` n,
``bandwidth`` a: y_d's own 10-90 % rise is (x₉₀ − x₁₀)/a with P_n(x) the Erlang CDF, 0.42 s for n = 3,
a = 10 rad/s). Like the other metrics they are taken chunk by chunk as the run goes (:func:`step_moments`).

- ``step_overshoot_pct``: 100 · max(0, max_t (y − after)/(after − before)), in % of the step height;
- ``step_rise_time``: from the first row with y at 10 % of the step to the first at 90 % (s);
- ``step_settling_time``: from t_s to the first row after which y stays within 2 % of the step height of
  ``after`` (s); NaN (null in metrics.json) when the response has not settled by the window's end, or
  never reached 90 % (rise time NaN). An output without a step gets NaN throughout.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from fuzzy_mujoco.jit import kernel

RISE_LOW, RISE_HIGH = 0.1, 0.9  # fractions of the step height: the 10-90 % rise time
SETTLING_BAND = 0.02  # ± fraction of the step height: the 2 % settling time


@dataclass(frozen=True)
class StepSpec:
    """The step of each output: ``start`` t_s (s), ``stop`` (s, the next step or inf), ``before`` and
    ``after`` levels (output units); arrays (p,), NaN where an output has no step."""

    start: np.ndarray
    stop: np.ndarray
    before: np.ndarray
    after: np.ndarray

    @classmethod
    def first_steps(cls, initial: np.ndarray, times: np.ndarray, heights: np.ndarray) -> StepSpec | None:
        """The first step of each output of a step reference from ``initial`` (p,) with height
        increments ``heights`` (J, p) at ``times`` (J,); None when no output steps."""
        y0 = np.asarray(initial, float)
        h = np.asarray(heights, float).reshape(len(times), y0.shape[0])
        nan = np.full(y0.shape, np.nan)
        start, stop, before, after = nan.copy(), nan.copy(), nan.copy(), nan.copy()
        for i in range(y0.shape[0]):
            moved = np.flatnonzero(h[:, i] != 0.0)
            if len(moved) == 0:
                continue
            j = int(moved[0])
            start[i] = times[j]
            stop[i] = times[j + 1] if j + 1 < len(times) else math.inf
            before[i] = y0[i] + float(np.sum(h[:j, i]))
            after[i] = before[i] + h[j, i]
        return None if np.all(np.isnan(start)) else cls(start, stop, before, after)


@kernel
def step_moments(t, y, start, stop, before, after, acc):
    """Take a chunk's rows into ``acc`` (5, p): per output, the first t at 10 % and at 90 % of the step,
    the largest (y − after)/height, the last t outside the 2 % band and the last t seen, over the rows
    with start ≤ t < stop. Rows of an output without a step (NaN start) are never in its window."""
    n, p = y.shape
    for i in range(p):
        h = after[i] - before[i]
        if not abs(h) > 0.0:
            continue
        for r in range(n):
            tr = t[r]
            if not (tr >= start[i] and tr < stop[i]):
                continue
            f = (y[r, i] - before[i]) / h
            if math.isnan(acc[0, i]) and f >= RISE_LOW:
                acc[0, i] = tr
            if math.isnan(acc[1, i]) and f >= RISE_HIGH:
                acc[1, i] = tr
            if f - 1.0 > acc[2, i]:
                acc[2, i] = f - 1.0
            if abs(f - 1.0) > SETTLING_BAND:
                acc[3, i] = tr
            acc[4, i] = tr


class StepTracker:
    """The step-response figures of one run, accumulated chunk by chunk."""

    def __init__(self, spec: StepSpec):
        self.spec = spec
        p = spec.start.shape[0]
        self.acc = np.full((5, p), np.nan)
        self.acc[2] = -np.inf

    def update(self, t: np.ndarray, y: np.ndarray) -> None:
        s = self.spec
        yy = np.asarray(y, dtype=float).reshape(len(t), -1)
        step_moments(
            np.ascontiguousarray(t, dtype=float), np.ascontiguousarray(yy), s.start, s.stop, s.before, s.after, self.acc
        )

    def result(self, dt: float) -> dict[str, Any]:
        """``step_overshoot_pct``, ``step_rise_time``, ``step_settling_time`` (lists, one per output)."""
        t10, t90, peak, last_out, last_seen = self.acc
        seen = ~np.isnan(last_seen)
        overshoot = np.where(seen, 100.0 * np.maximum(0.0, peak), np.nan)
        rise = t90 - t10
        settled = seen & ~np.isnan(t90) & (np.isnan(last_out) | (last_out < last_seen))
        since = np.where(np.isnan(last_out), self.spec.start, last_out + dt)
        settling = np.where(settled, since - self.spec.start, np.nan)
        return {
            "step_overshoot_pct": [float(v) for v in overshoot],
            "step_rise_time": [float(v) for v in rise],
            "step_settling_time": [float(v) for v in settling],
        }
