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

from collections import namedtuple

import numpy as np

from fuzzy_mujoco.controllers.controller import ControllerStages, PlantInfo, register_controller
from fuzzy_mujoco.controllers.fuzzy_terms import (
    FUZZY_CONSTRAINTS,
    FUZZY_DOCS,
    FUZZY_UNITS,
    FuzzyPIController,
    bracket,
    fuzzy_diagnostics,
    fuzzy_update,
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
from fuzzy_mujoco.keys import Section
from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.paper.nussbaum_functions import (
    NUSSBAUM_CODES,
    NUSSBAUM_FUNCTIONS,
    nussbaum,
    nussbaum_value,
)

TABLE_1: dict[int, tuple[float, float]] = {1: (-1.0, 1.0), 2: (-1.0, -1.0), 3: (1.0, 1.0), 4: (1.0, -1.0)}
"""Table 1: choice → (sign of u relative to N(ζ)·B, sign of ζ̇ relative to Sᵀ B)."""


ZETA_MODIFICATIONS = ("none", "dead_zone", "leakage")
"""Values of ``controller.nussbaum.modification``; the index of a name is its code ``cp.zeta_mod``."""
ZMOD_NONE, ZMOD_DEAD_ZONE, ZMOD_LEAKAGE = range(3)

NussbaumParams = namedtuple("NussbaumParams", "fz nussbaum u_sign rate_sign zeta_mod dz_width leak zeta0 s_off")
NussbaumParams.__doc__ = """Parameters of controller 3's stages: the shared ``fz`` (FuzzyParams), the code of N
(:data:`~fuzzy_mujoco.paper.nussbaum_functions.NUSSBAUM_CODES`), Table 1's signs of u and of ζ̇, the ζ̇
modification (code, δ, σ_ζ in 1/s, ζ0) and the offset of S_1 in the signals."""
NussbaumState = namedtuple("NussbaumState", "fz zeta")
NussbaumState.__doc__ = """State of controller 3's stages: the shared ``fz`` (FuzzyState) and ζ (4,) as
[ζ, ζ used by the last torque, N(ζ) there, ζ̇ the next advance applies]."""


@helper
def zeta_rate(cp, sig, B, zeta):
    """ζ̇ of eq. 69 (or a Table 1 variant), optionally robustified (``controller.nussbaum.modification``).

    With B_i = θ_iᵀψ_i(z̄_i) + k1i S_i + k0i R(S_i) and r = ``cp.rate_sign`` = ±1 (Table 1):

    - ``none`` (the paper):  ζ̇ = r·Σ_i S_i B_i                                   (eq. 69)
    - ``dead_zone``:         ζ̇ = r·Σ_i S_Δ,i B_i,  S_Δ = S − δ·sat(S/δ)  (0 for |S| ≤ δ; δ = ``cp.dz_width``)
    - ``leakage``:           ζ̇ = r·Σ_i S_i B_i − σ_ζ(ζ − ζ0)  (σ_ζ = ``cp.leak`` in 1/s, ζ0 = ``cp.zeta0``)

    Inside the dead zone (every |S_i| ≤ δ) ζ̇ = 0 exactly, so ζ cannot creep while the loop tracks to
    within δ; with S = 0 leakage gives ζ − ζ0 ∝ e^{−σ_ζ t}. Why and at what cost:
    docs/controller3_long_horizon.md. ``none`` is the same arithmetic as before the option existed.
    """
    sb = 0.0
    w = cp.dz_width
    for i in range(B.shape[0]):
        s = sig[cp.s_off + i]
        if cp.zeta_mod == ZMOD_DEAD_ZONE:
            s = s - w if s > w else (s + w if s < -w else 0.0)
        sb += s * B[i]
    rate = cp.rate_sign * sb
    if cp.zeta_mod == ZMOD_LEAKAGE:
        rate -= cp.leak * (zeta - cp.zeta0)
    return rate


@stage
def nussbaum_torque(cp, cs, t, sig, u, diag):
    """u_i = N(ζ)·(±B_i) (eq. 67 / 70, Table 1), u_p first (eq. 61); ζ̇ for the update (eq. 69).

    A non-finite N (N3 beyond |ζ| ≈ 26.64) gives a non-finite u, which the chain reports as divergence.
    """
    fz, z = cs.fz, cs.zeta
    N = nussbaum_value(cp.nussbaum, z[0])
    for i in range(u.shape[0]):
        fz.gain[i] = N * cp.u_sign
    robust_terms(cp.fz, fz, sig)
    sequential_synthesis(bracket, skip_output, cp.fz, fz, sig, u, fz.B, fz.gain)
    z[1] = z[0]
    z[2] = N
    z[3] = zeta_rate(cp, sig, fz.B, z[0])
    k = fuzzy_diagnostics(cp.fz, fz, diag)
    diag[k] = z[1]
    diag[k + 1] = z[2]
    diag[k + 2] = z[3]


@stage
def nussbaum_advance(cp, cs, sig, dt):
    """One update: the shared state (:func:`~fuzzy_mujoco.controllers.fuzzy_terms.fuzzy_update`), then ζ by
    eq. 69 (explicit Euler, with the ζ̇ the torque stage computed)."""
    fuzzy_update(cp.fz, cs.fz, sig, dt)
    cs.zeta[0] = cs.zeta[0] + dt * cs.zeta[3]


@register_controller
class NussbaumController(FuzzyPIController):
    """u = N(ζ)[∓(θᵀψ(z̄) + K1 S + K0 Sign(S))], ζ̇ = ±Sᵀ[...]  (eq. 67-69, Table 1).

    Config keys beyond the shared fuzzy ones: ``zbar`` (as controller 2) and ``nussbaum``:
    ``choice`` (Table 1, 1-4), ``function`` (a name of :data:`fuzzy_mujoco.paper.nussbaum_functions.NUSSBAUM_FUNCTIONS`,
    the paper's eq. 68 is ``N3``), ``zeta0`` (ζ(0)) and the opt-in robust form of ζ̇ (:func:`zeta_rate`):
    ``modification`` (none | dead_zone | leakage), ``dead_zone_width`` (δ, in S's units) and
    ``leakage_rate`` (σ_ζ, 1/s). Defaults: Section 5.1(c), and ``none`` = eq. 69 exactly.

    Diagnostics: ``theta_norm``, ``zeta`` (the ζ used by the last ``torque``), ``N`` (N(ζ) there),
    ``zeta_dot`` (the ζ̇ the next ``advance`` applies) and ``k0`` when it adapts.
    """

    name = "nussbaum"
    allow_u = True
    DEFAULTS = {
        **gain_defaults(
            paper.EX1_C3_GAMMA0,
            paper.EX1_C3_GAMMA1,
            paper.EX1_C3_SIGMA,
            paper.EX1_C3_LAMBDA,
            paper.EX1_C3_K1,
            paper.EX1_C3_K0,
        ),
        "zbar": "paper",
        # ζ(0) = 0 is our choice: the paper prints no ζ(0) (Section 5.1(c) and Fig. 4(f) leave it out).
        # modification: none = eq. 69 exactly; dead_zone / leakage are opt-in (docs/controller3_long_horizon.md).
        "nussbaum": {
            "choice": 1,
            "function": "N3",
            "zeta0": 0.0,
            "modification": "none",
            "dead_zone_width": 0.01,
            "leakage_rate": 0.0,
        },
    }
    CONSTRAINTS = {
        **FUZZY_CONSTRAINTS,
        "zbar": ZBAR_MODES,
        "nussbaum.choice": tuple(TABLE_1),
        "nussbaum.function": tuple(NUSSBAUM_FUNCTIONS),
        "nussbaum.modification": ZETA_MODIFICATIONS,
        "nussbaum.dead_zone_width": "nonnegative",
        "nussbaum.leakage_rate": "nonnegative",
    }
    DOCS = {
        **FUZZY_DOCS,
        "nussbaum.modification": (
            "ζ̇ of eq. 69: `none` (the paper's, exactly); opt-in fixes of ζ's long-run drift: "
            "`dead_zone` (ζ̇ = r·Σ S_Δ,i B_i) or `leakage` (ζ̇ = r·Σ S_i B_i − σ_ζ(ζ − ζ0)); "
            "docs/controller3_long_horizon.md"
        ),
        "nussbaum.dead_zone_width": "with `dead_zone`: δ; ζ̇ = 0 while every \\|S_i\\| ≤ δ",
        "nussbaum.leakage_rate": "with `leakage`: σ_ζ, the rate at which ζ leaks back to `zeta0`",
    }
    UNITS = {**FUZZY_UNITS, "nussbaum.dead_zone_width": "S's units (rad/s for the arm)", "nussbaum.leakage_rate": "1/s"}

    TORQUE = nussbaum_torque

    def __init__(self, cfg, info):
        self._zeta = np.zeros(4)  # before the shared __init__, whose reset() sets it
        super().__init__(cfg, info)

    @classmethod
    def resolve(cls, cfg, info: PlantInfo):
        sec = Section(cfg, cls.DEFAULTS)
        nussbaum(sec.nussbaum.function)  # ConfigError naming controller.nussbaum.function
        return {**cfg, "fuzzy": resolve_fuzzy(sec.fuzzy, default_zbar(info, sec.zbar), info, allow_u=True)}

    def reset(self) -> None:
        super().reset()
        nb = self.section.nussbaum
        z0 = float(nb.zeta0)
        self._zeta[:] = (z0, z0, interpreted(nussbaum(nb.function))(z0), 0.0)

    def build(self) -> ControllerStages:
        nb = self.section.nussbaum
        params = NussbaumParams(
            self.params,
            NUSSBAUM_CODES[nb.function],
            *TABLE_1[nb.choice],
            ZETA_MODIFICATIONS.index(nb.modification),
            float(nb.dead_zone_width),
            float(nb.leakage_rate),
            float(nb.zeta0),
            self.params.s_off,
        )
        diagnostics = (*self._diagnostics(), ("zeta", ()), ("N", ()), ("zeta_dot", ()))
        return ControllerStages(
            nussbaum_torque, nussbaum_advance, params, NussbaumState(self.state, self._zeta), diagnostics
        )

    @property
    def zeta(self) -> float:
        """ζ, the Nussbaum argument (adaptive state)."""
        return float(self._zeta[0])

    @zeta.setter
    def zeta(self, value: float) -> None:
        self._zeta[0] = value
