"""Filtered error (eq. 5-14, 27), references and disturbances against closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_mujoco.controllers import PlantInfo
from fuzzy_mujoco.paper.filtered_error import derivative_coefficients, filter_coefficients
from fuzzy_mujoco.sim.experiment import Tracker
from fuzzy_mujoco.sim.references import Disturbance, SinusoidReference, sinusoid_derivatives, square_wave


@pytest.mark.parametrize("r", [1, 2, 3, 4, 5])
def test_filter_polynomial_has_all_roots_at_minus_lambda(r):
    lam = 1.7
    c = filter_coefficients(lam, r)
    assert c[-1] == 1.0
    # (s + λ)^(r-1) expanded: coefficients of s^0..s^(r-1)
    expected = np.poly1d([1.0, lam]) ** (r - 1) if r > 1 else np.poly1d([1.0])
    np.testing.assert_allclose(c, expected.coeffs[::-1], rtol=1e-14)


def test_r2_filtered_error_is_lambda_e_plus_edot():
    lam = 2.0
    np.testing.assert_array_equal(filter_coefficients(lam, 2), [2.0, 1.0])  # eq. 6: S = λe + ė
    np.testing.assert_array_equal(derivative_coefficients(lam, 2), [0.0, 2.0])  # eq. 14: C_r = [0, λ]


def test_eq6_middle_terms_for_r3():
    # eq. 6 for r = 3: S = λ² e + 2λ ė + ë
    np.testing.assert_allclose(filter_coefficients(3.0, 3), [9.0, 6.0, 1.0])
    np.testing.assert_allclose(derivative_coefficients(3.0, 3), [0.0, 9.0, 6.0])


def test_derivative_coefficients_make_S_dot_consistent():
    # Ṡ = C_rᵀE + e^(r) (eq. 13) on e(t) = exp(-t) sin(3t), whose k-th derivative is
    # Im((-1 + 3i)^k exp((-1 + 3i) t)); S(t) = C_iᵀE_i(t) is differentiated term by term.
    lam, t = 1.3, 0.7
    a = complex(-1.0, 3.0)
    for r in (2, 3, 4):
        E = np.array([(a**k * np.exp(a * t)).imag for k in range(r + 1)])
        c, cr = filter_coefficients(lam, r), derivative_coefficients(lam, r)
        S_dot = c @ E[1 : r + 1]
        np.testing.assert_allclose(cr @ E[:r] + E[r], S_dot, rtol=1e-13)


def test_sinusoid_derivatives_closed_form():
    A, w, ph, c = np.array([1.5, 0.3]), np.array([2.0, 0.5]), np.array([0.1, -1.0]), np.array([0.2, 0.0])
    t = 1.234
    out = sinusoid_derivatives(t, 3, A, w, ph, c)
    np.testing.assert_allclose(out[0], A * np.sin(w * t + ph) + c)
    np.testing.assert_allclose(out[1], A * w * np.cos(w * t + ph))
    np.testing.assert_allclose(out[2], -A * w**2 * np.sin(w * t + ph))
    np.testing.assert_allclose(out[3], -A * w**3 * np.cos(w * t + ph))


def test_square_wave_amplitude_period_and_mean():
    T = 2 * math.pi
    ts = np.linspace(0, 4 * T, 40001)[:-1]
    vals = np.array([square_wave(t, 1.0, T) for t in ts])
    assert set(np.unique(vals)) == {-1.0, 1.0}
    assert square_wave(0.1, 1.0, T) == 1.0 and square_wave(T / 2 + 0.1, 1.0, T) == -1.0
    assert abs(vals.mean()) < 1e-3
    d = Disturbance("square", np.array([1.0, 2.0]), np.array([T, T]), np.zeros(2))
    np.testing.assert_array_equal(d(T / 2 + 0.1), [-1.0, -2.0])
    assert np.all(Disturbance("none", np.ones(2), np.ones(2), np.zeros(2))(3.0) == 0)
    ds = Disturbance("sinusoid", np.array([1.0, 1.0]), np.array([T, 1.0]), np.zeros(2))
    np.testing.assert_allclose(ds(0.25), [math.sin(0.25), math.sin(2 * math.pi * 0.25)])


def test_tracker_builds_observation_from_state():
    info = PlantInfo(p=2, degrees=(2, 2), state_names=("q1", "qd1", "q2", "qd2"))
    ref = SinusoidReference(np.ones(2), np.ones(2), np.zeros(2), np.zeros(2))
    tr = Tracker(info, np.array([2.0, 3.0]), ref)
    t, x = 0.4, np.array([0.1, -0.2, 0.3, 0.5])
    obs = tr.observe(t, x)
    e = np.array([math.sin(t) - 0.1, math.sin(t) - 0.3])
    ed = np.array([math.cos(t) + 0.2, math.cos(t) - 0.5])
    np.testing.assert_allclose(obs.e, e)
    np.testing.assert_allclose(obs.e_dot, ed)
    np.testing.assert_allclose(obs.S, [2 * e[0] + ed[0], 3 * e[1] + ed[1]])  # eq. 6
    np.testing.assert_allclose(obs.v, [2 * ed[0] - math.sin(t), 3 * ed[1] - math.sin(t)])  # eq. 27
