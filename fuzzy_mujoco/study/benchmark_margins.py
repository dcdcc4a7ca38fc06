"""Margins by bisection: one :class:`Margin` per controller and axis, advanced by :func:`next_value` and
:func:`record`; :func:`decided` says when the seeds run so far settle a value.

The margin is the largest value (``fewer_is_harder`` axes: the smallest) at which at least ``seeds.pass``
of the n seeds track. Both ends are tried first (the easy end failing, or the hard end holding, ends the
search with a bound); then the geometric midpoint (the integer one for bits; on the fine physics grid for
delay and control period) until ``hi/lo <= 1.05`` or the two values are one grid step apart. It assumes
tracking fails once along an axis; a value is tried once.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

from fuzzy_mujoco.study.conditions import Library

RATIO_TOL = 1.05  # bisection stops when hi/lo <= this (5 %)


@dataclass
class Margin:
    """One bisection: the axis, the bracket (``good`` holds, ``bad`` does not) and every value's k of n."""

    controller: str
    axis: dict[str, Any]
    good: float | None = None
    bad: float | None = None
    tried: dict[str, list[int]] = field(default_factory=dict)  # repr(value) → [k tracking, n]
    done: bool = False

    @property
    def harder_down(self) -> bool:
        return bool(self.axis.get("fewer_is_harder"))

    @property
    def easy(self) -> float:
        return float(self.axis["hi"] if self.harder_down else self.axis["lo"])

    @property
    def hard(self) -> float:
        return float(self.axis["lo"] if self.harder_down else self.axis["hi"])

    def to_row(self) -> dict[str, Any]:
        """``margin``: the value that holds (None: not even the easy end); ``bound``: ``>=``/``<=`` when
        the hard end holds (the margin is beyond the searched range), ``<`` when the easy end fails."""
        bound = ""
        if self.good is None:
            bound = "fails at easiest"
        elif self.bad is None:
            bound = "holds at hardest"
        return {
            "controller": self.controller,
            "axis": self.axis["name"],
            "unit": self.axis.get("unit", ""),
            "margin": self.good,
            "fails_at": self.bad,
            "bound": bound,
            "evaluations": len(self.tried),
        }


def _snap(m: Margin, v: float, lib: Library) -> float:
    if m.axis.get("integer"):
        return float(round(v))
    if m.axis["name"] in ("actuator_delay", "control_period"):
        return max(lib.fine_step, round(v / lib.fine_step) * lib.fine_step)
    return float(v)


def next_value(m: Margin, lib: Library) -> float | None:
    """The next value to try, or None when the bracket is converged (the margin is ``m.good``)."""
    if m.done:
        return None
    if repr(m.easy) not in m.tried:
        return m.easy
    if m.good is None:
        return None
    if repr(m.hard) not in m.tried:
        return m.hard
    if m.bad is None:
        return None
    lo, hi = sorted((m.good, m.bad))
    if m.axis.get("integer"):
        if hi - lo <= 1:
            return None
        return float((lo + hi) // 2)
    if hi / lo <= RATIO_TOL:
        return None
    mid = _snap(m, math.sqrt(lo * hi), lib)
    return None if mid in (lo, hi) else mid


def record(m: Margin, value: float, k: int, n: int, passing: int) -> None:
    """Enter a value's verdict (k of n seeds track) and narrow the bracket."""
    m.tried[repr(value)] = [k, n]
    if k >= passing:
        m.good = value
    else:
        m.bad = value
        if value == m.easy:
            m.good = None


def decided(k: int, done: int, n: int, passing: int) -> bool | None:
    """Whether a value holds (at least ``passing`` of ``n`` seeds track) after ``done`` seeds with ``k``
    tracking: True, False, or None while the remaining seeds could still decide it."""
    if k >= passing:
        return True
    if (done - k) > n - passing:
        return False
    return None
