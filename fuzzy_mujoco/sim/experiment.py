"""From a resolved config to the objects a run needs: the plant, the controller and Python views of the
reference, tracker and disturbance stages (for tests, plots and the rerun scene)."""

from __future__ import annotations

from dataclasses import dataclass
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
from fuzzy_mujoco.plants.plant import Plant, build_plant, plant_class
from fuzzy_mujoco.plants.unmodelled import realise
from fuzzy_mujoco.sim.mj_stages import disable_unused
from fuzzy_mujoco.sim.references import Disturbance, SinusoidReference
from fuzzy_mujoco.sim.stage_config import (
    LEGACY_DISTURBANCES,
    disturbance_stage,
    reference_stage,
)


def plant_info(cfg: Mapping[str, Any]) -> PlantInfo:
    """The :class:`~fuzzy_mujoco.controllers.controller.PlantInfo` a controller is built with, from a resolved
    config (the plant's shape, as its class declares it)."""
    cls = plant_class(cfg["plant"])
    return PlantInfo(p=cls.P, degrees=tuple(cls.DEGREES), state_names=tuple(cls.STATE_NAMES), plant=cls.name)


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


def build_reference(cfg: Mapping[str, Any]) -> SinusoidReference | StageReference:
    r = cfg["reference"]
    if r.get("type", "sinusoid") != "sinusoid":
        p = len(r["offset"])
        return StageReference(*reference_stage(cfg, 0, p))
    return SinusoidReference(*(np.asarray(r[k], float) for k in ("amplitude", "frequency", "phase", "offset")))


def build_disturbance(cfg: Mapping[str, Any]) -> Disturbance | StageDisturbance:
    d = cfg["disturbance"]
    if isinstance(d, Mapping) and d["type"] in LEGACY_DISTURBANCES:
        return Disturbance(d["type"], *(np.asarray(d[k], float) for k in ("amplitude", "period", "phase")))
    params = disturbance_stage(cfg, len(cfg["reference"]["offset"]))[1]
    if not hasattr(params, "amp"):  # every term is `none`
        p = len(cfg["reference"]["offset"])
        return Disturbance("none", np.zeros(p), np.ones(p), np.zeros(p))
    return StageDisturbance(params, float(cfg["sim"]["timestep"]))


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
    """Everything a run steps, built from one resolved config."""

    cfg: Mapping[str, Any]
    info: PlantInfo
    plant: Plant
    controller: Controller
    tracker: Tracker
    disturbance: Disturbance | StageDisturbance

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], plant: Plant | None = None) -> Experiment:
        """Build every object of a run; ``plant``: a plant of the same structure to reuse (already reset)."""
        info = plant_info(cfg)
        if plant is None or cfg.get("events"):  # events change the model they run on: never reuse one
            plant = build_plant(cfg)
            realise(plant, cfg)  # damping, friction, armature, payload: the arm's model from its MjSpec
            disable_unused(plant, cfg)  # MuJoCo stages the plant declares unused and its model leaves idle
        ctrl = make_controller(get_controller_class(cfg["controller"]["type"]), cfg["controller"], info)
        tracker = Tracker(info, np.asarray(cfg["controller"]["lambda"], float), build_reference(cfg))
        return cls(cfg, info, plant, ctrl, tracker, build_disturbance(cfg))
