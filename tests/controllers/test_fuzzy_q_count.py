"""The fuzzy controllers' running Q = ‖J_i‖² counts its updates from the exact sum it starts from.

The PI law keeps Q up to date from the active rules' changes and recomputes it exactly every
RECOMPUTE_EVERY updates (``cnt_q``: updates since the exact Q; fuzzy_mujoco/paper/adaptation_law.py).
Setting the integrals (``reset()`` at the start of a run, or assigning ``controller.integrals``) computes
Q exactly, so the count restarts at 0 there: a run of n < RECOMPUTE_EVERY updates leaves n.
"""

from __future__ import annotations

import numpy as np

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.paper.adaptation_law import RECOMPUTE_EVERY
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.sim.experiment import Experiment


def test_the_count_since_the_exact_q_starts_at_zero_and_counts_every_update():
    n = 40
    assert n < RECOMPUTE_EVERY
    cfg = load_config(overrides=["controller.type=direct", f"sim.duration={n * 1e-3}"])
    exp = Experiment.from_config(cfg)
    ctrl = exp.controller
    np.testing.assert_array_equal(ctrl.state.pi.cnt_q, [0, 0])
    res = run(cfg, engine="interpreted", experiment=exp)
    assert res.status == "completed", res.message
    np.testing.assert_array_equal(ctrl.state.pi.cnt_q, [n, n])
    values = [2.0 * np.asarray(I) for I in ctrl.integrals]
    ctrl.integrals = values  # an assignment computes Q exactly: the count restarts
    np.testing.assert_array_equal(ctrl.state.pi.cnt_q, [0, 0])
    for I, v in zip(ctrl.integrals, values):
        np.testing.assert_allclose(I, v, rtol=1e-15, atol=0)
        assert np.any(v != 0.0)
    ctrl.reset()
    np.testing.assert_array_equal(ctrl.state.pi.cnt_q, [0, 0])
