"""Eq. 76's M, h, C, g (``paper/arm_eq76.py``) and eq. 79's G(x), against the paper's expressions worked
by hand for Section 5.1's arm, and every user of them (the plant's closed forms, the sign report's batch,
SMC) against the same numbers."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_mujoco.controllers.baselines_math import make_smc, smc_stage
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.academic_eq79 import F_eq79, G_eq79
from fuzzy_mujoco.paper.arm_eq76 import C_eq76, M_eq76, a_eq76, g_eq76, h_eq76
from fuzzy_mujoco.plants.academic import AcademicPlant
from fuzzy_mujoco.plants.arm import ArmParams, ArmPlant, arm_coefficients, arm_coriolis_matrix, arm_mass_matrix

R3 = math.sqrt(3.0)
# Section 5.1: m1 = 1, me = 2, l1 = 1, lc1 = 0.5, lce = 0.6, I1 = 0.12, Ie = 0.25, δe = 30°
A1 = 0.12 + 1.0 * 0.25 + 0.25 + 2.0 * 0.36 + 2.0 * 1.0  # I1 + m1 lc1² + Ie + me lce² + me l1² = 3.34
A2 = 0.25 + 2.0 * 0.36  # Ie + me lce² = 0.97
A3 = 2.0 * 1.0 * 0.6 * R3 / 2  # me l1 lce cos 30° = 0.6√3
A4 = 2.0 * 1.0 * 0.6 / 2  # me l1 lce sin 30° = 0.6
# (q2, cos q2, sin q2) at angles whose sine and cosine are known exactly
ANGLES = [(0.0, 1.0, 0.0), (math.pi / 2, 0.0, 1.0), (math.pi / 6, R3 / 2, 0.5), (-2 * math.pi / 3, -0.5, -R3 / 2)]


def _M_by_hand(c, s):
    return np.array([[A1 + 2 * A3 * c + 2 * A4 * s, A2 + A3 * c + A4 * s], [A2 + A3 * c + A4 * s, A2]])


def test_coefficients_are_section_5_1s():
    p = ArmParams()
    a = (A1, A2, A3, A4)
    np.testing.assert_allclose(arm_coefficients(p), a, rtol=1e-15)
    np.testing.assert_allclose(a_eq76(p.m1, p.me, p.l1, p.lc1, p.lce, p.I1, p.Ie, p.delta_e), a, rtol=1e-15)


@pytest.mark.parametrize("q2,c,s", ANGLES)
def test_M_h_C_g_are_the_paper_expressions(q2, c, s):
    a = np.array([A1, A2, A3, A4])
    want_M = _M_by_hand(c, s)
    h = A3 * s - A4 * c
    qd1, qd2 = 0.7, -1.3
    want_C = np.array([[-h * qd2, -h * (qd1 + qd2)], [h * qd1, 0.0]])
    for fn in (lambda f: f, interpreted):  # compiled and the interpreted twin: the same source
        m11, m12, m22 = fn(M_eq76)(a, q2)
        np.testing.assert_allclose([[m11, m12], [m12, m22]], want_M, rtol=1e-14, atol=1e-14)
        assert fn(h_eq76)(a, q2) == pytest.approx(h, rel=1e-14, abs=1e-14)
        np.testing.assert_allclose(np.reshape(fn(C_eq76)(a, q2, qd1, qd2), (2, 2)), want_C, rtol=1e-14, atol=1e-14)
        assert fn(g_eq76)(a, q2) == (0.0, 0.0)  # a horizontal plane: no gravity
    q = np.array([0.4, q2])
    np.testing.assert_allclose(arm_mass_matrix(q, ArmParams()), want_M, rtol=1e-14, atol=1e-14)
    np.testing.assert_allclose(arm_coriolis_matrix(q, np.array([qd1, qd2]), ArmParams()), want_C, atol=1e-14)


def test_the_sign_reports_batch_is_M_inverse_at_every_row():
    plant = ArmPlant(ArmPlant.PARAM_DEFAULTS, -1, 1e-3, "Euler")
    xs = np.array([[0.1, 0.0, q2, 0.0] for q2, _, _ in ANGLES])
    want = np.array([-np.linalg.inv(_M_by_hand(c, s)) for _, c, s in ANGLES])  # control direction -1
    np.testing.assert_allclose(plant.gain_matrices(xs), want, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(plant.gain_matrices(xs), [plant.gain_matrix(x) for x in xs], rtol=1e-13, atol=1e-15)


def test_smc_uses_eq76_on_its_nominal_coefficients():
    p = ArmParams()
    lam, k, phi = np.array([5.0, 4.0]), np.array([3.0, 2.0]), np.array([0.05, 0.1])
    law = make_smc(p, lam, k, phi, -1.0)
    q, qd = np.array([0.2, math.pi / 6]), np.array([0.7, -1.3])
    ref = np.array([[0.5, 0.1], [0.3, -0.2], [1.0, -2.0]])
    e, ed = ref[0] - q, ref[1] - qd
    vr, ar = ref[1] + lam * e, ref[2] + lam * ed
    h = A3 * 0.5 - A4 * R3 / 2
    C = np.array([[-h * qd[1], -h * (qd[0] + qd[1])], [h * qd[0], 0.0]])
    want = -(_M_by_hand(R3 / 2, 0.5) @ ar + C @ vr + k * np.clip((ed + lam * e) / phi, -1.0, 1.0))
    for fn in (smc_stage, interpreted(smc_stage)):
        out = np.empty(2)
        fn(law, q, qd, ref, out)
        np.testing.assert_allclose(out, want, rtol=1e-13)


def test_eq79_G_by_hand_and_its_batch():
    xs = np.array([[0.0, 0.3, 0.0, 1.0], [math.pi, -1.0, 2.0, 0.0], [math.pi / 2, 0.0, -1.0, 5.0]])
    want = np.array([[[4.0, 1.0], [-1.0, 1.0]], [[2.0, 5.0], [-1.0, 5.0]], [[3.0, 2.0], [-1.0, 2.0]]])
    for x, w in zip(xs, want):
        np.testing.assert_allclose(np.reshape(G_eq79(x), (2, 2)), w, atol=1e-15)
    plant = AcademicPlant({}, -1, 1e-3, "Euler")
    np.testing.assert_allclose(plant.gain_matrices(xs), -want, atol=1e-15)
    np.testing.assert_array_equal(plant.gain_matrices(xs), [plant.gain_matrix(x) for x in xs])


def test_eq79_F_by_hand():
    # eq. (79): F(x) = (x21 - 0.3 sin(x11 x12) + x12^2, x22^2 + x11 + x12^2), at states chosen so each term
    # (and its sign) shows: sin(pi/2) = 1, sin(-pi/2) = -1
    xs = [(1.0, math.pi / 2, 2.0, 3.0), (-1.0, math.pi / 2, -0.5, -2.0), (0.0, 0.0, 0.0, 0.0)]
    want = [
        (2.0 - 0.3 + math.pi**2 / 4, 9.0 + 1.0 + math.pi**2 / 4),
        (-0.5 + 0.3 + math.pi**2 / 4, 4.0 - 1.0 + math.pi**2 / 4),
        (0.0, 0.0),
    ]
    for fn in (F_eq79, interpreted(F_eq79)):
        for x, w in zip(xs, want):
            np.testing.assert_allclose(fn(np.array(x)), w, rtol=1e-14, atol=1e-15)
