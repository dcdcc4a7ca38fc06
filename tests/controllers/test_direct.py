"""Controller 1 (direct, eq. 39) and the fuzzy controllers' keys: the torque by hand, positive keys, the step."""

from __future__ import annotations

import numpy as np
import pytest


def test_controller1_torque_is_eq39_by_hand():
    """u_i = θ_iᵀψ_i(x) + k1i S_i + k0i Sign(S_i), θ_i from Remark 3, ψ_i from the basis of x (eq. 39)."""
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.controllers.fuzzy_terms import build_basis
    from fuzzy_mujoco.sim.experiment import Experiment

    cfg = load_config(overrides=["controller.type=direct"])
    exp = Experiment.from_config(cfg)
    ctrl, c = exp.controller, cfg["controller"]
    rng = np.random.default_rng(7)
    ctrl.integrals = [rng.uniform(-3.0, 3.0, I.shape) for I in ctrl.integrals]
    t, x = 0.7, np.array([0.3, -0.4, 0.1, 0.7])
    obs = exp.tracker.observe(t, x.copy())
    a = c["adaptation"]
    want = np.zeros(2)
    for i in range(2):
        psi = build_basis(c["fuzzy"]["inputs"][i], c["fuzzy"]["universes"]).psi(x)
        S = obs.S[i]
        theta = (ctrl.integrals[i] + a["gamma1"][i] * S * psi) / (1.0 + a["gamma1"][i] * a["sigma"][i] * abs(S))
        want[i] = theta @ psi + c["k1"][i] * S + c["k0"][i] * np.sign(S)
    assert np.all(obs.S != 0.0)
    np.testing.assert_allclose(ctrl.torque(obs), want, rtol=1e-13, atol=1e-13)


@pytest.mark.parametrize("key", ["robust.eps", "robust.k", "lambda"])
def test_fuzzy_controller_positive_keys_refuse_zero(key):
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.errors import ConfigError

    with pytest.raises(ConfigError) as info:
        load_config(overrides=[f"controller.{key}=0"])
    assert info.value.key.startswith(f"controller.{key}")


def test_fuzzy_controllers_default_to_a_1_ms_step():
    from fuzzy_mujoco.config.loader import load_config

    for ctrl in ("direct", "indirect"):
        for plant in ("arm", "academic"):
            cfg = load_config(overrides=[f"controller.type={ctrl}", f"plant.type={plant}"])
            assert cfg["sim"]["timestep"] == 1e-3, (ctrl, plant)
