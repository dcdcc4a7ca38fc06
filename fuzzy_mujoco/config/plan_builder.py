"""From a resolved config to its :class:`~fuzzy_mujoco.sim.run_plan.RunPlan`: every stage built once.

The loader calls :func:`build_stages` while it validates (a stage builder's ``ConfigError`` names its key:
validation is construction) and :func:`make_plan` once the controller section is resolved; a resolved
config from elsewhere (a run folder's ``config.yaml``, a sweep's row) becomes a plan by :func:`build_plan`.
Every stage is the identity (the one the paper's runs always had) when its keys are at their defaults, so
such a config compiles the same loop and gives the same doubles as before:

- reference: :func:`~fuzzy_mujoco.sim.references.sinusoid_reference` for ``reference.type: sinusoid``,
  :func:`~fuzzy_mujoco.sim.trajectories.reference_eval` for ``multisine``, ``step``, ``file`` (a CSV is
  parsed and its spline solved here, once per run);
- sensor: :func:`~fuzzy_mujoco.sim.chain.ideal_sensor` (the true state) or
  :func:`~fuzzy_mujoco.sim.sensors.sense` (noise, quantisation, a difference velocity), sampled once per
  controller update, so its sampling period T is ``controller.period`` (``sim.timestep`` without one);
- actuator: :func:`~fuzzy_mujoco.sim.chain.clip_actuator` (``sim.torque_limit`` only) or
  :func:`~fuzzy_mujoco.sim.actuators.actuate` (delay, then lag, then clip);
- disturbance: :func:`~fuzzy_mujoco.sim.references.disturbance` for a mapping of kind ``none``, ``square``
  or ``sinusoid``; :func:`~fuzzy_mujoco.sim.disturbances.disturbance_sum` for a list of terms or a new kind
  (``impulse``, ``step``, ``white``);
- events: scheduled on the model the plant will run (:func:`~fuzzy_mujoco.plants.unmodelled.event_schedule`).

Seeds. A random stream's seed is its own key when set (``sensor.noise.seed``, a white term's ``seed``:
fixed, also inside a sweep, so two configs of a sweep can share their noise), else ``sim.seed`` (which a
sweep sets per run), else 0. The streams of the sensor and of each white term differ by their stream ids
(:mod:`fuzzy_mujoco.sim.rng`), so one seed serves them all.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from fuzzy_mujoco.config.schema import RERUN_AUTO_PERIOD
from fuzzy_mujoco.config.section_memo import plain_copy, plain_load, plain_pickle
from fuzzy_mujoco.controllers.controller import PlantInfo
from fuzzy_mujoco.errors import ConfigError, short_repr
from fuzzy_mujoco.io.metrics import TRACKING_TOLERANCE
from fuzzy_mujoco.io.series_store import parse_stride
from fuzzy_mujoco.paper.filtered_error import tracker_params
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim.actuators import actuate, make_actuator
from fuzzy_mujoco.sim.disturbances import disturbance_sum, make_disturbance
from fuzzy_mujoco.sim.reference_build import make_reference
from fuzzy_mujoco.sim.references import disturbance, disturbance_params, reference_params, sinusoid_reference
from fuzzy_mujoco.sim.run_plan import OutputOptions, RunPlan, SimSettings, Stage, fresh_copy
from fuzzy_mujoco.sim.sensors import make_sensor, sense
from fuzzy_mujoco.sim.trajectories import reference_eval

LEGACY_DISTURBANCES = ("none", "square", "sinusoid")


def stream_seed(own: Any, seed: int | None) -> int:
    """The seed of a random stream: its own key, else ``sim.seed``, else 0."""
    if own is not None:
        return int(own)
    return 0 if seed is None else int(seed)


def plant_info_of(plant_cls: Any) -> PlantInfo:
    """The :class:`PlantInfo` a controller is built with (the plant's shape, as its class declares it)."""
    return PlantInfo(
        p=plant_cls.P, degrees=tuple(plant_cls.DEGREES), state_names=tuple(plant_cls.STATE_NAMES), plant=plant_cls.name
    )


def sim_settings(cfg: Mapping[str, Any], period_steps: int = 1) -> SimSettings:
    """The resolved ``sim`` section: ``sim.timestep`` is read here, once per run, and handed on from here."""
    sim = cfg["sim"]
    dt = float(sim["timestep"])
    limit = sim.get("torque_limit")
    return SimSettings(
        timestep=dt,
        duration=float(sim["duration"]),
        n_steps=int(round(float(sim["duration"]) / dt)),
        integrator=str(sim["integrator"]),
        seed=None if sim.get("seed") is None else int(sim["seed"]),
        engine=str(sim.get("engine", "auto")),
        divergence_bound=float(sim["divergence_bound"]),
        torque_limit=None if limit is None else tuple(float(v) for v in np.ravel(np.asarray(limit, float))),
        period_steps=int(period_steps),
    )


def output_options(cfg: Mapping[str, Any], timestep: float) -> OutputOptions:
    """The ``output`` section: the series' stride, compression, rerun mode, URL and stride (``auto``: for
    the physics step ``timestep``, s)."""
    out = cfg.get("output") or {}
    try:
        stride = parse_stride(out.get("timeseries", "full"))
    except ValueError as exc:
        raise ConfigError(str(exc), key="output.timeseries") from None
    every = out.get("rerun_every", "auto")
    if every == "auto":
        every = max(1, math.ceil(RERUN_AUTO_PERIOD / timestep - 1e-9))
    return OutputOptions(
        stride,
        bool(out.get("compress", False)),
        str(out.get("rerun", "off")),
        out.get("rerun_url"),
        int(every),
        str(out.get("progress", "auto")),
    )


def build_stages(cfg: Mapping[str, Any], plant_cls: Any) -> dict[str, Any]:
    """The ``sim`` settings and every realism stage of a resolved config, built once (raising the builder's
    ConfigError)."""

    degrees, nx = tuple(plant_cls.DEGREES), len(plant_cls.STATE_NAMES)
    sim, p = sim_settings(cfg), len(degrees)
    dt, seed = sim.timestep, sim.seed
    act = cfg.get("actuator") or {}
    ap = make_actuator(
        cfg["controller"].get("period"),
        act.get("delay"),
        act.get("time_constant"),
        cfg["sim"].get("torque_limit"),
        p,
        dt,
        horizon=sim.n_steps,
    )
    sim = sim._replace(period_steps=int(ap.period))
    actuator = (
        Stage(C.clip_actuator, ap) if ap.delay == 0 and ap.lag == 0 else Stage(actuate, ap._replace(use_limit=True))
    )
    sc = cfg.get("sensor") or {}
    sp = make_sensor(sc, degrees, dt * ap.period, stream_seed((sc.get("noise") or {}).get("seed"), seed))
    sensor = Stage(C.ideal_sensor, C.IdealSensorParams(nx)) if sp is None else Stage(sense, sp)
    ref = cfg["reference"]
    if ref.get("type", "sinusoid") == "sinusoid":
        reference = Stage(sinusoid_reference, reference_params(ref, max(degrees)))
    else:
        reference = Stage(reference_eval, make_reference(ref, p, sim.duration))
    return {
        "sim": sim,
        "reference": reference,
        "sensor": sensor,
        "sensed": sp is not None,
        "actuator": actuator,
        "disturbance": disturbance_stage(cfg["disturbance"], p, seed),
        "events": tuple(_events(cfg, plant_cls, sim)),
    }


def disturbance_stage(dc: Any, p: int, seed: int | None) -> Stage:
    """d(t): the legacy stage for a single ``none``/``square``/``sinusoid`` term, else the sum of typed terms."""

    if isinstance(dc, Mapping) and dc.get("type") in LEGACY_DISTURBANCES:
        return Stage(disturbance, disturbance_params(dc))
    terms = [dc] if isinstance(dc, Mapping) else list(dc)
    seeded = [dict(t, seed=stream_seed(t.get("seed"), seed)) if isinstance(t, Mapping) else t for t in terms]
    dp = make_disturbance(seeded if not isinstance(dc, Mapping) else seeded[0], p)
    if dp is None:  # every term is `none`
        none = {"type": "none", "amplitude": [0.0] * p, "period": [1.0] * p, "phase": [0.0] * p}
        return Stage(disturbance, disturbance_params(none))
    return Stage(disturbance_sum, dp)


def _events(cfg: Mapping[str, Any], plant_cls: Any, sim: SimSettings) -> list[tuple[int, str, int, float]]:
    """Payload, joint terms and events: the arm only; the events scheduled on the model they will change."""
    pl = cfg["plant"]
    events = cfg.get("events") or []
    if float(pl["payload"]["mass"]) == 0.0 and not events and pl["payload"]["offset"] == [0.0, 0.0, 0.0]:
        return []
    if not getattr(plant_cls, "UNMODELLED", False):  # the plant says what it supports
        raise ConfigError(
            "unmodelled dynamics and events need a plant that declares UNMODELLED (of the built-ins, the arm only), "
            f"not {short_repr(pl['type'])}",
            key="events" if events else "plant.payload.mass",
        )
    from fuzzy_mujoco.plants.unmodelled import _offset, event_schedule, model_from_config

    _offset(pl["payload"]["offset"], "plant.payload.offset")
    if not events:
        return []
    model = model_from_config(pl, events, sim.timestep, sim.integrator)
    return event_schedule(events, model, sim.timestep, sim.duration)


def make_plan(cfg: Mapping[str, Any], plant_cls: Any, stages: Mapping[str, Any]) -> RunPlan:
    """The plan of a resolved config whose stages :func:`build_stages` built."""
    info = plant_info_of(plant_cls)
    lam = np.asarray(cfg["controller"]["lambda"], float)
    metrics = cfg.get("metrics") or {}

    return RunPlan(
        sim=stages["sim"],
        info=info,
        reference=stages["reference"],
        sensor=stages["sensor"],
        actuator=stages["actuator"],
        disturbance=stages["disturbance"],
        events=stages["events"],
        sensed=bool(stages["sensed"]),
        lam=lam,
        tracker=tracker_of(lam, info.degrees, len(info.state_names)),
        event_list=tuple(cfg.get("events") or ()),
        output=output_options(cfg, stages["sim"].timestep),
        tolerance=float(metrics.get("tracking_tolerance", TRACKING_TOLERANCE)),
        plant=cfg["plant"],
        controller=cfg["controller"],
        cfg=dict(cfg) if not isinstance(cfg, dict) else cfg,
    )


def tracker_of(lam: np.ndarray, degrees: tuple[int, ...], nx: int) -> Any:
    """:func:`~fuzzy_mujoco.paper.filtered_error.tracker_params`, built once per distinct λ (bit for bit),
    relative degrees and state size (all it reads); each caller gets its own copy of its arrays."""
    tag = (lam.dtype.str, lam.shape, lam.tobytes(), tuple(int(r) for r in degrees), int(nx))
    kept = _TRACKERS.get(tag)
    if kept is None:
        if len(_TRACKERS) >= MEMO_SIZE:
            _TRACKERS.clear()
        kept = _TRACKERS[tag] = tracker_params(lam, degrees, nx)
    return fresh_copy(kept)


def build_plan(cfg: Mapping[str, Any] | RunPlan) -> RunPlan:
    """The plan of a resolved config (:func:`fuzzy_mujoco.config.loader.load_config`); a plan is returned as is."""
    if isinstance(cfg, RunPlan):
        return cfg
    from fuzzy_mujoco.plants.plant import plant_class

    plant_cls = plant_class(cfg["plant"])
    return make_plan(cfg, plant_cls, build_stages(cfg, plant_cls))


def with_output(plan: RunPlan, **changes: Any) -> RunPlan:
    """The same run with ``output`` keys changed (``timeseries="off"``, ``rerun="save"``); its config too."""
    cfg = dict(plan.cfg, output=dict(plan.cfg["output"], **changes))  # the other sections are shared, unchanged
    return dataclasses.replace(plan, output=output_options(cfg, plan.sim.timestep), cfg=cfg)


def with_duration(plan: RunPlan, duration: float) -> RunPlan:
    """The same run over ``duration`` s (its stages built again: a reference must cover the new span)."""
    cfg = dict(plan.cfg, sim=dict(plan.cfg["sim"], duration=float(duration)))
    return build_plan(cfg)


_KEY_TREES: dict[tuple[Any, Any], tuple[Any, dict[str, Any]]] = {}
_CONTROLLERS: dict[tuple[Any, bytes, str], tuple[Any, bytes | None]] = {}  # tag → (section, its pickle)
_TRACKERS: dict[tuple[Any, ...], Any] = {}  # (λ's dtype, shape and bytes, degrees, nx) → tracker_params
MEMO_SIZE = 64  # key trees (per plant and controller class) and resolved controller sections kept per process


def key_tree_of(plant_cls: Any, ctrl_cls: Any) -> dict[str, Any]:
    """The key tree of a config with this plant and controller (pure in the two classes and the schema's
    keys: built once each; the validator only reads it)."""
    from fuzzy_mujoco.config import schema

    tag = (plant_cls, ctrl_cls)
    kept = _KEY_TREES.get(tag)
    if kept is not None and kept[0] is schema.BASE_KEYS:  # the schema itself unchanged (tests patch it)
        return kept[1]
    keys = schema.key_tree(schema.config_keys(plant_cls, ctrl_cls))
    keys["controller"]["type"] = dataclasses.replace(keys["controller"]["type"], default=ctrl_cls.name)
    keys["plant"]["type"] = dataclasses.replace(keys["plant"]["type"], default=plant_cls.name)
    if len(_KEY_TREES) >= MEMO_SIZE:
        _KEY_TREES.clear()
    _KEY_TREES[tag] = (schema.BASE_KEYS, keys)
    return keys


def resolve_controller(ctrl_cls: Any, section: dict[str, Any], info: Any) -> dict[str, Any]:
    """``ctrl_cls.resolve(section, info)``, once per distinct checked section (a sweep's runs that vary only
    the plant, the reference or the seed share it); each caller gets its own copy."""

    # ``section`` may be the loader's memo of checked sections (section_memo): read only; a class's
    # resolve, which may fill it in place, gets a copy. The key is the section's pickle (plain data only:
    # two sections with one pickle are the same data), the kept section its pickle too (each hit loads a copy)
    data = plain_pickle(section)
    if data is None:  # not plain data: resolve it every time
        return ctrl_cls.resolve(plain_copy(section), info)
    tag = (ctrl_cls, data, repr(info))
    kept = _CONTROLLERS.get(tag)
    if kept is None:
        if len(_CONTROLLERS) >= MEMO_SIZE:
            _CONTROLLERS.clear()
        out = ctrl_cls.resolve(plain_load(data), info)
        out_data = plain_pickle(out)
        kept = _CONTROLLERS[tag] = (plain_load(out_data) if out_data is not None else plain_copy(out), out_data)
    return plain_load(kept[1]) if kept[1] is not None else plain_copy(kept[0])
