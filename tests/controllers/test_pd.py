"""The PD baseline (controllers/pd.py): u = kp e + kd ė by hand."""

from __future__ import annotations

import numpy as np


def test_pd_torque_is_kp_e_plus_kd_edot_by_hand():
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.sim.experiment import Experiment

    cfg = load_config(overrides=["controller.type=pd", "controller.kp=[30, 40]", "controller.kd=[5, 6]"])
    exp = Experiment.from_config(cfg)
    obs = exp.tracker.observe(0.7, np.array([0.3, -0.4, 0.1, 0.7]))
    np.testing.assert_allclose(exp.controller.torque(obs), [30, 40] * obs.e + np.array([5, 6]) * obs.e_dot, rtol=1e-14)
    assert np.all(obs.e != 0.0) and np.all(obs.e_dot != 0.0)
