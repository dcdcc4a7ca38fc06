"""The controller plugin interface, the registry, and the per-step signals a controller sees.

Writing a controller (built-in or third-party: the same interface, there is no private fast path)
--------------------------------------------------------------------------------------------------
A controller is a :class:`Controller` subclass with

- ``name`` (the ``controller.type`` it answers to), ``DEFAULTS`` (its config keys with default values;
  a :class:`~fuzzy_mujoco.controllers.fuzzy_terms.Vec` is a per-output scalar broadcast to p entries) and
  ``CONSTRAINTS`` (dotted key below ``controller`` → ``"positive"``, ``"nonnegative"``, ``"int>=2"`` or a
  tuple of allowed values). The config loader validates ``controller.*`` with them, then calls the
  classmethod ``resolve(cfg, info)`` to fill plant-dependent values;
- ``RECOMMENDED_TIMESTEP`` and ``MAX_STABLE_TIMESTEP``: per plant name, the step (s) to use and the largest
  step that held in the timestep study (``None``: unknown);
- ``__init__(cfg, info)``, which builds the controller's constants and its adaptive state as numpy arrays;
- optionally ``bind_run(plant, yd)``, called by the run just before ``build()`` with the simulated plant and
  the chain's reference rows ``yd`` (r+1, p: y_d, ẏ_d, ÿ_d, filled each step before the controller runs);
  for model-based baselines (``computed_torque``, ``smc``), never for the paper's controllers, which know
  only the plant's shape;
- ``build()``, returning :class:`ControllerStages`:

  ``torque(params, state, t, sig, u, diag)``
      an ``@stage`` (numba) function: u (p,) from the signals ``sig`` at the start of the step (layout:
      :meth:`PlantInfo.signal_index`; x, e, ė, S, v, y_d, and the slots u_1..u_p that the sequential
      synthesis of eq. 61 fills as it goes) and t (s). Writes its diagnostics into ``diag`` (flat, in the
      order of ``diagnostics``). Read-only on the adaptive state: the same inputs give the same u.
  ``advance(params, state, sig, dt)``
      an ``@stage`` function: the one update of the adaptive state per controller update, by dt (s), with
      what ``torque`` computed (``sig`` is still that step's).
  ``params`` / ``state``
      named tuples of arrays and numbers (never allocated per step; ``state`` arrays are updated in place,
      so the object sees its final state after a run).
  ``diagnostics``
      ``((name, shape), ...)``, e.g. ``(("theta_norm", (p,)), ("zeta", ()))``; each becomes a recorded
      series, and a non-finite value ends the run as diverged naming it.

  The chain compiles ``torque`` and ``advance`` into the loop (one cached specialisation per controller);
  the interpreted path runs the same source in CPython (:func:`fuzzy_mujoco.jit.interpreted`).
- registration: ``@register_controller`` inside this package, or the entry-point group
  ``fuzzy_mujoco.controllers`` in a third-party package's ``pyproject.toml``
  (``[project.entry-points."fuzzy_mujoco.controllers"] my_pd = "my_pkg.module:MyPD"``).

So a new controller is one new file plus its registration (``controllers/builtin.py`` for a built-in,
an entry point for a plugin); see ``examples/custom_controller/``.

A controller that does not override ``build()`` is *plain Python*: it implements ``torque(obs)`` (u from
an :class:`Observation`, read-only), ``advance(dt)`` and ``diagnostics()`` (a dict of arrays/floats). It
runs on the interpreted path, with a one-line notice. A built controller also offers these three methods
(through its stages, interpreted), for tests and notebooks.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass
from importlib.metadata import entry_points
from typing import Any, ClassVar, Mapping

import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import interpreted, stage

ENTRY_POINT_GROUP = "fuzzy_mujoco.controllers"
SIGNALS = ("x", "e", "e_dot", "S", "v", "yd", "u")
"""Blocks of the signal vector, in order: x has the state's size, every other block p entries."""

ControllerStages = namedtuple("ControllerStages", "torque advance params state diagnostics")
"""What :meth:`Controller.build` returns (see the module docstring)."""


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
    plant
        The ``plant.type`` (a controller may ask :func:`fuzzy_mujoco.plants.plant.get_plant_class` what the
        plant declares; "" when unknown).
    """

    p: int
    degrees: tuple[int, ...]
    state_names: tuple[str, ...]
    plant: str = ""

    def signal_index(self, block: str, i: int) -> int:
        """Index in the signal vector ``sig`` of entry i (0-based) of a block of :data:`SIGNALS`."""
        if block not in SIGNALS:
            raise ValueError(f"unknown signal block {block!r}; expected one of {', '.join(SIGNALS)}")
        nx = len(self.state_names)
        return i if block == "x" else nx + (SIGNALS.index(block) - 1) * self.p + i

    @property
    def n_signals(self) -> int:
        """Length of the signal vector."""
        return len(self.state_names) + 6 * self.p


@dataclass
class Observation:
    """The signals of one physics step, at its start (time t), for plain-Python controllers.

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


@stage
def no_advance(params, state, sig, dt):
    """The ``advance`` stage of a controller without adaptive state."""


def _flatten(diagnostics: tuple[tuple[str, tuple[int, ...]], ...], diag: np.ndarray) -> dict[str, Any]:
    out: dict[str, Any] = {}
    k = 0
    for name, shape in diagnostics:
        n = int(np.prod(shape, dtype=int))
        out[name] = diag[k : k + n].reshape(shape).copy() if shape else float(diag[k])
        k += n
    return out


class Controller:
    """Base class of controllers (see the module docstring for the interface)."""

    name: ClassVar[str] = ""
    DEFAULTS: ClassVar[dict[str, Any]] = {}
    CONSTRAINTS: ClassVar[dict[str, Any]] = {}
    RECOMMENDED_TIMESTEP: ClassVar[dict[str, float | None]] = {}
    MAX_STABLE_TIMESTEP: ClassVar[dict[str, float | None]] = {}

    def __init__(self, cfg: Mapping[str, Any], info: PlantInfo):
        self.cfg = cfg
        self.info = info

    @classmethod
    def resolve(cls, cfg: dict[str, Any], info: PlantInfo) -> dict[str, Any]:
        """Fill values that depend on the plant (e.g. fuzzy inputs); return the resolved dict."""
        return cfg

    def build(self) -> ControllerStages | None:
        """The compiled stages; None (this default) makes the controller plain Python."""
        return None

    # ---- the plain-Python interface; for a built controller, its stages run interpreted ----

    def _stages(self) -> ControllerStages:
        st = getattr(self, "_built", None)
        if st is None:
            st = self._built = self.build()
            if st is None:
                raise TypeError(
                    f"{type(self).__name__}.build() returned None; a plain-Python controller overrides torque()"
                )
            n = sum(int(np.prod(s)) for _, s in st.diagnostics)
            self._diag = np.zeros(n)
            self._sig = np.full(self.info.n_signals, np.nan)
        return st

    def torque(self, obs: Observation) -> np.ndarray:
        """u for this observation (read-only)."""
        st = self._stages()
        info, sig = self.info, self._sig
        for block in SIGNALS[:-1]:
            vals = np.asarray(getattr(obs, block), float)
            for i, v in enumerate(vals):
                sig[info.signal_index(block, i)] = v
        u = np.zeros(info.p)
        interpreted(st.torque)(st.params, st.state, float(obs.t), sig, u, self._diag)
        return u

    def advance(self, dt: float) -> None:
        """Advance the adaptive state by one controller update of length dt (s)."""
        if is_plain_python(self):
            return
        st = self._stages()
        interpreted(st.advance)(st.params, st.state, self._sig, float(dt))

    def diagnostics(self) -> Mapping[str, np.ndarray | float]:
        """Read-only signals as of the last ``torque`` call, e.g. ``{"theta_norm": (p,) array}``."""
        if is_plain_python(self):
            return {}
        st = self._stages()
        return _flatten(st.diagnostics, self._diag)


def is_plain_python(ctrl: Controller) -> bool:
    """Whether ``ctrl`` has no compiled stages (it did not override :meth:`Controller.build`)."""
    build = getattr(type(ctrl), "build", None)
    return build is None or build is Controller.build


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
