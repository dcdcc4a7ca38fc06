"""The Section 5 waves of sim/references.py: the square wave's and the sinusoid's phase, in closed form."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_mujoco.sim.disturbances import disturbance_sum, make_disturbance
from fuzzy_mujoco.sim.references import DISTURBANCE_KINDS, Disturbance, DisturbanceParams, disturbance, square_wave

# T = 4 s, phase 0.25 period: the wave is +A while (t/T + 0.25) mod 1 < 0.5, i.e. on [0, 1) and [3, 5) s,
# and -A on [1, 3) s. With the phase subtracted it would be -A on [0, 1) s and +A on [1, 3) s.
SQUARE_POINTS = [(0.5, 1.0), (0.99, 1.0), (1.01, -1.0), (2.5, -1.0), (2.99, -1.0), (3.01, 1.0), (4.5, 1.0), (5.5, -1.0)]


@pytest.mark.parametrize("fn", [square_wave, square_wave.py_func], ids=["compiled", "interpreted"])
def test_square_wave_phase_is_added_closed_form(fn):
    for t, sign in SQUARE_POINTS:
        assert fn(t, 2.0, 4.0, 0.25) == 2.0 * sign, t


def test_disturbance_stages_phase_is_added_closed_form():
    """The same closed form through Disturbance, the ``disturbance`` stage and ``disturbance_sum``."""
    dist = Disturbance("square", np.array([2.0, 1.0]), np.array([4.0, 4.0]), np.array([0.25, 0.0]))
    dp = DisturbanceParams(
        DISTURBANCE_KINDS.index("square"), np.array([2.0, 1.0]), np.array([4.0, 4.0]), np.array([0.25, 0.0])
    )
    ds = make_disturbance({"type": "square", "amplitude": [2.0, 1.0], "period": [4.0, 4.0], "phase": [0.25, 0.0]}, 2)
    for t, sign in SQUARE_POINTS:
        zero_phase = 1.0 if (t / 4.0) % 1.0 < 0.5 else -1.0
        want = [2.0 * sign, zero_phase]
        d1, d2 = np.empty(2), np.empty(2)
        disturbance(dp, t, d1)
        disturbance_sum(ds, t, d2)
        for got in (dist(t), d1, d2):
            np.testing.assert_array_equal(got, want, err_msg=f"t = {t}")


def test_sinusoid_disturbance_phase_closed_form():
    """``sinusoid``: A sin(2π t / T + φ), φ in radians; at t = 0 it is A sin φ."""
    ds = make_disturbance(
        {"type": "sinusoid", "amplitude": [2.0, 1.0], "period": [4.0, 4.0], "phase": [math.pi / 2, -math.pi / 6]}, 2
    )
    for t in (0.0, 0.3, 1.0, 2.7):
        out = np.empty(2)
        disturbance_sum(ds, t, out)
        np.testing.assert_allclose(
            out, [2.0 * math.cos(math.pi * t / 2), math.sin(math.pi * t / 2 - math.pi / 6)], rtol=1e-14, atol=1e-15
        )
    out = np.empty(2)
    disturbance_sum(ds, 0.0, out)
    np.testing.assert_allclose(out, [2.0, -0.5], rtol=1e-14)
