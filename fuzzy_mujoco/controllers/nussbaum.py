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
step's S and B, ``advance`` moves ζ by explicit Euler, once per controller update.

Sampling: N(ζ) multiplies the whole bracket, including the PI law's proportional part γ1 S ψ, so the
loop gain is large. On Example 1 (defaults, N3, ζ(0) = 0) the run diverges at the project default
dt = 1e-3 (t ≈ 2.3 s) and at 5e-4 (t ≈ 6 s); 2e-4 holds over the paper's 20 s (see the tests).
"""

from __future__ import annotations

from fuzzy_mujoco.controllers.controller import PlantInfo, register_controller
from fuzzy_mujoco.controllers.fuzzy_terms import (
    FUZZY_CONSTRAINTS,
    FuzzyPIController,
    bracket,
    fuzzy_diagnostics,
    resolve_fuzzy,
    robust_terms,
    skip_output,
)
from fuzzy_mujoco.controllers.indirect import (
    ZBAR_MODES,
    default_zbar,
    gain_defaults,
    sequential_synthesis,
)
from fuzzy_mujoco.jit import helper, interpreted, stage
from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.paper.nussbaum_functions import (
    NUSSBAUM_CODES,
    NUSSBAUM_FUNCTIONS,
    nussbaum,
    nussbaum_value,
)

TABLE_1: dict[int, tuple[float, float]] = {1: (-1.0, 1.0), 2: (-1.0, -1.0), 3: (1.0, 1.0), 4: (1.0, -1.0)}
"""Table 1: choice → (sign of u relative to N(ζ)·B, sign of ζ̇ relative to Sᵀ B)."""


@helper
def zeta_rate(cp, sig, B):
    """ζ̇ = rate_sign·Σ_i S_i B_i: eq. 69 (rate_sign = +1) and its Table 1 variants."""
    sb = 0.0
    for i in range(B.shape[0]):
        sb += sig[cp.s_off + i] * B[i]
    return cp.rate_sign * sb


@stage
def nussbaum_torque(cp, cs, t, sig, u, diag):
    """u_i = N(ζ)·(±B_i) (eq. 67 / 70, Table 1), u_p first (eq. 61); ζ̇ for the update (eq. 69).

    A non-finite N (N3 beyond |ζ| ≈ 26.64) gives a non-finite u, which the chain reports as divergence.
    """
    N = nussbaum_value(cp.nussbaum, cs.zeta[0])
    for i in range(u.shape[0]):
        cs.gain[i] = N * cp.u_sign
    robust_terms(cp, cs, sig)
    sequential_synthesis(bracket, skip_output, cp, cs, sig, u, cs.B, cs.gain)
    cs.zeta[1] = cs.zeta[0]
    cs.zeta[2] = N
    cs.zeta[3] = zeta_rate(cp, sig, cs.B)
    fuzzy_diagnostics(cp, cs, diag)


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

    RECOMMENDED_TIMESTEP = {"arm": 2e-4, "academic": 5e-4}
    MAX_STABLE_TIMESTEP = {"arm": 3e-4, "academic": 2e-3}
    TORQUE = nussbaum_torque

    def _nussbaum(self) -> tuple[int, float, float]:
        nb = self.cfg["nussbaum"]
        return (NUSSBAUM_CODES[nb["function"]], *TABLE_1[nb["choice"]])

    @classmethod
    def resolve(cls, cfg, info: PlantInfo):
        nussbaum(cfg["nussbaum"]["function"])  # ConfigError naming controller.nussbaum.function
        return resolve_fuzzy(cfg, default_zbar(info, cfg["zbar"]), info, allow_u=True)

    def reset(self) -> None:
        super().reset()
        z0 = float(self.cfg["nussbaum"]["zeta0"])
        self.state.zeta[:] = (z0, z0, interpreted(nussbaum(self.cfg["nussbaum"]["function"]))(z0), 0.0)

    @property
    def zeta(self) -> float:
        """ζ, the Nussbaum argument (adaptive state)."""
        return float(self.state.zeta[0])

    @zeta.setter
    def zeta(self, value: float) -> None:
        self.state.zeta[0] = value
