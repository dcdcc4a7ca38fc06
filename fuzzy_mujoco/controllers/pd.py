"""A minimal example plugin: a PD law on the tracking error, u = Kp e + Kd ė.

It is the template for third-party controllers: subclass :class:`Controller`, give it a
``name`` and ``DEFAULTS``, implement ``torque`` (read-only) and, if it has state, ``advance``.
Register it with ``@register_controller`` in your own package or through the entry-point
group ``fuzzy_mujoco.controllers`` in your ``pyproject.toml``.
"""

from __future__ import annotations

import numpy as np

from fuzzy_mujoco.controllers.controller import Controller, Observation, register_controller
from fuzzy_mujoco.controllers.fuzzy_terms import Vec


@register_controller
class PDController(Controller):
    """u_i = kp_i e_i + kd_i ė_i (N·m for the arm); no adaptive state."""

    name = "pd"
    DEFAULTS = {"lambda": Vec(2.0), "kp": Vec(100.0), "kd": Vec(20.0)}
    CONSTRAINTS = {"lambda": "positive", "kp": "nonnegative", "kd": "nonnegative"}

    def __init__(self, cfg, info):
        super().__init__(cfg, info)
        self.kp = np.asarray(cfg["kp"], float)
        self.kd = np.asarray(cfg["kd"], float)

    def torque(self, obs: Observation) -> np.ndarray:
        return self.kp * obs.e + self.kd * obs.e_dot
