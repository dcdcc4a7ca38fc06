"""From a run's plan to the objects it steps: the plant and the controller; Python views of the reference,
tracker and disturbance stages (for tests, plots and the rerun scene) are built on first use."""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from typing import Any, Mapping

import numpy as np

from fuzzy_mujoco.controllers import (
    Controller,
    Observation,
    PlantInfo,
    get_controller_class,
)
from fuzzy_mujoco.controllers.controller import (
    make_controller,
)
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.filtered_error import track, tracker_params
from fuzzy_mujoco.plants.plant import Plant, build_plant
from fuzzy_mujoco.plants.unmodelled import realise
from fuzzy_mujoco.sim.mj_stages import disable_unused
from fuzzy_mujoco.sim.references import Disturbance, SinusoidReference, sinusoid_reference
from fuzzy_mujoco.sim.run_plan import RunPlan


def plant_info(cfg: Mapping[str, Any] | RunPlan) -> PlantInfo:
    """The :class:`~fuzzy_mujoco.controllers.controller.PlantInfo` a controller is built with (the plant's
    shape, as its class declares it), of a plan or a resolved config."""
    return plan_of(cfg).info


def plan_of(cfg: Mapping[str, Any] | RunPlan) -> RunPlan:
    """A run's plan: ``cfg`` itself, or built from a resolved config (:func:`fuzzy_mujoco.config.plan_builder.build_plan`)."""
    if isinstance(cfg, RunPlan):
        return cfg
    from fuzzy_mujoco.config.plan_builder import build_plan  # the one way from a config dict to a run

    return build_plan(cfg)


@dataclass(frozen=True)
class StageReference:
    """y_d of any ``reference.type`` through the chain's own stage (a Python view for tests and plots)."""

    fn: Any
    params: Any

    def derivatives(self, t: float, order: int) -> np.ndarray:
        """y_d and its time derivatives up to ``order``, shape (order + 1, p)."""
        out = np.zeros((order + 1, self.params.offset.shape[0]))
        interpreted(self.fn)(self.params, float(t), out)
        return out


@dataclass(frozen=True)
class StageDisturbance:
    """d(t) of a list of terms or a new kind, through the chain's stage; ``t`` maps to step round(t/dt)
    for the white terms' counter."""

    params: Any
    dt: float

    def __call__(self, t: float) -> np.ndarray:
        k = np.array([round(float(t) / self.dt)], np.int64)
        out = np.zeros(self.params.amp.shape[1])
        interpreted(self.fn)(self.params._replace(k=k), float(t), out)
        return out

    @property
    def fn(self) -> Any:
        from fuzzy_mujoco.sim.disturbances import disturbance_sum

        return disturbance_sum


def build_reference(plan: RunPlan) -> SinusoidReference | StageReference:
    """A Python view of the plan's reference stage."""
    fn, rp = plan.reference
    if fn is sinusoid_reference:
        return SinusoidReference(rp.amplitude, rp.frequency, rp.phase, rp.offset)
    return StageReference(fn, rp)


def build_disturbance(plan: RunPlan) -> Disturbance | StageDisturbance:
    """A Python view of the plan's disturbance stage."""
    from fuzzy_mujoco.sim.references import DISTURBANCE_KINDS, DisturbanceParams

    dp = plan.disturbance.params
    if isinstance(dp, DisturbanceParams):
        return Disturbance(DISTURBANCE_KINDS[dp.kind], dp.amplitude, dp.period, dp.phase)
    return StageDisturbance(dp, plan.sim.timestep)


class Tracker:
    """The per-step :class:`Observation` (e, ė, E, S, v, y_d) from t and x, by the chain's :func:`track`.

    Parameters
    ----------
    info
        Plant shape (p, relative degrees).
    lam
        λ_i of eq. 5, one per output.
    reference
        The desired trajectory.
    """

    def __init__(self, info: PlantInfo, lam: np.ndarray, reference: SinusoidReference | StageReference):
        self.info = info
        self.reference = reference
        self.rmax = max(info.degrees)
        self.params = tracker_params(np.asarray(lam, float), info.degrees, len(info.state_names))
        self.offsets = self.params.xoff

    def observe(self, t: float, x: np.ndarray) -> Observation:
        info, tp = self.info, self.params
        x = np.asarray(x, float)
        yd = self.reference.derivatives(t, self.rmax)
        sig = np.zeros(info.n_signals)
        interpreted(track)(tp, x, yd, sig)
        E = np.empty_like(x)
        for i, r in enumerate(info.degrees):
            k = int(tp.xoff[i])
            E[k : k + r] = yd[:r, i] - x[k : k + r]
        blk = {
            b: sig[info.signal_index(b, 0) : info.signal_index(b, 0) + info.p].copy()
            for b in ("e", "e_dot", "S", "v", "yd", "yd_dot", "yd_ddot")
        }
        return Observation(t=t, x=x, E=E, **blk)


@dataclass
class Experiment:
    """Everything a run steps, built from one plan: its plant and controller (and, on first use, Python
    views of its tracker and disturbance, for tests and plots)."""

    plan: RunPlan
    info: PlantInfo
    plant: Plant
    controller: Controller

    @property
    def cfg(self) -> Mapping[str, Any]:
        """The resolved config (for ``config.yaml``)."""
        return self.plan.cfg

    @cached_property
    def tracker(self) -> Tracker:
        """The observation of eq. 3-27 at (t, x), by the chain's tracking stage."""
        return Tracker(self.info, self.plan.lam, build_reference(self.plan))

    @cached_property
    def disturbance(self) -> Disturbance | StageDisturbance:
        """d(t), by the chain's disturbance stage."""
        return build_disturbance(self.plan)

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any] | RunPlan, plant: Plant | None = None) -> Experiment:
        """Build every object of a run from its plan (or a resolved config); ``plant``: a plant of the same
        structure to reuse (already reset)."""
        plan = plan_of(cfg)
        if plant is None or plan.event_list:  # events change the model they run on: never reuse one
            plant = build_plant(plan)
            realise(plant, plan)  # damping, friction, armature, payload: the arm's model from its MjSpec
            disable_unused(plant, plan.event_list)  # MuJoCo stages the plant declares unused and its model leaves idle
        ctrl = make_controller(get_controller_class(plan.controller_type), plan.controller, plan.info)
        return cls(plan, plan.info, plant, ctrl)
