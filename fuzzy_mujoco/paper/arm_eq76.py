"""The two-link arm of Section 5.1, eq. (76): M(q) q̈ + C(q, q̇) q̇ + g(q) = u, once.

    M11 = a1 + 2 a3 cos q2 + 2 a4 sin q2,   M12 = M21 = a2 + a3 cos q2 + a4 sin q2,   M22 = a2,
    h = a3 sin q2 − a4 cos q2,              C = [[−h q̇2, −h (q̇1 + q̇2)], [h q̇1, 0]],
    g = 0 (the arm moves in a horizontal plane),

with a1 = I1 + m1 lc1² + Ie + me lce² + me l1², a2 = Ie + me lce², a3 = me l1 lce cos δe,
a4 = me l1 lce sin δe (kg·m²). Every user of these forms calls the helpers below: the plant's closed forms
(:mod:`fuzzy_mujoco.plants.arm`, which MuJoCo is held to), the sign report's G(x) = M(q)⁻¹ of eq. 77 and
the sliding-mode baseline's nominal model (:func:`fuzzy_mujoco.controllers.baselines_math.smc_stage`).

They are ``@helper`` functions (compiled into a stage) written with numpy's elementwise functions, so the
interpreted twin (:func:`fuzzy_mujoco.jit.interpreted`) also takes arrays of q2, q̇1, q̇2: one call gives
M(q) at every sampled state of a run (the sign report; a constant entry, M22 = a2, C22 = 0, g, stays a
number). Compiled, ``np.cos`` of a float is ``math.cos``.
``a`` is (a1, a2, a3, a4), any indexable of four numbers.
"""

from __future__ import annotations

import numpy as np

from fuzzy_mujoco.jit import helper


@helper
def a_eq76(m1, me, l1, lc1, lce, I1, Ie, delta_e):
    """(a1, a2, a3, a4) of eq. 76 (kg·m²) from the masses (kg), lengths (m), inertias (kg·m²), δe (rad)."""
    a1 = I1 + m1 * lc1**2 + Ie + me * lce**2 + me * l1**2
    a2 = Ie + me * lce**2
    a3 = me * l1 * lce * np.cos(delta_e)
    a4 = me * l1 * lce * np.sin(delta_e)
    return a1, a2, a3, a4


@helper
def M_eq76(a, q2):
    """(M11, M12, M22) of eq. 76 (kg·m², M21 = M12) at the elbow angle q2 (rad)."""
    c, s = np.cos(q2), np.sin(q2)
    return a[0] + 2.0 * a[2] * c + 2.0 * a[3] * s, a[1] + a[2] * c + a[3] * s, a[1]


@helper
def h_eq76(a, q2):
    """h = a3 sin q2 − a4 cos q2 of eq. 76 (kg·m²)."""
    return a[2] * np.sin(q2) - a[3] * np.cos(q2)


@helper
def C_eq76(a, q2, qd1, qd2):
    """(C11, C12, C21, C22) of eq. 76 (kg·m²/s): [[−h q̇2, −h (q̇1 + q̇2)], [h q̇1, 0]], q̇ in rad/s."""
    h = h_eq76(a, q2)
    return -h * qd2, -h * (qd1 + qd2), h * qd1, 0.0


@helper
def g_eq76(a, q2):
    """(g1, g2) of eq. 76 (N·m): zero, the arm moves in a horizontal plane (Section 5.1)."""
    return 0.0, 0.0
