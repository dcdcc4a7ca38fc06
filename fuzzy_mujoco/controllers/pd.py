"""The fixed-gain baseline: the PD law on the tracking error, u = K_p e + K_d ė (``controller.type: pd``).

What a practitioner would try first: no model, no adaptation, no knowledge of the disturbance. It shows
how much of the fuzzy controllers' tracking comes from adaptation and how much from feedback alone.
On the arm, the Section 5 disturbance (±1 N·m) and the unmodelled inertia and Coriolis terms act on the
error through the closed loop ``M ë + K_d ė + K_p e = Δ``, so the error does not vanish: it is of the
order of sup|Δ| / K_p (measured, not a guarantee). On the academic plant u enters through G(x), so the
same gains mean different loop gains along the trajectory.

Config keys (below ``controller.``), *per output* (a number or one per output):

``kp``
    K_p, N·m/rad on the arm (plant units on the academic plant); default 100.
``kd``
    K_d, N·m·s/rad on the arm; default 20.
``lambda``
    λ_i of S (eq. 7); only the logged S uses it, the law does not.

It is also the smallest controller on the plugin interface of :mod:`fuzzy_mujoco.controllers.controller`
(a torque stage, no adaptive state, no diagnostics); ``examples/custom_controller/`` is the same shape as a
third-party package. The other baselines are :mod:`~fuzzy_mujoco.controllers.computed_torque` (the
model-based oracle) and :mod:`~fuzzy_mujoco.controllers.smc` (sliding mode with a known bound).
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
PDParams.__doc__ = """Parameters of :func:`pd_torque`: K_p, K_d (p,) and the indices of e_1 and ė_1 in the signals."""


@stage
def pd_torque(cp, cs, t, sig, u, diag):
    """u_i = kp_i e_i + kd_i ė_i."""
    for i in range(u.shape[0]):
        u[i] = cp.kp[i] * sig[cp.e_off + i] + cp.kd[i] * sig[cp.ed_off + i]


@register_controller
class PDController(Controller):
    """u_i = kp_i e_i + kd_i ė_i (N·m for the arm); no adaptive state (keys: the module docstring)."""

    name = "pd"
    DEFAULTS = {"lambda": Vec(2.0), "kp": Vec(100.0), "kd": Vec(20.0)}
    CONSTRAINTS = {"lambda": "positive", "kp": "nonnegative", "kd": "nonnegative"}

    def build(self) -> ControllerStages:
        info, sec = self.info, self.section
        params = PDParams(
            np.array(sec.kp),
            np.array(sec.kd),
            info.signal_index("e", 0),
            info.signal_index("e_dot", 0),
        )
        return ControllerStages(pd_torque, no_advance, params, np.zeros(1), ())
