"""The controller plugin interface, the registry, and the per-step signals a controller sees.

Writing a controller (built-in or third-party: the same interface, there is no private fast path)
--------------------------------------------------------------------------------------------------
A controller is a :class:`Controller` subclass with

- ``name`` (the ``controller.type`` it answers to; for an entry point, the entry point's name),
  ``DEFAULTS`` (its config keys with default values: a :class:`~fuzzy_mujoco.config.schema.Vec` is a
  per-output scalar broadcast to p entries, a :class:`~fuzzy_mujoco.config.schema.List` a typed list;
  :mod:`fuzzy_mujoco.config.plugin_keys`) and ``CONSTRAINTS`` (dotted key below ``controller`` →
  ``"positive"``, ``"nonnegative"``, ``"int>=2"`` or a tuple of allowed values), both checked when the
  class registers. ``controller.lambda`` (λ of S and v, eq. 7 and 27) is declared by the schema for a
  controller that does not declare it. The config loader validates ``controller.*`` with them, then calls
  the classmethod ``resolve(cfg, info)`` to fill plant-dependent values;
- ``RECOMMENDED_TIMESTEP`` and ``MAX_STABLE_TIMESTEP``: per plant name, the step (s) to use and the largest
  step that held in the timestep study (``None``: unknown);
- ``__init__(cfg, info)``, which builds the controller's constants and its adaptive state as numpy arrays;
  its keys read from ``self.section`` (typed and read-only: ``self.section.kp`` is a float array of p
  entries for a ``Vec`` key, ``self.section.robust.k`` a nested key; :class:`~fuzzy_mujoco.keys.Section`).
  ``self.cfg``, the validated section as a mapping, still works for plugins written against it;
- optionally ``bind_run(plant, yd)``, called by the run just before ``build()`` with the simulated plant and
  the chain's reference rows ``yd`` (r+1, p: y_d, ẏ_d, ÿ_d, filled each step before the controller runs);
  for model-based baselines (``computed_torque``, ``smc``), never for the paper's controllers, which know
  only the plant's shape;
- ``build()``, returning :class:`ControllerStages`:

  ``torque(params, state, t, sig, u, diag)``
      an ``@stage`` (numba) function: u (p,) from the signals ``sig`` at the start of the step and t (s).
      ``sig[info.at.e + i]`` is e_i (:attr:`PlantInfo.at` names where each block of :data:`SIGNALS`
      starts: x, e, ė, S, v = ÿ_d + λė (eq. 27, r = 2), y_d, the slots u_1..u_p that the sequential
      synthesis of eq. 61 fills as it goes, ẏ_d, ÿ_d). Writes its diagnostics into ``diag`` (flat, in the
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

A controller that does not override ``build()``, or whose ``build()`` returns None, is *plain Python*: it
implements ``torque(obs)`` (u from an :class:`Observation`, read-only), ``advance(dt)`` or
``advance(dt, obs)`` and ``diagnostics()`` (a dict of arrays/floats). It runs on the interpreted path,
with a one-line notice.

A third party's stages are checked before their first compiled run and compiled with bounds checks; a
fault in its code is a :class:`~fuzzy_mujoco.errors.PluginError` naming it (:mod:`fuzzy_mujoco.sim.plugin_check`,
docs/plugins.md). A built controller also offers these three methods
(through its stages, interpreted), for tests and notebooks.
"""

from __future__ import annotations

from collections import namedtuple
from dataclasses import dataclass
from typing import Any, ClassVar, Mapping

import numpy as np

from fuzzy_mujoco.controllers.section_cache import typed_section
from fuzzy_mujoco.errors import FuzzyMujocoError, short_repr
from fuzzy_mujoco.jit import interpreted, stage
from fuzzy_mujoco.keys import Section
from fuzzy_mujoco.registry import Registry, key_paths

ENTRY_POINT_GROUP = "fuzzy_mujoco.controllers"
SIGNALS = ("x", "e", "e_dot", "S", "v", "yd", "u", "yd_dot", "yd_ddot")
"""Blocks of the signal vector, in order: x has the state's size, every other block p entries
(``u``: the slots the sequential synthesis of eq. 61 fills; ``yd_dot``, ``yd_ddot``: ẏ_d and ÿ_d)."""

SignalOffsets = namedtuple("SignalOffsets", ["x", "e", "e_dot", "S", "v", "yd", "u", "yd_dot", "yd_ddot"])
"""Where each block of the signal vector starts (:attr:`PlantInfo.at`): in a compiled stage,
``sig[cp.at.e + i]`` is e_i; ``sig[cp.at.x + j]`` is x_j."""

TORQUE_SIGNATURE = "torque(params, state, t, sig, u, diag)"
ADVANCE_SIGNATURE = "advance(params, state, sig, dt)"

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
    def at(self) -> SignalOffsets:
        """The start of every block of the signal vector, by name (put it in a stage's params)."""
        return SignalOffsets(*(self.signal_index(b, 0) for b in SIGNALS))

    @property
    def n_signals(self) -> int:
        """Length of the signal vector."""
        return len(self.state_names) + (len(SIGNALS) - 1) * self.p

    def views(self, sig: np.ndarray) -> dict[str, np.ndarray]:
        """Each block of ``sig`` by name, as a view (x: the state's size, the others p entries)."""
        nx = len(self.state_names)
        starts: tuple[int, ...] = tuple(self.at)
        return {b: sig[o : o + (nx if b == "x" else self.p)] for b, o in zip(SIGNALS, starts)}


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
    S : (p,) filtered error S = ė + λe for relative degree 2 (eq. 7).
    v : (p,) v = ÿ_d + λė for relative degree 2 (eq. 27; in general C_rᵀE + y_d^(r)).
    yd, yd_dot, yd_ddot : (p,) desired outputs y_d and their first two derivatives ẏ_d, ÿ_d
        (ÿ_d is 0 on a plant whose outputs all have relative degree 1).
    """

    t: float
    x: np.ndarray
    e: np.ndarray
    e_dot: np.ndarray
    E: np.ndarray
    S: np.ndarray
    v: np.ndarray
    yd: np.ndarray
    yd_dot: np.ndarray | None = None
    yd_ddot: np.ndarray | None = None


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

    @property
    def section(self) -> Section:
        """This controller's ``controller`` section, typed and read-only, built once (on first use) from the
        validated ``cfg`` and the class's ``DEFAULTS``: ``self.section.kp`` is a float array (p,) for a
        ``Vec`` key, ``self.section.robust.k`` a number, ``self.section.lambda_`` λ (see
        :class:`~fuzzy_mujoco.keys.Section`). ``self.cfg`` stays the raw mapping, for older plugins."""
        sec = self.__dict__.get("_section")
        if sec is None:
            sec = self.__dict__["_section"] = typed_section(type(self), self.cfg)
        return sec

    @classmethod
    def resolve(cls, cfg: dict[str, Any], info: PlantInfo) -> dict[str, Any]:
        """Fill values that depend on the plant (e.g. fuzzy inputs); return the resolved dict."""
        return cfg

    def build(self) -> ControllerStages | None:
        """The compiled stages; None (this default) makes the controller plain Python.

        A plain-Python controller overrides ``torque(obs)`` (u from an :class:`Observation`, read-only),
        ``advance(dt)`` or ``advance(dt, obs)`` and ``diagnostics()`` instead, and runs interpreted.
        """
        return None

    # ---- the plain-Python interface; for a built controller, its stages run interpreted ----

    def _stages(self) -> ControllerStages:
        st = stages_of(self)
        if st is None:
            raise origin(self).error(
                "build() returned None, so the controller is plain Python, but it does not override torque(obs)",
                "torque",
                "a torque(obs) method returning u (p,)",
            )
        if getattr(self, "_diag", None) is None:
            n = sum(int(np.prod(s)) for _, s in st.diagnostics)
            self._diag = np.zeros(n)
            self._sig = np.full(self.info.n_signals, np.nan)
        return st

    def torque(self, obs: Observation) -> np.ndarray:
        """u for this observation (read-only)."""
        st = self._stages()
        info, sig = self.info, self._sig
        views = info.views(sig)
        for block in SIGNALS:
            val = getattr(obs, block, None)
            if val is not None and block != "u":
                views[block][:] = np.asarray(val, float)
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


_UNBUILT = object()


def stages_of(ctrl: Controller, fresh: bool = False) -> ControllerStages | None:
    """``ctrl.build()`` (None: plain Python), once per object unless ``fresh`` (a run builds its own);
    a fault of a plugin's build is its PluginError."""
    st = ctrl.__dict__.get("_built", _UNBUILT)
    if st is not _UNBUILT and not fresh:
        return st  # type: ignore[return-value]
    if type(ctrl).build is Controller.build:
        st = None
    else:
        try:
            st = ctrl.build()
        except FuzzyMujocoError:
            raise
        except Exception as exc:  # noqa: BLE001 - a plugin's build() that raises is the plugin's fault
            if is_builtin(type(ctrl)):
                raise
            raise origin(ctrl).error(f"raised {type(exc).__name__}: {exc}", "build", BUILD_EXPECTED) from None
        if st is not None and not isinstance(st, ControllerStages):
            raise origin(ctrl).error(f"returned {short_repr(st)}", "build", BUILD_EXPECTED)
    ctrl.__dict__["_built"] = st
    return st


BUILD_EXPECTED = "ControllerStages(torque, advance, params, state, diagnostics), or None for plain Python"


def is_plain_python(ctrl: Controller) -> bool:
    """Whether ``ctrl`` has no compiled stages: it does not override :meth:`Controller.build`, or its
    ``build()`` returned None (known once it has been built, see :func:`stages_of`)."""
    build = getattr(type(ctrl), "build", None)
    if build is None or build is Controller.build:
        return True
    return ctrl.__dict__.get("_built", _UNBUILT) is None


def origin(ctrl: Any) -> Any:
    """The :class:`~fuzzy_mujoco.plugin_origin.PluginOrigin` of a controller object or class."""
    from fuzzy_mujoco.plugin_origin import origin_of

    return origin_of("controller", ctrl if isinstance(ctrl, type) else type(ctrl))


def is_builtin(cls: type) -> bool:
    from fuzzy_mujoco.plugin_origin import is_builtin as builtin

    return builtin(cls)


def class_problems(cls: type[Controller]) -> list[str]:
    """What is wrong with a controller class as registered: its name, DEFAULTS and CONSTRAINTS."""
    from fuzzy_mujoco.keys import TRACKER_LAMBDA, plugin_key_problems

    if not isinstance(getattr(cls, "name", None), str) or not cls.name:
        return [f"{cls.__qualname__} has no name (a non-empty class attribute name)"]
    return plugin_key_problems(cls.DEFAULTS, getattr(cls, "CONSTRAINTS", {}), (TRACKER_LAMBDA,))


def _check_class(cls: type[Controller]) -> None:
    problems = class_problems(cls)
    if problems:
        raise origin(cls).error("; ".join(problems), "register")


def _load(ep: Any) -> type[Controller]:
    from fuzzy_mujoco.plugin_origin import load_entry_point

    return load_entry_point(ep, "controller", Controller, class_problems)


def _keys(cls: type[Controller]) -> list[str]:
    return key_paths(getattr(cls, "DEFAULTS", {}) or {}, "controller")


CONTROLLERS: Registry[Controller] = Registry(
    "controller", "fuzzy_mujoco.controllers.builtin", check=_check_class, load=_load, keys=_keys
)
"""The controllers' registry (:mod:`fuzzy_mujoco.registry`): ``controller.type`` → class."""
_REGISTRY = CONTROLLERS.classes


def register_controller(cls: type[Controller]) -> type[Controller]:
    """Class decorator: make ``cls`` available as ``controller.type: <cls.name>``.

    Raises
    ------
    PluginError
        If its name, ``DEFAULTS`` or ``CONSTRAINTS`` are unsound (e.g. a constraint on an undeclared key).
    """
    return CONTROLLERS.register(cls)


def make_controller(cls: type[Controller], cfg: Mapping[str, Any], info: PlantInfo) -> Controller:
    """``cls(cfg, info)``; an exception in a plugin's ``__init__`` is its :class:`PluginError`."""
    try:
        return cls(cfg, info)
    except FuzzyMujocoError:
        raise
    except Exception as exc:  # noqa: BLE001 - a plugin's constructor that raises is the plugin's fault
        if is_builtin(cls):
            raise
        raise origin(cls).error(
            f"raised {type(exc).__name__}: {exc}", "__init__", "__init__(self, cfg, info)"
        ) from None


def available_controllers() -> list[str]:
    """Names of built-in and installed third-party controllers."""
    return CONTROLLERS.names()


def get_controller_class(name: str) -> type[Controller]:
    """The class registered as ``name``, loading third-party entry points on demand.

    Raises
    ------
    ConfigError
        If no controller has that name (the message lists those that exist).
    PluginError
        If its entry point does not load, does not name a Controller subclass, or declares unsound keys.
    """
    return CONTROLLERS.get(name)
