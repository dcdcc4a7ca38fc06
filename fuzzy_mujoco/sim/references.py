"""Desired trajectories y_d(t) with their derivatives, and external disturbances d(t): chain stages.

Section 5 tracks y_d1 = y_d2 = sin t and adds square waves of amplitude ±1 and period 2π s. Both are
pure functions of time, so a run is reproducible from its config alone. :func:`sinusoid_reference` and
:func:`disturbance` are the stages the loop calls; the classes below run them from Python.
"""

from __future__ import annotations

import math
from collections import namedtuple
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from fuzzy_mujoco.jit import helper, interpreted, stage

DISTURBANCE_KINDS = ("none", "square", "sinusoid")
REFERENCE_KINDS = ("sinusoid",)
DIST_NONE, DIST_SQUARE, DIST_SINUSOID = range(3)

ReferenceParams = namedtuple("ReferenceParams", "amplitude frequency phase offset rmax")
"""Per-output A_i (output units), ω_i (rad/s), φ_i (rad), c_i (output units); highest derivative."""
DisturbanceParams = namedtuple("DisturbanceParams", "kind amplitude period phase")
"""Code of :data:`DISTURBANCE_KINDS`; per-channel amplitude, period (s), phase."""


@helper
def ipow(w, m):
    """w**m for an integer m >= 0 by repeated multiplication: the same double compiled and interpreted
    (``**`` is a loop in numba but C ``pow`` in CPython, which may differ in the last bit for m >= 3)."""
    r = 1.0
    for _ in range(m):
        r *= w
    return r


@helper
def sinusoid_derivative(amplitude, w, arg, k):
    """d^k/dt^k of A sin(ωt + φ) at arg = ωt + φ: A ω^k sin(arg + kπ/2) (the Section 5 reference and every
    multisine term)."""
    return amplitude * ipow(w, k) * math.sin(arg + 0.5 * math.pi * k)


@stage
def sinusoid_reference(rp, t, yd):
    """y_di(t) = A_i sin(ω_i t + φ_i) + c_i: row k of ``yd`` is the k-th derivative A ω^k sin(ωt + φ + kπ/2)."""
    p = rp.amplitude.shape[0]
    for i in range(p):
        if (
            i > 0
            and rp.amplitude[i] == rp.amplitude[i - 1]
            and rp.frequency[i] == rp.frequency[i - 1]
            and rp.phase[i] == rp.phase[i - 1]
            and rp.offset[i] == rp.offset[i - 1]
        ):
            for k in range(rp.rmax + 1):  # the same sinusoid as output i-1 (the paper's y_d1 = y_d2 = sin t)
                yd[k, i] = yd[k, i - 1]
            continue
        A, w = rp.amplitude[i], rp.frequency[i]
        arg = w * t + rp.phase[i]
        for k in range(rp.rmax + 1):
            yd[k, i] = sinusoid_derivative(A, w, arg, k)
        yd[0, i] += rp.offset[i]


@helper
def square_wave(t, amplitude, period, phase=0.0):
    """+A over the first half of each period and -A over the second (Section 5: ±1, 2π s).

    ``phase`` is a fraction of a period by which the wave is advanced.
    """
    frac = (t / period + phase) % 1.0
    return amplitude if frac < 0.5 else -amplitude


@helper
def sine_wave(t, amplitude, period, phase):
    """A sin(2π t / T + φ), φ in radians."""
    return amplitude * math.sin(2.0 * math.pi * t / period + phase)


@stage
def disturbance(dp, t, d):
    """d_i(t) for every input channel i (``none``, ``square`` or ``sinusoid``)."""
    for i in range(d.shape[0]):
        if (
            i > 0
            and dp.amplitude[i] == dp.amplitude[i - 1]
            and dp.period[i] == dp.period[i - 1]
            and dp.phase[i] == dp.phase[i - 1]
        ):
            d[i] = d[i - 1]  # the same wave as channel i-1
        elif dp.kind == DIST_SQUARE:
            d[i] = square_wave(t, dp.amplitude[i], dp.period[i], dp.phase[i])
        elif dp.kind == DIST_SINUSOID:
            d[i] = sine_wave(t, dp.amplitude[i], dp.period[i], dp.phase[i])
        else:
            d[i] = 0.0


def reference_params(r: Mapping[str, Any], rmax: int) -> ReferenceParams:
    """The parameters of :func:`sinusoid_reference` from the ``reference`` section, derivatives 0..rmax."""
    a, f, ph, off = (np.asarray(r[k], float).copy() for k in ("amplitude", "frequency", "phase", "offset"))
    return ReferenceParams(a, f, ph, off, int(rmax))


def disturbance_params(d: Mapping[str, Any]) -> DisturbanceParams:
    """The parameters of :func:`disturbance` from a ``disturbance`` section of kind none, square or sinusoid."""
    a, T, ph = (np.asarray(d[k], float).copy() for k in ("amplitude", "period", "phase"))
    return DisturbanceParams(DISTURBANCE_KINDS.index(d["type"]), a, T, ph)


# ---- Python views of the stages (tests, plots) -------------------------------------------------------


def sinusoid_derivatives(
    t: float, order: int, amplitude: np.ndarray, frequency: np.ndarray, phase: np.ndarray, offset: np.ndarray
) -> np.ndarray:
    """Derivatives 0..order of A sin(ωt + φ) + c, shape (order + 1, p), by :func:`sinusoid_reference`."""
    a, w, ph, c = (np.asarray(v, float) for v in (amplitude, frequency, phase, offset))
    rp = ReferenceParams(a, w, ph, c, int(order))
    out = np.empty((order + 1, rp.amplitude.shape[0]))
    interpreted(sinusoid_reference)(rp, float(t), out)
    return out


@dataclass(frozen=True)
class SinusoidReference:
    """y_di(t) = A_i sin(ω_i t + φ_i) + c_i for each output i."""

    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    offset: np.ndarray

    def derivatives(self, t: float, order: int) -> np.ndarray:
        """y_d and its time derivatives up to ``order``, shape (order + 1, p)."""
        return sinusoid_derivatives(t, order, self.amplitude, self.frequency, self.phase, self.offset)


@dataclass(frozen=True)
class Disturbance:
    """External disturbance d(t), one entry per input channel, by :func:`disturbance`.

    ``kind`` is ``"none"``, ``"square"`` or ``"sinusoid"``; per-channel amplitude (N·m for the arm),
    period (s) and phase (a fraction of the period for ``square``, radians for ``sinusoid``).
    """

    kind: str
    amplitude: np.ndarray
    period: np.ndarray
    phase: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        if self.kind not in DISTURBANCE_KINDS:
            raise ValueError(f"unknown disturbance kind {self.kind!r}")
        dp = DisturbanceParams(
            DISTURBANCE_KINDS.index(self.kind),
            *(np.asarray(v, float) for v in (self.amplitude, self.period, self.phase)),
        )
        out = np.empty(dp.amplitude.shape[0])
        interpreted(disturbance)(dp, float(t), out)
        return out
