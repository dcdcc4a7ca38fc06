"""``arm_F_G`` computes eq. 76's coefficients once: F and G are, bit for bit, those of the closed forms
``arm_mass_matrix`` and ``arm_bias`` (each of which computes them again)."""

from __future__ import annotations

import numpy as np

from fuzzy_mujoco.plants.arm import ArmParams, arm_bias, arm_F_G, arm_mass_matrix


def test_F_and_G_are_those_of_the_mass_matrix_and_the_bias():
    rng = np.random.default_rng(3)
    for _ in range(40):
        p = ArmParams(*(float(v) for v in rng.uniform(0.1, 3.0, 7)), delta_e_deg=float(rng.uniform(-180, 180)))
        x = rng.uniform(-4, 4, 4)
        q, qd = x[[0, 2]], x[[1, 3]]
        G = np.linalg.inv(arm_mass_matrix(q, p))
        G = 0.5 * (G + G.T)
        F = -G @ arm_bias(q, qd, p)
        got_F, got_G = arm_F_G(x, p)
        assert got_F.tobytes() == F.tobytes() and got_G.tobytes() == G.tobytes()
