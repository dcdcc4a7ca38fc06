"""From a resolved config to the objects a run needs: plant, controller, reference, disturbance."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from fuzzy_mujoco.config.loader import plant_info
from fuzzy_mujoco.controllers import Controller, Observation, PlantInfo, get_controller_class
from fuzzy_mujoco.plants.plant import Plant, build_plant
from fuzzy_mujoco.sim.references import Disturbance, SinusoidReference
from fuzzy_mujoco.paper.filtered_error import derivative_coefficients, filter_coefficients


def build_reference(cfg: Mapping[str, Any]) -> SinusoidReference:
    r = cfg["reference"]
    return SinusoidReference(*(np.asarray(r[k], float) for k in ("amplitude", "frequency", "phase", "offset")))


def build_disturbance(cfg: Mapping[str, Any]) -> Disturbance:
    d = cfg["disturbance"]
    return Disturbance(d["type"], *(np.asarray(d[k], float) for k in ("amplitude", "period", "phase")))


class Tracker:
    """Builds the per-step :class:`Observation` (e, ė, E, S, v, y_d) from t and x (eq. 3-27).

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
        self.C = [filter_coefficients(float(lam[i]), r) for i, r in enumerate(info.degrees)]
        self.Cr = [derivative_coefficients(float(lam[i]), r) for i, r in enumerate(info.degrees)]
        self.offsets = np.cumsum((0,) + info.degrees)[:-1]

    def observe(self, t: float, x: np.ndarray) -> Observation:
        p = self.info.p
        yd = self.reference.derivatives(t, self.rmax)
        E = np.empty_like(x)
        e, e_dot, S, v = np.empty(p), np.zeros(p), np.empty(p), np.empty(p)
        for i, r in enumerate(self.info.degrees):
            k = self.offsets[i]
            Ei = yd[:r, i] - x[k : k + r]
            E[k : k + r] = Ei
            e[i] = Ei[0]
            if r > 1:
                e_dot[i] = Ei[1]
            S[i] = self.C[i] @ Ei  # eq. 7
            v[i] = self.Cr[i] @ Ei + yd[r, i]  # eq. 27
        return Observation(t=t, x=x, e=e, e_dot=e_dot, E=E, S=S, v=v, yd=yd[0].copy())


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
    def from_config(cls, cfg: Mapping[str, Any]) -> "Experiment":
        info = plant_info(cfg)
        plant = build_plant(cfg)
        ctrl = get_controller_class(cfg["controller"]["type"])(cfg["controller"], info)
        tracker = Tracker(info, np.asarray(cfg["controller"]["lambda"], float), build_reference(cfg))
        return cls(cfg, info, plant, ctrl, tracker, build_disturbance(cfg))
