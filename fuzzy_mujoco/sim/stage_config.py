"""From a resolved config to the realism stages of the chain (issue 11): each one's stage and parameters.

Every function returns the identity stage (the one the paper's runs always had) when its keys are at
their defaults, so such a config compiles the same loop and gives the same doubles as before:

- reference: :func:`~fuzzy_mujoco.sim.references.sinusoid_reference` for ``reference.type: sinusoid``,
  :func:`~fuzzy_mujoco.sim.trajectories.reference_eval` for ``multisine``, ``step``, ``file``;
- sensor: :func:`~fuzzy_mujoco.sim.chain.ideal_sensor` (the true state) or
  :func:`~fuzzy_mujoco.sim.sensors.sense` (noise, quantisation, a difference velocity), sampled once per
  controller update, so its sampling period T is ``controller.period`` (``sim.timestep`` without one);
- actuator: :func:`~fuzzy_mujoco.sim.chain.clip_actuator` (``sim.torque_limit`` only) or
  :func:`~fuzzy_mujoco.sim.actuators.actuate` (delay, then lag, then clip);
- disturbance: :func:`~fuzzy_mujoco.sim.references.disturbance` for today's mapping of kind ``none``,
  ``square`` or ``sinusoid``; :func:`~fuzzy_mujoco.sim.disturbances.disturbance_sum` for a list of terms
  or a new kind (``impulse``, ``step``, ``white``);
- events: :func:`~fuzzy_mujoco.sim.chain.no_events` or :func:`~fuzzy_mujoco.sim.chain.apply_events`.

Seeds. A random stream's seed is its own key when set (``sensor.noise.seed``, a white term's
``seed``: fixed, also inside a sweep, so two configs of a sweep can share their noise), else
``sim.seed`` (which a sweep sets per run), else 0. The streams of the sensor and of each white term
differ by their stream ids (:mod:`fuzzy_mujoco.sim.rng`), so one seed serves them all.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np

from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim.actuators import actuate, make_actuator
from fuzzy_mujoco.sim.disturbances import disturbance_sum, make_disturbance
from fuzzy_mujoco.sim.reference_build import make_reference
from fuzzy_mujoco.sim.references import (
    disturbance,
    disturbance_params,
    reference_params,
    sinusoid_reference,
)
from fuzzy_mujoco.sim.sensors import make_sensor, sense
from fuzzy_mujoco.sim.trajectories import reference_eval

LEGACY_DISTURBANCES = ("none", "square", "sinusoid")


def stream_seed(own: Any, cfg: Mapping[str, Any]) -> int:
    """The seed of a random stream: its own key, else ``sim.seed``, else 0."""
    if own is not None:
        return int(own)
    base = cfg["sim"].get("seed")
    return 0 if base is None else int(base)


def reference_stage(cfg: Mapping[str, Any], rmax: int, p: int) -> tuple[Any, Any]:
    """(stage, params) of y_d and its derivatives 0..rmax."""
    ref = cfg["reference"]
    if ref.get("type", "sinusoid") == "sinusoid":
        return sinusoid_reference, reference_params(cfg, rmax)
    return reference_eval, make_reference(ref, p, float(cfg["sim"]["duration"]))


def controller_period_steps(cfg: Mapping[str, Any]) -> int:
    """K: physics steps per controller update (``controller.period`` / ``sim.timestep``)."""
    return make_actuator(cfg["controller"].get("period"), None, None, None, 1, float(cfg["sim"]["timestep"])).period


def sensor_stage(cfg: Mapping[str, Any], degrees: tuple[int, ...], nx: int, every: int) -> tuple[Any, Any, bool]:
    """(stage, params, on): ``on`` is False for the identity sensor."""
    sc = cfg.get("sensor") or {}
    noise = sc.get("noise") or {}
    dt = float(cfg["sim"]["timestep"]) * every
    sp = make_sensor(sc, degrees, dt, stream_seed(noise.get("seed"), cfg))
    if sp is None:
        return C.ideal_sensor, C.IdealSensorParams(nx), False
    return sense, sp, True


def actuator_stage(cfg: Mapping[str, Any], p: int) -> tuple[Any, Any]:
    """(stage, params) of the command path: ZOH period, delay, lag, torque limit."""
    act = cfg.get("actuator") or {}
    ap = make_actuator(
        cfg["controller"].get("period"),
        act.get("delay"),
        act.get("time_constant"),
        cfg["sim"].get("torque_limit"),
        p,
        float(cfg["sim"]["timestep"]),
    )
    if ap.delay == 0 and ap.lag == 0:
        return C.clip_actuator, ap
    return actuate, ap._replace(use_limit=True)  # the applied u differs from the command: record u_cmd


def disturbance_stage(cfg: Mapping[str, Any], p: int) -> tuple[Any, Any]:
    """(stage, params) of d(t): today's stage for a single legacy term, else the sum of typed terms."""
    dc = cfg["disturbance"]
    if isinstance(dc, Mapping) and dc.get("type") in LEGACY_DISTURBANCES:
        return disturbance, disturbance_params(cfg)
    terms = [dc] if isinstance(dc, Mapping) else list(dc)
    seeded = [dict(t, seed=stream_seed(t.get("seed"), cfg)) for t in terms]
    dp = make_disturbance(seeded if not isinstance(dc, Mapping) else seeded[0], p)
    if dp is None:  # every term is `none`
        return disturbance, disturbance_params(
            {"disturbance": {"type": "none", "amplitude": [0.0] * p, "period": [1.0] * p, "phase": [0.0] * p}}
        )
    return disturbance_sum, dp


def events_stage(cfg: Mapping[str, Any], model: Any) -> tuple[Any, Any]:
    """(stage, params) of the ``events`` list, scheduled on the compiled ``model``."""
    events = cfg.get("events") or []
    if not events:
        return C.no_events, C.NoEvents(0)
    from fuzzy_mujoco.plants.unmodelled import event_arrays, event_schedule, event_views

    sched = event_schedule(events, model, float(cfg["sim"]["timestep"]), float(cfg["sim"]["duration"]))
    steps, fields, idx, values = event_arrays(sched)
    return C.apply_events, C.EventParams(steps, fields, idx, values, np.zeros(1, np.int64), event_views(model))
