"""Controller 3, the fuzzy adaptive controller for an unknown control direction (eq. 67-69, Table 1).

With B = θᵀψ(z̄) + K1 S + K0 Sign(S) (the bracket of eq. 63, per output), Table 1 allows four
sign choices for u and for the update of the Nussbaum argument ζ:

=========  ==============  ===============  ==================
choice     u               ζ̇                N(ζ) estimates
=========  ==============  ===============  ==================
1          N(ζ)·(-B)       +Sᵀ B            Sign(-d_ii)
2          N(ζ)·(-B)       -Sᵀ B            Sign(-d_ii)
3          N(ζ)·(+B)       +Sᵀ B            Sign(d_ii)
4          N(ζ)·(+B)       -Sᵀ B            Sign(d_ii)
=========  ==============  ===============  ==================

Choice 1 is eq. 67 with eq. 69; choice 3 is eq. 70. N is one scalar for all outputs, so the plant must
have D = I or D = -I (Assumption 3(a), Remark 7). The controls are synthesised u_p first (eq. 61), each
z̄_i fed the final u_j = N(ζ)·(±B_j), j > i. ζ is adaptive state: ``torque`` computes ζ̇ from the
step's S and B, ``advance`` moves ζ by explicit Euler, once per physics step.

Sampling: N(ζ) multiplies the whole bracket, including the PI law's proportional part γ1 S ψ, so the
loop gain is large. On Example 1 (defaults, N3, ζ(0) = 0) the run diverges at the project default
dt = 1e-3 (t ≈ 2.3 s) and at 5e-4 (t ≈ 6 s); 2e-4 holds over the paper's 20 s (see the tests).
"""

from __future__ import annotations

import numpy as np

from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.paper.nussbaum_functions import NUSSBAUM_FUNCTIONS, nussbaum
from fuzzy_mujoco.controllers.controller import Observation, PlantInfo, register_controller
from fuzzy_mujoco.controllers.fuzzy_terms import FUZZY_CONSTRAINTS, FuzzyPIController, resolve_fuzzy
from fuzzy_mujoco.controllers.indirect import ZBAR_MODES, default_zbar, gain_defaults, mark_unevaluated, sequential_synthesis

TABLE_1: dict[int, tuple[float, float]] = {1: (-1.0, 1.0), 2: (-1.0, -1.0), 3: (1.0, 1.0), 4: (1.0, -1.0)}
"""Table 1: choice → (sign of u relative to N(ζ)·B, sign of ζ̇ relative to Sᵀ B)."""


def zeta_rate(S: np.ndarray, B: np.ndarray, rate_sign: float) -> float:
    """ζ̇ = rate_sign·Σ_i S_i B_i: eq. 69 (rate_sign = +1) and its Table 1 variants."""
    return rate_sign * float(np.dot(S, B))


@register_controller
class NussbaumController(FuzzyPIController):
    """u = N(ζ)[∓(θᵀψ(z̄) + K1 S + K0 Sign(S))], ζ̇ = ±Sᵀ[...]  (eq. 67-69, Table 1).

    Config keys beyond the shared fuzzy ones: ``zbar`` (as controller 2) and ``nussbaum``:
    ``choice`` (Table 1, 1-4), ``function`` (a name of :data:`fuzzy_mujoco.paper.nussbaum_functions.NUSSBAUM_FUNCTIONS`,
    the paper's eq. 68 is ``N3``) and ``zeta0`` (ζ(0)). Defaults: Section 5.1(c).

    Diagnostics: ``theta_norm``, ``zeta`` (the ζ used by the last ``torque``), ``N`` (N(ζ) there),
    ``zeta_dot`` (the ζ̇ the next ``advance`` applies) and ``k0`` when it adapts.
    """

    name = "nussbaum"
    allow_u = True
    DEFAULTS = {
        **gain_defaults(paper.EX1_C3_GAMMA0, paper.EX1_C3_GAMMA1, paper.EX1_C3_SIGMA,
                        paper.EX1_C3_LAMBDA, paper.EX1_C3_K1, paper.EX1_C3_K0),
        "zbar": "paper",
        # ζ(0) = 0 is our choice: the paper prints no ζ(0) (Section 5.1(c) and Fig. 4(f) leave it out).
        "nussbaum": {"choice": 1, "function": "N3", "zeta0": 0.0},
    }
    CONSTRAINTS = {
        **FUZZY_CONSTRAINTS,
        "zbar": ZBAR_MODES,
        "nussbaum.choice": tuple(TABLE_1),
        "nussbaum.function": tuple(NUSSBAUM_FUNCTIONS),
    }

    def __init__(self, cfg, info):
        nb = cfg["nussbaum"]
        self.N_fn = nussbaum(nb["function"])
        self.u_sign, self.rate_sign = TABLE_1[nb["choice"]]
        self.zeta0 = float(nb["zeta0"])
        super().__init__(cfg, info)  # calls reset()

    @classmethod
    def resolve(cls, cfg, info: PlantInfo):
        nussbaum(cfg["nussbaum"]["function"])  # ConfigError naming controller.nussbaum.function
        return resolve_fuzzy(cfg, default_zbar(info, cfg["zbar"]), info, allow_u=True)

    def reset(self) -> None:
        super().reset()
        self.zeta = self.zeta0
        self._zeta_used = self.zeta0
        self._N = self.N_fn(self.zeta0)
        self._zeta_dot = 0.0

    def torque(self, obs: Observation) -> np.ndarray:
        p = self.info.p
        # u_i = (±N(ζ))·B_i, eq. 67 / 70. A non-finite N (N3 beyond |ζ| ≈ 26.64) gives a non-finite u,
        # which the runner reports as divergence; nothing raises.
        N = self.N_fn(self.zeta)
        robust = self._robust_terms(obs.S)
        u, B = sequential_synthesis(
            p, lambda i, u: self._fuzzy_step(i, obs, u) + robust[i], [N * self.u_sign] * p,
            lambda i: mark_unevaluated(self, i),
        )
        self._zeta_used, self._N = self.zeta, N
        self._zeta_dot = zeta_rate(obs.S, B, self.rate_sign)
        return u

    def advance(self, dt: float) -> None:
        super().advance(dt)
        self.zeta = self.zeta + dt * self._zeta_dot  # explicit Euler, once per physics step

    def diagnostics(self):
        out = super().diagnostics()
        out["zeta"] = float(self._zeta_used)
        out["N"] = float(self._N)
        out["zeta_dot"] = float(self._zeta_dot)
        return out
