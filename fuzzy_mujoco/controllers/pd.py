"""A fixed-gain baseline: the PD law on the tracking error, u = Kp e + Kd ė.

It is also the smallest controller on the plugin interface of :mod:`fuzzy_mujoco.controllers.controller`
(a torque stage, no adaptive state); ``examples/custom_controller/`` is the same shape as a third-party
package.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from fuzzy_mujoco.controllers.controller import (
    Controller,
    ControllerStages,
    no_advance,
    register_controller,
)
from fuzzy_mujoco.controllers.fuzzy_terms import Vec
from fuzzy_mujoco.jit import stage

PDParams = namedtuple("PDParams", "kp kd e_off ed_off")


@stage
def pd_torque(cp, cs, t, sig, u, diag):
    """u_i = kp_i e_i + kd_i ė_i."""
    for i in range(u.shape[0]):
        u[i] = cp.kp[i] * sig[cp.e_off + i] + cp.kd[i] * sig[cp.ed_off + i]


@register_controller
class PDController(Controller):
    """u_i = kp_i e_i + kd_i ė_i (N·m for the arm); no adaptive state."""

    name = "pd"
    DEFAULTS = {"lambda": Vec(2.0), "kp": Vec(100.0), "kd": Vec(20.0)}
    CONSTRAINTS = {"lambda": "positive", "kp": "nonnegative", "kd": "nonnegative"}
    RECOMMENDED_TIMESTEP = {"arm": 1e-3, "academic": 1e-3}
    MAX_STABLE_TIMESTEP = {"arm": None, "academic": None}

    def build(self) -> ControllerStages:
        info = self.info
        params = PDParams(np.asarray(self.cfg["kp"], float), np.asarray(self.cfg["kd"], float),
                          info.signal_index("e", 0), info.signal_index("e_dot", 0))
        return ControllerStages(pd_torque, no_advance, params, np.zeros(1), ())
