"""The model-based oracle: computed torque through MuJoCo's own inverse dynamics (``controller.type: computed_torque``).

Feedback linearisation with PD gains on a model of the arm: with ``model: oracle`` (the default)
the *true* model, the one being simulated; with ``model: nominal`` the paper's arm of eq. 76 with the
parameters ``controller.nominal`` (default: Section 5.1's), compiled once, so a payload, a mass/inertia
mismatch, joint damping or friction carried by the plant (or picked up by an event) is unknown to the law:

    u = M(q)(ÿ_d + K_d ė + K_p e) + C(q, q̇)q̇ + g(q)        (arm, divided by the gear ±1)

evaluated by ``mj_inverse`` on a scratch ``MjData`` of the plant's own ``MjModel`` (``model: oracle``: a
parameter that an event changes mid-run is seen at once) or of the nominal model (``model: nominal``), called from the compiled stage through its C address
(:mod:`fuzzy_mujoco.controllers.baselines_math`). It knows the model exactly but not the disturbance d.
With the law exact, the error obeys ``ë + K_d ė + K_p e = 0`` in continuous time; what is left is the
discretisation: MuJoCo's semi-implicit Euler step (q̇ first, then q with the new q̇) leaves a position
defect of about h²/2·q̈ per step, first order in the step h (issue 16: over whole periods of y_d = sin t,
K_p = 100, K_d = 20, the tail RMS error is 0.0700·h, 7.00e-5 rad at 1 ms, the defect's analytic value).
Holding u over the step adds nothing with Euler: the step integrates the forces of t_k, which are the
ones u was computed for. That figure is the testbed's floor, not the law's.

Academic plant (eq. 79, ``ÿ = F(x) + c·G(x)u + d``): MuJoCo carries the state of two unit masses on
slides, so ``mj_inverse`` gives the generalised force τ that produces ``qacc = ÿ_d + K_d ė + K_p e``;
the command is ``u = G(x)⁻¹(τ − F(x)) / c`` with the plant's own F and G (eq. 79; G is invertible for
every x: det G = (1 + x21²)(4 + cos x11) ≥ 3). The controller asks the plant which model it has
(``KNOWN_MODEL`` of its class): ``eq76`` (the arm) and ``mj_inverse`` (an ``mjcf`` plant whose outputs
are all its dofs) take the ``mj_inverse`` path, ``eq79`` the academic one; other plants are refused with
a ConfigError. The academic plant has no physical parameters to mismatch, so ``model: nominal`` is the
true model there; on an ``mjcf`` plant ``nominal`` is refused (its nominal model would be the file itself).

ÿ_d is not among the chain's signals (they hold y_d only), so the run hands the controller the chain's
reference rows (y_d, ẏ_d, ÿ_d, filled by the reference stage before the controller runs) through
:meth:`ComputedTorqueController.bind_run`, together with the plant; the stage reads them in place.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any

import numpy as np

from fuzzy_mujoco.controllers.baselines_math import computed_torque_stage, make_computed_torque
from fuzzy_mujoco.controllers.controller import (
    Controller,
    ControllerStages,
    PlantInfo,
    no_advance,
    register_controller,
)
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import helper, stage
from fuzzy_mujoco.keys import Section, Vec
from fuzzy_mujoco.paper.academic_eq79 import F_eq79, G_eq79
from fuzzy_mujoco.plants.arm import _INTEGRATORS, ArmParams, build_arm_model
from fuzzy_mujoco.plants.plant import get_plant_class

NOMINAL_DEFAULTS = {f: float(getattr(ArmParams(), f)) for f in ArmParams.__dataclass_fields__}
MODELS = ("oracle", "nominal")

CTChainParams = namedtuple("CTChainParams", "law yd q qd qacc_out pos vel c")
CTChainParams.__doc__ = """Parameters of the chain's computed-torque stages: ``law`` (CTParams over the scratch
MjData), ``yd`` (r+1, p) the chain's reference rows (a view, filled each step), scratch ``q``, ``qd``, ``qacc_out``
(p,), indices ``pos``, ``vel`` (int64, p) of each output and its rate in the signal vector, and ``c`` the
control direction (±1; used by the academic plant, whose gear is in G)."""

INVERSE_MODELS = ("eq76", "mj_inverse")
"""``KNOWN_MODEL`` values whose u is the joint force that ``mj_inverse`` returns (divided by the gear)."""


def known_model(plant: Any) -> str | None:
    """The plant's ``KNOWN_MODEL`` (a class or an instance; None for a plant that declares none)."""
    return getattr(plant, "KNOWN_MODEL", None)


@helper
def _read(cp, sig):
    for i in range(cp.q.shape[0]):
        cp.q[i] = sig[cp.pos[i]]
        cp.qd[i] = sig[cp.vel[i]]


@stage
def ct_arm_torque(cp, cs, t, sig, u, diag):
    """u = qfrc_inverse / gear from mj_inverse with qacc = ÿ_d + K_d ė + K_p e, on the sensed state."""
    _read(cp, sig)
    computed_torque_stage(cp.law, cp.q, cp.qd, cp.yd, u)


@stage
def ct_academic_torque(cp, cs, t, sig, u, diag):
    """u = G(x)⁻¹(τ − F(x)) / c (eq. 79), τ from mj_inverse with qacc = ÿ_d + K_d ė + K_p e."""
    _read(cp, sig)
    computed_torque_stage(cp.law, cp.q, cp.qd, cp.yd, cp.qacc_out)  # τ (gear 1: unit masses on slides)
    f0, f1 = F_eq79(sig)  # the signal vector starts with the sensed x = [x11, x12, x21, x22]
    g00, g01, g10, g11 = G_eq79(sig)
    r0, r1 = cp.qacc_out[0] - f0, cp.qacc_out[1] - f1
    det = g00 * g11 - g01 * g10
    u[0] = (g11 * r0 - g01 * r1) / (det * cp.c)
    u[1] = (g00 * r1 - g10 * r0) / (det * cp.c)


@register_controller
class ComputedTorqueController(Controller):
    """Computed torque on the true model by ``mj_inverse`` (see the module docstring); no adaptive state.

    Config keys (below ``controller.``): ``kp`` K_p (1/s²) and ``kd`` K_d (1/s), per output, the gains of
    the error dynamics ë + K_d ė + K_p e = 0 (accelerations, not torques: the model supplies M);
    ``lambda`` only sets the logged S of eq. 7 (the law does not use it); ``model`` ``oracle`` (the simulated
    model) or ``nominal`` (the arm of eq. 76 with ``nominal.*``, as ``plant.params``; the arm only).
    """

    name = "computed_torque"
    DEFAULTS = {
        "lambda": Vec(2.0),
        "kp": Vec(100.0),
        "kd": Vec(20.0),
        "model": "oracle",
        "nominal": dict(NOMINAL_DEFAULTS),
    }
    CONSTRAINTS = {
        "lambda": "positive",
        "kp": "nonnegative",
        "kd": "nonnegative",
        "model": MODELS,
        **{f"nominal.{k}": "positive" for k in NOMINAL_DEFAULTS if k != "delta_e_deg"},
    }
    DOCS = {
        "model": (
            "`oracle`: mj_inverse on the simulated model (payload, mismatch and events included); `nominal`: on "
            "the arm of eq. 76 with `controller.nominal.*` (default the paper's), blind to what the plant carries"
        )
    }

    @classmethod
    def resolve(cls, cfg: dict[str, Any], info: PlantInfo) -> dict[str, Any]:
        model = known_model(get_plant_class(info.plant)) if info.plant else None
        if model not in (*INVERSE_MODELS, "eq79"):
            raise ConfigError(
                f"computed_torque needs the plant's inverse dynamics, which plant.type {info.plant or '?'} does "
                "not declare (KNOWN_MODEL); an mjcf plant has it when plant.joints are all its dofs",
                key="controller.type",
            )
        try:
            ArmParams(**Section(cfg, cls.DEFAULTS).nominal).validate()
        except ConfigError as exc:  # the same checks as plant.params, named under controller.nominal
            raise ConfigError(exc.message, key=str(exc.key).replace("plant.params.", "controller.nominal.")) from None
        return cfg

    def bind_run(self, plant: Any, yd: np.ndarray) -> None:
        """Called by the run before :meth:`build`: the true plant and the chain's reference rows (r+1, p)."""
        if known_model(plant) not in (*INVERSE_MODELS, "eq79"):
            raise ConfigError(
                f"computed_torque needs the plant's inverse dynamics; plant {plant.name!r} declares none (KNOWN_MODEL)",
                key="controller.type",
            )
        self._plant, self._yd = plant, yd

    def build(self) -> ControllerStages:
        plant = getattr(self, "_plant", None)
        if plant is None:
            raise RuntimeError("computed_torque needs the run's plant: build() is called by the run, after bind_run()")
        academic = known_model(plant) == "eq79"
        gear = 1.0 if academic else float(plant.control_direction)
        model, sec = plant.model, self.section
        if sec.model == "nominal" and known_model(plant) == "mj_inverse":
            raise ConfigError("model: nominal needs the paper's arm (plant.type arm)", key="controller.model")
        if sec.model == "nominal" and not academic:
            opt = plant.model.opt  # the same step and integrator as the plant: only the parameters differ
            integrator = next(k for k, v in _INTEGRATORS.items() if int(v) == int(opt.integrator))
            model = build_arm_model(ArmParams(**sec.nominal), int(gear), float(opt.timestep), integrator)
        self._model = model  # mj_inverse reads it through its address: keep it alive with the params
        law, self._scratch = make_computed_torque(model, sec.kp, sec.kd, gear)
        info, p = self.info, self.info.p
        params = CTChainParams(
            law,
            self._yd,
            np.zeros(p),
            np.zeros(p),
            np.zeros(p),
            np.array([info.signal_index("x", 2 * i) for i in range(p)], np.int64),
            np.array([info.signal_index("x", 2 * i + 1) for i in range(p)], np.int64),
            float(plant.control_direction),
        )
        torque = ct_academic_torque if academic else ct_arm_torque
        return ControllerStages(torque, no_advance, params, np.zeros(1), ())
