"""PD (``controller.type: pd``) on short runs: u = K_p e + K_d ė with the documented defaults K_p = 100,
K_d = 20, and the logged S = ė + λe (eq. 7, r = 2) with its default λ = 2; its gains' rules."""

from __future__ import annotations

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.errors import ConfigError

SHORT = {"sim.duration": 0.02, "sim.engine": "interpreted"}


def test_pd_uses_its_documented_default_gains_and_lambda():
    s = fm.run(None, {**SHORT, "controller.type": "pd"}).series
    np.testing.assert_allclose(s["u"], 100.0 * s["e"] + 20.0 * s["e_dot"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(s["S"], s["e_dot"] + 2.0 * s["e"], rtol=0, atol=1e-15)


@pytest.mark.parametrize("key", ["kp", "kd", "lambda"])
def test_pd_refuses_a_negative_gain_naming_the_key(key):
    with pytest.raises(ConfigError, match=rf"controller\.{key}"):
        fm.run(None, {**SHORT, "controller.type": "pd", f"controller.{key}": [-1.0, 1.0]})


def test_pd_accepts_zero_gains_a_pure_p_or_d_law():
    s = fm.run(None, {**SHORT, "controller.type": "pd", "controller.kd": [0.0, 0.0]}).series
    np.testing.assert_allclose(s["u"], 100.0 * s["e"], rtol=0, atol=1e-12)
