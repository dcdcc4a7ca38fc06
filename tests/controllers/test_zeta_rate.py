"""Controller 3's ζ̇ (eq. 69) and its two opt-in modifications, by hand (controllers/nussbaum.zeta_rate).

With B_i the bracket of eq. 67 and r = ±1 (Table 1): ``none`` ζ̇ = r·Σ S_i B_i; ``dead_zone``
ζ̇ = r·Σ S_Δ,i B_i with S_Δ = S − δ·sat(S/δ); ``leakage`` ζ̇ = r·Σ S_i B_i − σ_ζ(ζ − ζ0), which pulls ζ
back towards ζ0 (docs/controller3_long_horizon.md).
"""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.controllers.nussbaum import (
    ZMOD_DEAD_ZONE,
    ZMOD_LEAKAGE,
    ZMOD_NONE,
    NussbaumParams,
    zeta_rate,
)
from fuzzy_mujoco.jit import interpreted

S = np.array([0.3, -0.2])  # the filtered errors S_1, S_2, at sig[s_off:]
B = np.array([2.0, 5.0])


def _params(mod: int, rate_sign: float = 1.0, width: float = 0.0, leak: float = 0.0, zeta0: float = 0.0):
    return NussbaumParams(None, 0, 1.0, rate_sign, mod, width, leak, zeta0, 1)


def _rate(cp, zeta: float) -> float:
    sig = np.concatenate([[99.0], S])  # s_off = 1: the first entry is not an S
    return float(interpreted(zeta_rate)(cp, sig, B, zeta))


@pytest.mark.parametrize("r", [1.0, -1.0])
def test_none_is_eq69(r):
    assert _rate(_params(ZMOD_NONE, r), zeta=4.0) == pytest.approx(r * (0.3 * 2.0 - 0.2 * 5.0))


def test_leakage_pulls_zeta_back_to_zeta0():
    sigma, z0 = 0.5, 1.0
    cp = _params(ZMOD_LEAKAGE, leak=sigma, zeta0=z0)
    eq69 = 0.3 * 2.0 - 0.2 * 5.0
    assert _rate(cp, zeta=4.0) == pytest.approx(eq69 - sigma * (4.0 - z0))  # above ζ0: pulled down
    assert _rate(cp, zeta=-2.0) == pytest.approx(eq69 - sigma * (-2.0 - z0))  # below ζ0: pulled up
    assert _rate(cp, zeta=z0) == pytest.approx(eq69)


def test_dead_zone_shrinks_each_S_by_delta_and_is_zero_inside():
    cp = _params(ZMOD_DEAD_ZONE, width=0.25)
    assert _rate(cp, zeta=4.0) == pytest.approx((0.3 - 0.25) * 2.0 + 0.0 * 5.0)  # |S_2| = 0.2 <= δ
    assert _rate(_params(ZMOD_DEAD_ZONE, width=0.35), zeta=4.0) == 0.0
