"""The controller plugin interface, the registry, and the per-step observation.

A controller owns its adaptive state. Each physics step the runner calls, in this order:

1. ``torque(obs)`` — u from the state at the start of the step. Read-only: calling it twice
   with the same observation gives the same u and changes nothing.
2. ``advance(dt)`` — the one update of the step: every adaptive state (θ integrals, ζ, k0)
   moves forward by dt using what ``torque`` computed for this step.
3. ``diagnostics()`` — read-only values for logging (‖θ_i‖, ζ, N(ζ), k0), as of the last
   ``torque`` call.

Third-party controllers register through the entry-point group ``fuzzy_mujoco.controllers``
(see README, "Writing a controller plugin"); built-ins register with :func:`register_controller`.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, ClassVar, Mapping

import numpy as np

from fuzzy_mujoco.errors import ConfigError

ENTRY_POINT_GROUP = "fuzzy_mujoco.controllers"


@dataclass(frozen=True)
class PlantInfo:
    """What a controller may know about the plant: its shape, never its model.

    Attributes
    ----------
    p
        Number of inputs = number of outputs.
    degrees
        Relative degrees (r_1, ..., r_p) of eq. 1.
    state_names
        Names of the entries of x (e.g. ``q1, qd1, q2, qd2`` for the arm).
    dt
        Physics step (s).
    """

    p: int
    degrees: tuple[int, ...]
    state_names: tuple[str, ...]
    dt: float


@dataclass
class Observation:
    """The signals of one physics step, at its start (time t).

    Attributes
    ----------
    t : float
        Time (s).
    x : (r,) state, eq. 1.
    e, e_dot : (p,) tracking error e = y_d - y (eq. 3) and its derivative.
    E : (r,) the stacked [E_1; ...; E_p] of eq. 12.
    S : (p,) filtered error, eq. 7.
    v : (p,) eq. 27.
    yd : (p,) desired outputs.
    """

    t: float
    x: np.ndarray
    e: np.ndarray
    e_dot: np.ndarray
    E: np.ndarray
    S: np.ndarray
    v: np.ndarray
    yd: np.ndarray


class Controller:
    """Base class of controller plugins (a thin shell; the maths lives in pure functions).

    Subclasses set ``name`` and ``DEFAULTS`` (their config keys with default values, which the
    config loader uses to validate and fill ``controller.*``), and optionally ``CONSTRAINTS``
    (dotted key below ``controller`` → ``"positive"``, ``"nonnegative"`` or a tuple of
    allowed values).
    """

    name: ClassVar[str] = ""
    DEFAULTS: ClassVar[dict[str, Any]] = {}
    CONSTRAINTS: ClassVar[dict[str, Any]] = {}

    def __init__(self, cfg: Mapping[str, Any], info: PlantInfo):
        self.cfg = cfg
        self.info = info

    @classmethod
    def resolve(cls, cfg: dict[str, Any], info: PlantInfo) -> dict[str, Any]:
        """Fill values that depend on the plant (e.g. fuzzy inputs); return the resolved dict."""
        return cfg

    def reset(self) -> None:
        """Return every adaptive state to its initial value."""

    def torque(self, obs: Observation) -> np.ndarray:  # pragma: no cover - interface
        raise NotImplementedError

    def advance(self, dt: float) -> None:
        """Advance the adaptive state by one physics step of length dt (s)."""

    def diagnostics(self) -> Mapping[str, np.ndarray | float]:
        """Read-only signals, e.g. ``{"theta_norm": (p,) array}``."""
        return {}


_REGISTRY: dict[str, type[Controller]] = {}


def register_controller(cls: type[Controller]) -> type[Controller]:
    """Class decorator: make ``cls`` available as ``controller.type: <cls.name>``."""
    if not cls.name:
        raise ValueError(f"{cls.__qualname__} has no name")
    _REGISTRY[cls.name] = cls
    return cls


def _plugins() -> dict[str, Any]:
    return {ep.name: ep for ep in entry_points(group=ENTRY_POINT_GROUP)}


def available_controllers() -> list[str]:
    """Names of built-in and installed third-party controllers."""
    from fuzzy_mujoco.controllers import builtin  # noqa: F401  (registers the built-ins)

    return sorted(set(_REGISTRY) | set(_plugins()))


def get_controller_class(name: str) -> type[Controller]:
    """The class registered as ``name``, loading third-party entry points on demand.

    Raises
    ------
    ConfigError
        If no controller has that name (the message lists those that exist).
    """
    from fuzzy_mujoco.controllers import builtin  # noqa: F401

    if not isinstance(name, str):
        raise ConfigError(f"expected a controller name, got {name!r}", key="controller.type")
    if name in _REGISTRY:
        return _REGISTRY[name]
    eps = _plugins()
    if name in eps:
        cls = eps[name].load()
        if not (isinstance(cls, type) and issubclass(cls, Controller)):
            raise ConfigError(
                f"entry point {name!r} must be a fuzzy_mujoco.controllers.Controller subclass",
                key="controller.type",
            )
        _REGISTRY[name] = cls
        return cls
    raise ConfigError(
        f"unknown controller {name!r}; expected one of {', '.join(available_controllers())}",
        key="controller.type",
    )
