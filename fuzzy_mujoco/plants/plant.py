"""The plant plugin interface and the registry: thin shells over a compiled MuJoCo model.

A plant class declares, as data:

- its shape: ``P`` inputs/outputs, relative ``DEGREES``, ``STATE_NAMES`` and ``STATE_LAYOUT`` (which
  ``qpos``/``qvel`` entry each x_j reads, e.g. ``(("qpos", 0), ("qvel", 0), ...)``), ``OUTPUT_NAMES``,
  ``OUTPUT_UNITS`` and ``INPUT_UNITS``;
- its physical parameters (``PARAM_DEFAULTS``, ``PARAM_CONSTRAINTS``) and ``X0_DEFAULT``;
- its MJCF, compiled in ``__init__(params, control_direction, timestep, integrator)`` into ``model``;
- ``forces()``: the compiled stage ``forces(params, x, u, d, ctrl, qfrc)`` that writes the generalised
  forces of the step (MuJoCo's ``ctrl`` and ``qfrc_applied``) from the state x at its start, the applied
  input u and the disturbance d, with its named-tuple params;
- ``gain_matrix(x)``: the true G(x) of ÿ = F(x) + G(x)u, for the sign report only (controllers never see it).

The chain (:mod:`fuzzy_mujoco.sim.chain`) alone calls ``mj_step``. Plants register with
:func:`register_plant`, or through the entry-point group ``fuzzy_mujoco.plants``.
"""

from __future__ import annotations

from importlib.metadata import entry_points
from typing import Any, ClassVar, Mapping, cast

import mujoco
import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import interpreted

ENTRY_POINT_GROUP = "fuzzy_mujoco.plants"


class Plant:
    """Base class of plants. ``x`` follows eq. 1: [y_1, ẏ_1, ..., y_p, ẏ_p] for r_i = 2."""

    name: ClassVar[str] = ""
    P: ClassVar[int] = 2
    DEGREES: ClassVar[tuple[int, ...]] = (2, 2)
    STATE_NAMES: ClassVar[tuple[str, ...]] = ()
    STATE_LAYOUT: ClassVar[tuple[tuple[str, int], ...]] = (("qpos", 0), ("qvel", 0), ("qpos", 1), ("qvel", 1))
    OUTPUT_NAMES: ClassVar[tuple[str, ...]] = ()
    OUTPUT_UNITS: ClassVar[tuple[str, ...]] = ()
    INPUT_UNITS: ClassVar[tuple[str, ...]] = ()
    PARAM_DEFAULTS: ClassVar[dict[str, Any]] = {}
    PARAM_CONSTRAINTS: ClassVar[dict[str, Any]] = {}
    X0_DEFAULT: ClassVar[tuple[float, ...]] = ()

    model: mujoco.MjModel
    data: mujoco.MjData

    @classmethod
    def validate_params(cls, params: Mapping[str, Any]) -> None:
        """Raise ConfigError for physically meaningless parameters."""

    def forces(self) -> tuple[Any, Any]:  # pragma: no cover - interface
        """(stage, params) of the generalised forces (see the module docstring)."""
        raise NotImplementedError

    def gain_matrix(self, x: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        """The true G(x) (for diagnostics only; controllers never see it)."""
        raise NotImplementedError

    def layout(self) -> tuple[np.ndarray, np.ndarray]:
        """(source, index) arrays of ``STATE_LAYOUT``: source 0 reads ``qpos``, 1 ``qvel``."""
        src = np.array([0 if s == "qpos" else 1 for s, _ in self.STATE_LAYOUT], np.int64)
        idx = np.array([j for _, j in self.STATE_LAYOUT], np.int64)
        return src, idx

    def reset(self, x0: np.ndarray) -> None:
        """Set x = x0 (through ``STATE_LAYOUT``) with every applied force cleared."""
        x0 = np.asarray(x0, float).reshape(len(self.STATE_LAYOUT))
        d = self.data
        mujoco.mj_resetData(self.model, d)
        for (src, j), v in zip(self.STATE_LAYOUT, x0):
            (d.qpos if src == "qpos" else d.qvel)[j] = v
        mujoco.mj_forward(self.model, d)

    def state(self) -> np.ndarray:
        """A copy of x read from ``qpos``/``qvel``."""
        d = self.data
        return np.array([(d.qpos if s == "qpos" else d.qvel)[j] for s, j in self.STATE_LAYOUT], float)

    def apply(self, u: np.ndarray, d: np.ndarray) -> None:
        """Write the forces of the next step from the current state (the chain's stage, interpreted)."""
        fn, params = self.forces()
        u = np.asarray(u, float).reshape(self.P)
        d = np.asarray(d, float).reshape(self.P)
        interpreted(fn)(params, self.state(), u, d, self.data.ctrl, self.data.qfrc_applied)


_PLANTS: dict[str, type[Plant]] = {}


def register_plant(cls: type[Plant]) -> type[Plant]:
    """Class decorator: make ``cls`` available as ``plant.type: <cls.name>``."""
    if not cls.name:
        raise ValueError(f"{cls.__qualname__} has no name")
    _PLANTS[cls.name] = cls
    return cls


def _plugins() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available_plants() -> list[str]:
    """Names of built-in and installed third-party plants."""
    from fuzzy_mujoco.plants import builtin_plants  # noqa: F401  (registers the built-ins)

    return sorted(set(_PLANTS) | set(_plugins()))


def get_plant_class(name: Any) -> type[Plant]:
    """The plant class registered as ``name``; ConfigError listing the valid names otherwise."""
    from fuzzy_mujoco.plants import builtin_plants  # noqa: F401

    if isinstance(name, str) and name not in _PLANTS:
        eps = _plugins()
        if name in eps:
            cls = eps[name].load()
            if not (isinstance(cls, type) and issubclass(cls, Plant)):
                raise ConfigError(
                    f"entry point {name!r} must be a fuzzy_mujoco.plants.plant.Plant subclass", key="plant.type"
                )
            _PLANTS[name] = cls
    if not isinstance(name, str) or name not in _PLANTS:
        raise ConfigError(f"unknown plant {name!r}; expected one of {', '.join(available_plants())}", key="plant.type")
    return _PLANTS[name]


def build_plant(cfg: Mapping[str, Any]) -> Plant:
    """Build and reset the plant of a resolved config."""
    pc, sc = cfg["plant"], cfg["sim"]
    cls = get_plant_class(pc["type"])
    # the registry holds concrete plants, whose __init__ takes (params, control_direction, timestep, integrator)
    plant = cast(Any, cls)(pc["params"], pc["control_direction"], sc["timestep"], sc["integrator"])
    plant.reset(np.asarray(pc["x0"], float))
    return plant
