"""Plants the runner can step: thin shells over a compiled MuJoCo model.

A plant class declares its shape (``P`` inputs/outputs, relative ``DEGREES``, ``STATE_NAMES``),
its physical parameters with defaults, and how u and d enter MuJoCo. The runner alone calls
``mujoco.mj_step``; a plant only reads the state and writes the inputs of the next step.
"""

from __future__ import annotations

from dataclasses import fields
from typing import Any, ClassVar, Mapping

import mujoco
import numpy as np

from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.plants.arm import ArmParams, arm_F_G, build_arm_model


class Plant:
    """Interface of a plant. ``x`` follows eq. 1: [y_1, ẏ_1, ..., y_p, ẏ_p] for r_i = 2."""

    name: ClassVar[str] = ""
    P: ClassVar[int] = 2
    DEGREES: ClassVar[tuple[int, ...]] = (2, 2)
    STATE_NAMES: ClassVar[tuple[str, ...]] = ()
    PARAM_DEFAULTS: ClassVar[dict[str, Any]] = {}
    PARAM_CONSTRAINTS: ClassVar[dict[str, Any]] = {}
    X0_DEFAULT: ClassVar[tuple[float, ...]] = ()

    model: mujoco.MjModel
    data: mujoco.MjData

    @classmethod
    def validate_params(cls, params: Mapping[str, Any]) -> None:
        """Raise ConfigError for physically meaningless parameters."""

    def reset(self, x0: np.ndarray) -> None:
        raise NotImplementedError

    def state(self) -> np.ndarray:
        raise NotImplementedError

    def apply(self, u: np.ndarray, d: np.ndarray) -> None:
        """Write the inputs held constant over the next physics step."""
        raise NotImplementedError

    def gain_matrix(self, x: np.ndarray) -> np.ndarray:
        """The true G(x) of ÿ = F(x) + G(x)u (for diagnostics only; controllers never see it)."""
        raise NotImplementedError


class ArmPlant(Plant):
    """The horizontal two-link arm of eq. 76 (``plant.type: arm``).

    u enters through the two motors (gear = ``control_direction``); the disturbance d is
    added to each joint torque through ``qfrc_applied`` (Section 5.1), unaffected by the gear.
    """

    name = "arm"
    STATE_NAMES = ("q1", "qd1", "q2", "qd2")
    PARAM_DEFAULTS = {f.name: float(f.default) for f in fields(ArmParams)}
    X0_DEFAULT = paper.EX1_X0

    def __init__(self, params: Mapping[str, Any], control_direction: int, timestep: float, integrator: str):
        self.params = ArmParams(**params)
        self.control_direction = control_direction
        self.model = build_arm_model(self.params, control_direction, timestep, integrator)
        self.data = mujoco.MjData(self.model)
        self._x = np.empty(4)

    @classmethod
    def validate_params(cls, params):
        ArmParams(**params).validate()

    def reset(self, x0):
        d = self.data
        mujoco.mj_resetData(self.model, d)
        d.qpos[:] = (x0[0], x0[2])
        d.qvel[:] = (x0[1], x0[3])
        mujoco.mj_forward(self.model, d)

    def state(self):
        d, x = self.data, self._x
        x[0], x[2] = d.qpos
        x[1], x[3] = d.qvel
        return x.copy()

    def apply(self, u, dist):
        self.data.ctrl[:] = u
        self.data.qfrc_applied[:] = dist

    def gain_matrix(self, x):
        return self.control_direction * arm_F_G(np.asarray(x, float), self.params)[1]


_PLANTS: dict[str, type[Plant]] = {"arm": ArmPlant}


def register_plant(cls: type[Plant]) -> type[Plant]:
    """Class decorator: make ``cls`` available as ``plant.type: <cls.name>``."""
    _PLANTS[cls.name] = cls
    return cls


def get_plant_class(name: Any) -> type[Plant]:
    """The plant class registered as ``name``; ConfigError listing the valid names otherwise."""
    if not isinstance(name, str) or name not in _PLANTS:
        raise ConfigError(f"unknown plant {name!r}; expected one of {', '.join(sorted(_PLANTS))}", key="plant.type")
    return _PLANTS[name]


def build_plant(cfg: Mapping[str, Any]) -> Plant:
    """Build and reset the plant of a resolved config."""
    pc, sc = cfg["plant"], cfg["sim"]
    cls = get_plant_class(pc["type"])
    plant = cls(pc["params"], pc["control_direction"], sc["timestep"], sc["integrator"])
    plant.reset(np.asarray(pc["x0"], float))
    return plant
from fuzzy_mujoco.plants import academic  # noqa: E402,F401  (registers plant.type "academic")
