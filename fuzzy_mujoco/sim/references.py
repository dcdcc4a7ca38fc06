"""Desired trajectories y_d(t) with their derivatives, and external disturbances d(t).

Section 5 tracks y_d1 = y_d2 = sin t and adds square waves of amplitude ±1 and period 2π s.
Both are pure functions of time so a run is reproducible from its config alone.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class SinusoidReference:
    """y_di(t) = A_i sin(ω_i t + φ_i) + c_i for each output i.

    Parameters
    ----------
    amplitude, frequency, phase, offset
        Per-output A_i (output units), ω_i (rad/s), φ_i (rad) and c_i (output units).
    """

    amplitude: np.ndarray
    frequency: np.ndarray
    phase: np.ndarray
    offset: np.ndarray

    def derivatives(self, t: float, order: int) -> np.ndarray:
        """y_d and its time derivatives up to ``order``.

        Returns
        -------
        np.ndarray, shape (order + 1, p)
            Row k is d^k y_d / dt^k at ``t``; row ``r_i`` is the y_d^(r) of eq. 19.
        """
        return sinusoid_derivatives(t, order, self.amplitude, self.frequency, self.phase, self.offset)


def sinusoid_derivatives(
    t: float, order: int, amplitude: np.ndarray, frequency: np.ndarray, phase: np.ndarray, offset: np.ndarray
) -> np.ndarray:
    """Derivatives 0..order of A sin(ωt + φ) + c: the k-th is A ω^k sin(ωt + φ + kπ/2)."""
    out = np.empty((order + 1, amplitude.shape[0]))
    arg = frequency * t + phase
    for k in range(order + 1):
        out[k] = amplitude * frequency**k * np.sin(arg + 0.5 * math.pi * k)
    out[0] += offset
    return out


def square_wave(t: float, amplitude: float, period: float, phase: float = 0.0) -> float:
    """+A over the first half of each period and -A over the second (Section 5: ±1, 2π s).

    ``phase`` is a fraction of a period by which the wave is advanced.
    """
    frac = (t / period + phase) % 1.0
    return amplitude if frac < 0.5 else -amplitude


@dataclass(frozen=True)
class Disturbance:
    """External disturbance d(t), one entry per input channel.

    Parameters
    ----------
    kind
        ``"none"``, ``"square"`` or ``"sinusoid"``.
    amplitude, period, phase
        Per-channel amplitude (N·m for the arm), period (s) and phase (a fraction of the
        period for ``square``, radians for ``sinusoid``).
    """

    kind: str
    amplitude: np.ndarray
    period: np.ndarray
    phase: np.ndarray

    def __call__(self, t: float) -> np.ndarray:
        p = self.amplitude.shape[0]
        if self.kind == "none":
            return np.zeros(p)
        if self.kind == "square":
            return np.array(
                [square_wave(t, self.amplitude[i], self.period[i], self.phase[i]) for i in range(p)]
            )
        if self.kind == "sinusoid":
            return self.amplitude * np.sin(2.0 * math.pi * t / self.period + self.phase)
        raise ValueError(f"unknown disturbance kind {self.kind!r}")


DISTURBANCE_KINDS = ("none", "square", "sinusoid")
REFERENCE_KINDS = ("sinusoid",)
