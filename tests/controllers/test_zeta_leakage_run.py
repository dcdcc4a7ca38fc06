"""Controller 3 with ``nussbaum.modification: leakage`` in a run: the logged ζ̇ is eq. 69's r·Σ S_i B_i
less σ_ζ(ζ − ζ0), at every step.

B_i is read back from the logged torque, u_i = N(ζ)·(±B_i) (eq. 67 / 70, Table 1's sign), so the check
needs no internals: the series S, u, ζ, N and ζ̇ of one short run, and the config's σ_ζ and ζ0.
"""

from __future__ import annotations

import numpy as np

import fuzzy_mujoco as fm
from fuzzy_mujoco.controllers.nussbaum import TABLE_1


def test_the_logged_zeta_rate_is_eq69_less_the_leak_at_every_step():
    sigma, zeta0, choice = 50.0, 1.0, 1
    r = fm.run(
        "paper/ex1_controller3",
        {
            "controller.nussbaum.modification": "leakage",
            "controller.nussbaum.leakage_rate": sigma,
            "controller.nussbaum.zeta0": zeta0,
            "controller.nussbaum.choice": choice,
            "sim.duration": 0.01,
            "sim.engine": "interpreted",
        },
    )
    s = r.series
    u_sign, rate_sign = TABLE_1[choice]
    B = s["u"] / (s["N"][:, None] * u_sign)
    leak = sigma * (s["zeta"] - zeta0)
    assert np.abs(leak[1:]).min() > 1e-6  # ζ has left ζ0, so the leak term is there to be checked
    expected = rate_sign * np.sum(s["S"] * B, axis=1) - leak
    np.testing.assert_allclose(s["zeta_dot"], expected, rtol=1e-9, atol=1e-12)
