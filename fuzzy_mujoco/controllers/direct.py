"""Controller 1, the direct fuzzy adaptive controller (eq. 39) with the PI law."""

from __future__ import annotations

from fuzzy_mujoco.controllers.controller import PlantInfo, register_controller
from fuzzy_mujoco.controllers.fuzzy_terms import (
    FuzzyPIController,
    fuzzy_diagnostics,
    fuzzy_term,
    resolve_fuzzy,
    robust_terms,
)
from fuzzy_mujoco.jit import stage
from fuzzy_mujoco.keys import Section


@stage
def direct_torque(cp, cs, t, sig, u, diag):
    """u_i = θ_iᵀψ_i(x̄) + k1i S_i + k0i Sign(S_i)  (eq. 39)."""
    robust_terms(cp, cs, sig)
    for i in range(u.shape[0]):
        u[i] = fuzzy_term(i, cp, cs, sig) + cs.rob[i]
    fuzzy_diagnostics(cp, cs, diag)


@register_controller
class DirectController(FuzzyPIController):
    """u = θᵀψ(x̄) + K1 S + K0 Sign(S)  (eq. 39).

    θ_iᵀψ_i estimates the ideal control α_i of eq. 33. Assumes G(x) symmetric positive-definite
    (Assumption 1); on a plant with ``control_direction: -1`` it is expected to fail.
    Default fuzzy inputs (Section 5.1(a)): the state x for every output.
    """

    name = "direct"
    TORQUE = direct_torque

    @classmethod
    def resolve(cls, cfg, info: PlantInfo):
        fuzzy = Section(cfg, cls.DEFAULTS).fuzzy
        return {**cfg, "fuzzy": resolve_fuzzy(fuzzy, [list(info.state_names) for _ in range(info.p)], info)}
