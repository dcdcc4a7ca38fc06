"""From a resolved config to the objects a run needs: the plant, the controller and Python views of the
reference, tracker and disturbance stages (for tests, plots and the rerun scene)."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from fuzzy_mujoco.config.loader import plant_info
from fuzzy_mujoco.controllers import (
    Controller,
    Observation,
    PlantInfo,
    get_controller_class,
)
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.filtered_error import track, tracker_params
from fuzzy_mujoco.plants.plant import Plant, build_plant
from fuzzy_mujoco.sim.references import Disturbance, SinusoidReference


def build_reference(cfg: Mapping[str, Any]) -> SinusoidReference:
    r = cfg["reference"]
    return SinusoidReference(*(np.asarray(r[k], float) for k in ("amplitude", "frequency", "phase", "offset")))


def build_disturbance(cfg: Mapping[str, Any]) -> Disturbance:
    d = cfg["disturbance"]
    return Disturbance(d["type"], *(np.asarray(d[k], float) for k in ("amplitude", "period", "phase")))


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

    def __init__(self, info: PlantInfo, lam: np.ndarray, reference: SinusoidReference):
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
            E[k: k + r] = yd[:r, i] - x[k: k + r]
        blk = {b: sig[info.signal_index(b, 0): info.signal_index(b, 0) + info.p].copy()
               for b in ("e", "e_dot", "S", "v", "yd")}
        return Observation(t=t, x=x, E=E, **blk)


@dataclass
class Experiment:
    """Everything a run steps, built from one resolved config."""

    cfg: Mapping[str, Any]
    info: PlantInfo
    plant: Plant
    controller: Controller
    tracker: Tracker
    disturbance: Disturbance

    @classmethod
    def from_config(cls, cfg: Mapping[str, Any], plant: Plant | None = None) -> "Experiment":
        """Build every object of a run; ``plant``: a plant of the same structure to reuse (already reset)."""
        info = plant_info(cfg)
        plant = plant if plant is not None else build_plant(cfg)
        ctrl = get_controller_class(cfg["controller"]["type"])(cfg["controller"], info)
        tracker = Tracker(info, np.asarray(cfg["controller"]["lambda"], float), build_reference(cfg))
        return cls(cfg, info, plant, ctrl, tracker, build_disturbance(cfg))
