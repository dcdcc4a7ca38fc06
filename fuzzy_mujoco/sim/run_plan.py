"""What one run is, as typed data: the :class:`RunPlan` the loader builds and the engine, the experiment, the
assembler, the sweep worker, the environment and the rerun sinks read (issue 18: the loader is the only
reader of the config).

The plan is made by :func:`fuzzy_mujoco.config.plan_builder.build_plan` from a resolved config, once per run:
each stage's parameters are built there (validation is construction: a builder's ``ConfigError`` names
its key), a ``reference.file`` CSV is parsed there, the events are scheduled there. Nothing below
``config/`` reads the config dict; :attr:`RunPlan.cfg` is kept only to write ``config.yaml``.

The stage parameters of a plan are a blueprint: :meth:`RunPlan.fresh` gives each run its own copy (the
chain advances their state: a delay line, a random stream's counter, the events' cursor), so one plan
serves any number of runs (a sweep worker's, an environment's resets).
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np

from fuzzy_mujoco.controllers.controller import PlantInfo


class SimSettings(NamedTuple):
    """The ``sim`` section, resolved: the one source of the physics step (``timestep``, s) of a run.

    ``n_steps`` is round(duration / timestep); ``period_steps`` K is the physics steps per controller update
    (``controller.period`` / ``sim.timestep``, 1 without a period); ``torque_limit`` per input or None.
    """

    timestep: float
    duration: float
    n_steps: int
    integrator: str
    seed: int | None
    engine: str
    divergence_bound: float
    torque_limit: tuple[float, ...] | None
    period_steps: int


class Stage(NamedTuple):
    """One realism stage of the chain: its function and its parameters (a blueprint: see :meth:`RunPlan.fresh`)."""

    fn: Any
    params: Any


class OutputOptions(NamedTuple):
    """The ``output`` section: ``stride`` of ``output.timeseries`` (1 every step, K every K-th, 0 none),
    ``compress``, the rerun mode and URL, ``rerun_every`` (the scalar streams' stride, ``auto`` resolved)
    and ``progress`` (the CLI's bar: ``auto``, ``on`` or ``off``)."""

    stride: int
    compress: bool
    rerun: str
    rerun_url: str | None
    rerun_every: int
    progress: str = "auto"


@dataclass(frozen=True)
class RunPlan:
    """One run, typed and built once (:func:`fuzzy_mujoco.config.plan_builder.build_plan`).

    Attributes
    ----------
    sim
        The resolved ``sim`` section.
    info
        The plant's shape, as the controller is built with.
    reference, sensor, actuator, disturbance
        Each realism stage of the chain with its parameters.
    events
        The ``events`` scheduled: sorted ``(step, field, flat index, value)`` on the plant's model (the
        chain's events stage gets them with views of the model it runs on).
    sensed
        Whether the sensor is not the identity (the chain records ``e_sensed``).
    lam, tracker
        λ of eq. 5 and the constants of the tracking stage (eq. 3, 7, 27).
    event_list
        The ``events`` as configured (the plant's model needs them: a payload body, friction loss).
    output
        The ``output`` section.
    tolerance
        ``metrics.tracking_tolerance`` (rad for the arm).
    plant, controller
        The ``plant`` and ``controller`` sections, for the plant and the controller to read their own keys.
    cfg
        The resolved config, only to write ``config.yaml`` (and a result's ``config``).
    """

    sim: SimSettings
    info: PlantInfo
    reference: Stage
    sensor: Stage
    actuator: Stage
    disturbance: Stage
    events: tuple[tuple[int, str, int, float], ...]
    sensed: bool
    lam: np.ndarray
    tracker: Any
    event_list: tuple[Mapping[str, Any], ...]
    output: OutputOptions
    tolerance: float
    plant: Mapping[str, Any]
    controller: Mapping[str, Any]
    cfg: dict[str, Any]

    @property
    def controller_type(self) -> str:
        """``controller.type``."""
        return str(self.controller["type"])

    @property
    def plant_type(self) -> str:
        """``plant.type``."""
        return str(self.plant["type"])

    def fresh(self, stage: Stage) -> Stage:
        """A run's own copy of a stage's parameters (their state starts where the plan's does)."""
        return Stage(stage.fn, fresh_copy(stage.params))


_SHARED = (int, float, bool, str, type(None))
"""Immutable scalars a copy shares (exact types: a subclass takes the general path)."""


def fresh_copy(value: Any) -> Any:
    """A copy of stage parameters: every array copied, named tuples (nested too) rebuilt, scalars shared.

    The parameters of a chain stage are named tuples of arrays and numbers (numba's contract), so this is
    ``copy.deepcopy`` without its memo and dispatch (a fifth of its cost, once per stage and run); a
    tuple's arrays and scalars are copied in its own loop, without a call each."""
    t = type(value)
    if t is np.ndarray:
        return value.copy()
    if t in _SHARED:
        return value
    if isinstance(value, tuple):
        items = [v.copy() if type(v) is np.ndarray else (v if type(v) in _SHARED else fresh_copy(v)) for v in value]
        return t(*items) if hasattr(value, "_fields") else tuple(items)
    if isinstance(value, np.ndarray):
        return value.copy()
    if isinstance(value, (int, float, bool, str, type(None), np.generic)):
        return value
    return copy.deepcopy(value)
