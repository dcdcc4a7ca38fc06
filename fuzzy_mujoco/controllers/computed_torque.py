"""The model-based oracle: computed torque through MuJoCo's own inverse dynamics (``controller.type: computed_torque``).

Exact feedback linearisation with PD gains on the *true* model, the one being simulated:

    u = M(q)(ÿ_d + K_d ė + K_p e) + C(q, q̇)q̇ + g(q)        (arm, divided by the gear ±1)

evaluated by ``mj_inverse`` on a scratch ``MjData`` of the plant's own ``MjModel`` (so a parameter that
an event changes mid-run is seen at once), called from the compiled stage through its C address
(:mod:`fuzzy_mujoco.controllers.baselines_math`). It knows the model exactly but not the disturbance d.
With the law exact, the error obeys ``ë + K_d ė + K_p e = 0`` in continuous time; what is left is the
discretisation: MuJoCo's semi-implicit Euler step (q̇ first, then q with the new q̇) leaves a position
defect of about h²/2·q̈ per step, and u is computed at t_k and held over the step while M(q), C(q, q̇)
and y_d move. Both are first order in the step h, so the tail RMS error halves with h (measured on the
nominal arm without disturbance, y_d = sin t, K_p = 100, K_d = 20: 1.26e-4 rad at 2 ms, 6.3e-5 at 1 ms,
3.1e-5 at 0.5 ms). That figure is the testbed's floor, not the law's.

Academic plant (eq. 79, ``ÿ = F(x) + c·G(x)u + d``): MuJoCo carries the state of two unit masses on
slides, so ``mj_inverse`` gives the generalised force τ that produces ``qacc = ÿ_d + K_d ė + K_p e``;
the command is ``u = G(x)⁻¹(τ − F(x)) / c`` with the plant's own F and G (eq. 79; G is invertible for
every x: det G = (1 + x21²)(4 + cos x11) ≥ 3). The controller asks the plant which model it has
(``KNOWN_MODEL`` of its class): ``eq76`` (the arm) and ``mj_inverse`` (an ``mjcf`` plant whose outputs
are all its dofs) take the ``mj_inverse`` path, ``eq79`` the academic one; other plants are refused with
a ConfigError.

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
from fuzzy_mujoco.controllers.fuzzy_terms import Vec
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import helper, stage
from fuzzy_mujoco.plants.academic import F_eq79, G_eq79
from fuzzy_mujoco.plants.plant import get_plant_class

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
    ``lambda`` only sets the logged S of eq. 7 (the law does not use it).
    """

    name = "computed_torque"
    DEFAULTS = {"lambda": Vec(2.0), "kp": Vec(100.0), "kd": Vec(20.0)}
    CONSTRAINTS = {"lambda": "positive", "kp": "nonnegative", "kd": "nonnegative"}

    @classmethod
    def resolve(cls, cfg: dict[str, Any], info: PlantInfo) -> dict[str, Any]:
        model = known_model(get_plant_class(info.plant)) if info.plant else None
        if model not in (*INVERSE_MODELS, "eq79"):
            raise ConfigError(
                f"computed_torque needs the plant's inverse dynamics, which plant.type {info.plant or '?'} does "
                "not declare (KNOWN_MODEL); an mjcf plant has it when plant.joints are all its dofs",
                key="controller.type",
            )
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
        law, self._scratch = make_computed_torque(plant.model, self.cfg["kp"], self.cfg["kd"], gear)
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
