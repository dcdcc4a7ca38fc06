"""The academic MIMO plant of Boulkroune et al. (2009), Section 5.2 (``plant.type: academic``).

Eq. (78), written as eq. (79): ``ÿ = F(x) + G(x) u + d(t)`` with ``y = [x11, x21]`` and

    F(x) = [x21 - 0.3 sin(x11 x12) + x12²,  x22² + x11 + x12²]
    G(x) = [[3 + cos x11, 1 + x21²], [-1, 1 + x21²]]

G is not symmetric; its leading principal minors ``3 + cos x11`` and ``(1 + x21²)(4 + cos x11)`` are
positive for every x, so the sign matrix of Lemma 2 (eq. 57) is D = I (Section 5.2).

MuJoCo carries the state only (``assets/academic_mimo.xml``: two unit-mass bodies on slide joints
``y1``, ``y2``); the right-hand side of eq. (79) enters as ``qfrc_applied``, evaluated at the state at
the start of each physics step and held over it (a zero-order hold). The controllers never see F or G.

State convention: ``x = [x11, x12, x21, x22]`` = ``[qpos[0], qvel[0], qpos[1], qvel[1]]``.
"""

from __future__ import annotations

from collections import namedtuple
from typing import Any, ClassVar, Mapping

import mujoco
import numpy as np

from fuzzy_mujoco.errors import AssetError, ConfigError
from fuzzy_mujoco.io.resources import asset_path
from fuzzy_mujoco.jit import interpreted, stage
from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.paper.academic_eq79 import F_eq79, G_eq79
from fuzzy_mujoco.plants.arm import _INTEGRATORS, _check_control_direction, check_sim
from fuzzy_mujoco.plants.plant import Plant, asset_spec, register_plant

ASSET_NAME = "academic_mimo.xml"
JOINT_NAMES = ("y1", "y2")


AcademicForceParams = namedtuple("AcademicForceParams", "control_direction")


@stage
def academic_forces(pp, x, u, d, ctrl, qfrc):
    """qfrc_applied = F(x) + c·G(x)u + d (eq. 79), x at the start of the step, held over it."""
    F0, F1 = F_eq79(x)
    g00, g01, g10, g11 = G_eq79(x)
    c = pp.control_direction
    qfrc[0] = F0 + c * (g00 * u[0] + g01 * u[1]) + d[0]
    qfrc[1] = F1 + c * (g10 * u[0] + g11 * u[1]) + d[1]


def academic_F(x: np.ndarray) -> np.ndarray:
    """F(x) of eq. (79) for a state [x11, x12, x21, x22], shape (2,) (:func:`F_eq79`)."""
    return np.array(interpreted(F_eq79)(np.asarray(x, dtype=float).reshape(4)))


def academic_G(x: np.ndarray) -> np.ndarray:
    """G(x) of eq. (79), shape (2, 2), control direction +1 (:func:`G_eq79`)."""
    return np.array(interpreted(G_eq79)(np.asarray(x, dtype=float).reshape(4))).reshape(2, 2)


def build_academic_model(timestep: float = 1e-3, integrator: str = "Euler") -> mujoco.MjModel:
    """Compile ``assets/academic_mimo.xml`` with the given timestep (s) and integrator.

    The compiled model is checked to have exactly the two slide joints ``y1``, ``y2``, no actuators
    and the identity joint-space inertia matrix, so that ``qacc = qfrc_applied``.

    Parameters
    ----------
    timestep : float
        Physics step (s), finite and positive.
    integrator : {"Euler", "implicitfast", "implicit", "RK4"}
        MuJoCo integrator. Euler, implicitfast and implicit coincide here (no velocity-dependent
        forces in the model); RK4 does not re-evaluate the held ``qfrc_applied`` at its stages.

    Raises
    ------
    ConfigError
        For an invalid timestep (key ``sim.timestep``) or integrator (key ``sim.integrator``).
    AssetError
        If the asset is missing, does not parse or compile, or breaks the checks above.
    """
    check_sim(timestep, integrator)
    path = asset_path(ASSET_NAME)
    spec = asset_spec(path)  # parsed once per process, copied (AssetError if it does not parse)
    spec.option.timestep = float(timestep)
    spec.option.integrator = _INTEGRATORS[integrator]
    try:
        model = spec.compile()
    except Exception as exc:
        raise AssetError(f"{ASSET_NAME}: does not compile: {' '.join(str(exc).split())}") from None

    names = tuple(model.joint(i).name for i in range(model.njnt))
    if names != JOINT_NAMES or any(t != mujoco.mjtJoint.mjJNT_SLIDE for t in model.jnt_type) or model.nu:
        raise AssetError(
            f"{path}: expected exactly the slide joints {', '.join(JOINT_NAMES)} in this order and no "
            f"actuators, got joints {names} and {model.nu} actuators"
        )
    data = mujoco.MjData(model)
    mujoco.mj_forward(model, data)
    M = np.zeros((model.nv, model.nv))
    mujoco.mj_fullM(model, data, M)
    if not np.array_equal(M, np.eye(2)) or np.any(data.qfrc_passive) or np.any(data.qfrc_bias):
        raise AssetError(
            f"{path}: expected unit masses with no passive or bias forces (so qacc = qfrc_applied); "
            f"got inertia matrix {M.tolist()}"
        )
    return model


@register_plant
class AcademicPlant(Plant):
    """The academic MIMO plant of eq. (78)-(79) (``plant.type: academic``).

    ``control_direction`` multiplies G: ``ÿ = F(x) + control_direction · G(x) u + d(t)``.
    The plant has no parameters (``PARAM_DEFAULTS = {}``).
    """

    name = "academic"
    STATE_NAMES = ("x11", "x12", "x21", "x22")
    STATE_LAYOUT = (("qpos", 0), ("qvel", 0), ("qpos", 1), ("qvel", 1))
    OUTPUT_NAMES = ("y1", "y2")
    OUTPUT_UNITS = ("a.u.", "a.u.")  # arbitrary units: eq. 78 is dimensionless
    INPUT_UNITS = ("a.u.", "a.u.")
    LABELS = ("output 1", "output 2")
    EXPERIMENT = "Example 2 (academic plant)"
    CAMERA = ((0.0, -1.3, 2.0), (0.0, 0.0, 0.0))
    END_SITE = None
    # (recommended, largest step that held over 60 s with the Section 5 disturbance), s: docs/timesteps.md
    KNOWN_MODEL = "eq79"  # what computed_torque and smc may use
    TIMESTEPS: ClassVar[dict[str, tuple[float | None, float | None]]] = {
        "direct": (1e-3, 1e-2),
        "indirect": (1e-3, 1e-2),
        "nussbaum": (5e-4, 2e-3),
        "pd": (1e-3, 2e-2),
        "smc": (1e-3, 5e-2),
        "computed_torque": (1e-3, 5e-2),
    }
    PARAM_DEFAULTS: ClassVar[dict[str, Any]] = {}
    PARAM_CONSTRAINTS: ClassVar[dict[str, Any]] = {}
    X0_DEFAULT = paper.EX2_X0
    UNUSED_MJ_STAGES: ClassVar[tuple[str, ...]] = ("contact", "constraint")  # no colliding geom, no limit

    def __init__(self, params: Mapping[str, Any], control_direction: int, timestep: float, integrator: str):
        self.validate_params(params)
        self.params: dict[str, Any] = {}
        self.control_direction = _check_control_direction(control_direction)
        self.model = build_academic_model(timestep, integrator)
        self.data = mujoco.MjData(self.model)

    @classmethod
    def validate_params(cls, params: Mapping[str, Any]) -> None:
        """Raise ConfigError (key ``plant.params.<first key>``) if any parameter is given."""
        if params:
            first = next(iter(params))
            raise ConfigError("the academic plant has no parameters; remove plant.params", key=f"plant.params.{first}")

    def forces(self):
        return academic_forces, AcademicForceParams(float(self.control_direction))

    def gain_matrix(self, x: np.ndarray) -> np.ndarray:
        """``control_direction · G(x)`` of eq. (79) (diagnostics only)."""
        return self.control_direction * academic_G(x)

    def gain_matrices(self, xs: np.ndarray) -> np.ndarray:
        """``control_direction · G(x)`` of eq. (79) at every row of xs (n, 4) at once, (n, 2, 2)."""
        xs = np.asarray(xs, dtype=float)
        G = np.empty((len(xs), 2, 2))
        G[:, 0, 0], G[:, 0, 1], G[:, 1, 0], G[:, 1, 1] = interpreted(G_eq79)(xs.T)  # one call over every row
        return self.control_direction * G
