"""Sliding-mode control with a boundary layer (``controller.type: smc``), on the arm and the academic plant.

Slotine & Li, *Applied Nonlinear Control* (1991), §7.2 and §9.2. With S = ė + λe (the chain's S of
eq. 7 for r = 2), q̇_r = ẏ_d + λe and q̈_r = ÿ_d + λė,

    u = [M̂(q) q̈_r + Ĉ(q, q̇) q̇_r + K sat(S / Φ)] / gear,         K_i = bound_i + eta_i,

with M̂, Ĉ of eq. 76 evaluated on the controller's own *nominal* parameters (``controller.nominal.*``,
Section 5.1's by default; they may differ from the plant's) and sat = clip to [−1, 1]
(:func:`fuzzy_mujoco.controllers.baselines_math.smc_stage`).

The known bound it needs
------------------------
``controller.bound`` (N·m, per joint) is a bound on the uncertainty

    Δ = (M − M̂) q̈_r + (C − Ĉ) q̇_r − d + τ_friction

over the operating region (model error, disturbance, friction). With ``V = ½ SᵀMS`` and the skew
symmetry of Ṁ − 2C, ``V̇ = Sᵀ(Δ − K sat(S/Φ))``: if ``bound_i ≥ sup|Δ_i|``, every S_i outside its layer
decreases at a rate ≥ η_i/λ_max(M) and reaches the boundary layer |S_i| ≤ Φ_i in finite time; inside it
stays (|S_i| ≲ Φ_i sup|Δ_i|/K_i), so ultimately |e_i| ≤ Φ_i/λ_i. For the Section 5 square disturbance
with the exact nominal model, sup|Δ_i| = 1 N·m. A bound below the true uncertainty voids the guarantee.

Academic plant (eq. 79, ``ÿ = F(x) + c·G(x)u + d``): the same surface and layer with the plant's own F
and G as the model (that plant has no parameters; ``nominal.*`` applies to the arm only),

    u = (c·G(x))⁻¹ (ÿ_d + λė − F(x) + K sat(S/Φ)),

so that Ṡ = −K sat(S/Φ) − d: Δ = −d, and ``bound`` is a bound on |d_i| (plant units).

Any MuJoCo arm whose outputs are all its dofs (``KNOWN_MODEL: mj_inverse``, an ``mjcf`` plant): the
model is the plant's own MuJoCo model, through ``mj_inverse`` with qacc = q̈_r,

    u = [M(q) q̈_r + C(q, q̇) q̇ + g(q) − τ_passive + K sat(S/Φ)] / gear,

the exact-model form with C(q, q̇)q̇ in place of C(q, q̇)q̇_r (they differ by C(q, q̇)S, inside the
boundary layer a term of order Φ; ``nominal.*`` does not apply). The controller asks the plant
(``KNOWN_MODEL`` of its class: ``eq76``, ``eq79`` or ``mj_inverse``); other plants are refused.

Diagnostics: ``s_over_phi`` (p,) = S_i/Φ_i, within [−1, 1] inside the layer.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from fuzzy_mujoco.controllers.baselines_math import computed_torque_stage, make_computed_torque, make_smc, smc_stage
from fuzzy_mujoco.controllers.controller import (
    Controller,
    ControllerStages,
    PlantInfo,
    no_advance,
    register_controller,
)
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import stage
from fuzzy_mujoco.keys import Section, Vec
from fuzzy_mujoco.paper.academic_eq79 import F_eq79, G_eq79
from fuzzy_mujoco.plants.arm import ArmParams
from fuzzy_mujoco.plants.plant import get_plant_class

SMC_MODELS = ("eq76", "eq79", "mj_inverse")
"""``KNOWN_MODEL`` values smc has a law for (see the module docstring)."""

SMCChainParams = namedtuple("SMCChainParams", "law yd q qd pos vel s_off")
SMCChainParams.__doc__ = """Parameters of :func:`smc_torque`: ``law`` (SMCParams), ``yd`` (3, 2) the chain's
reference rows (a view, filled each step), scratch ``q``, ``qd`` (2,), indices ``pos``, ``vel`` (int64) of the
joint angles and rates in the signal vector and ``s_off`` that of S_1."""

NOMINAL_DEFAULTS = {f: float(getattr(ArmParams(), f)) for f in ArmParams.__dataclass_fields__}


@stage
def smc_torque(cp, cs, t, sig, u, diag):
    """The sliding-mode command on the sensed state; diag = S/Φ per joint."""
    for i in range(cp.q.shape[0]):
        cp.q[i] = sig[cp.pos[i]]
        cp.qd[i] = sig[cp.vel[i]]
    smc_stage(cp.law, cp.q, cp.qd, cp.yd, u)
    for i in range(cp.q.shape[0]):
        diag[i] = sig[cp.s_off + i] / cp.law.phi[i]


@stage
def smc_academic_torque(cp, cs, t, sig, u, diag):
    """u = (c G(x))⁻¹(ÿ_d + λė − F(x) + K sat(S/Φ)) for eq. 79; diag = S/Φ per output."""
    f0, f1 = F_eq79(sig)  # the signal vector starts with the sensed x = [x11, x12, x21, x22]
    g00, g01, g10, g11 = G_eq79(sig)
    lp = cp.law
    for i in range(2):
        e = cp.yd[0, i] - sig[cp.pos[i]]
        ed = cp.yd[1, i] - sig[cp.vel[i]]
        cp.q[i] = cp.yd[2, i] + lp.lam[i] * ed + lp.k[i] * min(1.0, max(-1.0, (ed + lp.lam[i] * e) / lp.phi[i]))
        diag[i] = sig[cp.s_off + i] / lp.phi[i]
    r0, r1 = cp.q[0] - f0, cp.q[1] - f1
    det = (g00 * g11 - g01 * g10) * lp.gear
    u[0] = (g11 * r0 - g01 * r1) / det
    u[1] = (g00 * r1 - g10 * r0) / det


SMCMjParams = namedtuple("SMCMjParams", "ct yd q qd pos vel s_off k phi gear")
SMCMjParams.__doc__ = """Parameters of :func:`smc_mj_torque`: ``ct`` (CTParams with K_p = 0, K_d = λ, so that
mj_inverse gets qacc = q̈_r), the reference rows, scratch q, q̇, the indices of the joints' angles and rates
and of S_1, K and Φ (p,) and the gear (±1)."""


@stage
def smc_mj_torque(cp, cs, t, sig, u, diag):
    """u = [mj_inverse(q, q̇, q̈_r) + K sat(S/Φ)] / gear on the sensed state; diag = S/Φ per joint."""
    for i in range(cp.q.shape[0]):
        cp.q[i] = sig[cp.pos[i]]
        cp.qd[i] = sig[cp.vel[i]]
    computed_torque_stage(cp.ct, cp.q, cp.qd, cp.yd, u)
    for i in range(cp.q.shape[0]):
        s = sig[cp.s_off + i] / cp.phi[i]
        u[i] += cp.k[i] * min(1.0, max(-1.0, s)) / cp.gear
        diag[i] = s


@register_controller
class SMCController(Controller):
    """Sliding mode with a boundary layer on a nominal eq. 76 (arm) or the eq. 79 (academic) model.

    Config keys (below ``controller.``), per joint unless said: ``lambda`` λ (1/s) of S = ė + λe;
    ``bound`` the known bound on \\|Δ_i\\| (N·m); ``eta`` the reaching margin η (N·m), K = bound + eta;
    ``phi`` the boundary-layer width Φ (rad/s); ``nominal.*`` the controller's arm parameters (as
    ``plant.params``; the arm only). See the module docstring.
    """

    name = "smc"
    DEFAULTS = {
        "lambda": Vec(5.0),
        "bound": Vec(2.0),
        "eta": Vec(1.0),
        "phi": Vec(0.05),
        "nominal": dict(NOMINAL_DEFAULTS),
    }
    CONSTRAINTS = {
        "lambda": "positive",
        "bound": "nonnegative",
        "eta": "positive",
        "phi": "positive",
        **{f"nominal.{k}": "positive" for k in NOMINAL_DEFAULTS if k != "delta_e_deg"},
    }

    @classmethod
    def resolve(cls, cfg: dict[str, Any], info: PlantInfo) -> dict[str, Any]:
        model = getattr(get_plant_class(info.plant), "KNOWN_MODEL", None) if info.plant else None
        if model not in SMC_MODELS:
            raise ConfigError(
                f"smc needs a model of the plant, which plant.type {info.plant or '?'} does not declare (KNOWN_MODEL)",
                key="controller.type",
            )
        try:
            ArmParams(**Section(cfg, cls.DEFAULTS).nominal).validate()
        except ConfigError as exc:  # the same checks as plant.params, named under controller.nominal
            raise ConfigError(exc.message, key=str(exc.key).replace("plant.params.", "controller.nominal.")) from None
        return cfg

    def bind_run(self, plant: Any, yd: np.ndarray) -> None:
        """Called by the run before :meth:`build`: the plant (for its gear only) and the reference rows."""
        model = getattr(plant, "KNOWN_MODEL", None)
        if model not in SMC_MODELS:
            raise ConfigError(
                f"smc needs a model of the plant; plant {plant.name!r} declares none (KNOWN_MODEL)",
                key="controller.type",
            )
        self._gear, self._yd, self._model, self._plant = float(plant.control_direction), yd, model, plant

    def build(self) -> ControllerStages:
        yd = getattr(self, "_yd", None)
        if yd is None:
            raise RuntimeError("smc needs the run's reference rows: build() is called by the run, after bind_run()")
        c = self.section
        k = c.bound + c.eta
        if self._model == "mj_inverse":
            return self._build_mj(k)
        law = make_smc(ArmParams(**c.nominal), c.lambda_, k, c.phi, self._gear)
        info = self.info
        params = SMCChainParams(
            law,
            yd,
            np.zeros(2),
            np.zeros(2),
            np.array([info.signal_index("x", 0), info.signal_index("x", 2)], np.int64),
            np.array([info.signal_index("x", 1), info.signal_index("x", 3)], np.int64),
            info.signal_index("S", 0),
        )
        torque = smc_academic_torque if self._model == "eq79" else smc_torque
        return ControllerStages(torque, no_advance, params, np.zeros(1), (("s_over_phi", (2,)),))

    def _build_mj(self, k: np.ndarray) -> ControllerStages:
        """The ``mj_inverse`` form for p joints (module docstring)."""
        info, p, c = self.info, self.info.p, self.section
        ct, self._scratch = make_computed_torque(self._plant.model, [0.0] * p, c.lambda_, self._gear)
        params = SMCMjParams(
            ct,
            self._yd,
            np.zeros(p),
            np.zeros(p),
            np.array([info.signal_index("x", 2 * i) for i in range(p)], np.int64),
            np.array([info.signal_index("x", 2 * i + 1) for i in range(p)], np.int64),
            info.signal_index("S", 0),
            k,
            np.array(c.phi),
            self._gear,
        )
        return ControllerStages(smc_mj_torque, no_advance, params, np.zeros(1), (("s_over_phi", (p,)),))
