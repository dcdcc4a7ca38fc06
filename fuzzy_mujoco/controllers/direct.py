"""Controller 1, the direct fuzzy adaptive controller (eq. 39) with the PI law (eq. 42)."""

from __future__ import annotations

import numpy as np

from fuzzy_mujoco.controllers.controller import Observation, PlantInfo, register_controller
from fuzzy_mujoco.controllers.fuzzy_terms import FuzzyPIController, resolve_fuzzy


@register_controller
class DirectController(FuzzyPIController):
    """u = θᵀψ(x̄) + K1 S + K0 Sign(S)  (eq. 39).

    θ_iᵀψ_i estimates the ideal control α_i of eq. 33. Assumes G(x) symmetric positive-definite
    (Assumption 1); on a plant with ``control_direction: -1`` it is expected to fail.
    Default fuzzy inputs (Section 5.1(a)): the state x for every output.
    """

    name = "direct"

    @classmethod
    def resolve(cls, cfg, info: PlantInfo):
        return resolve_fuzzy(cfg, [list(info.state_names) for _ in range(info.p)], info)

    def torque(self, obs: Observation) -> np.ndarray:
        fuzzy = np.array([self._fuzzy_step(i, obs) for i in range(self.info.p)])
        return fuzzy + self._robust_terms(obs.S)
