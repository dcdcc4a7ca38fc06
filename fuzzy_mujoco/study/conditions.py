"""The benchmark's condition library: physical conditions written once, the same for every controller.

``fuzzy_mujoco/configs/benchmark/conditions.yaml`` holds the tasks, the controllers of the standard suite,
the conditions and the margin axes. A condition is a set of *facts* in physical units (encoder bits,
estimator cutoff in Hz, delay and periods in s, masses in kg, a mismatch in %); :data:`FACTS` turns each
fact into config keys by one function, whatever the controller. A controller contributes only its
``controller`` section and its own step; everything else (plant, reference, disturbance, sensing,
actuation, timing, horizon, tolerance) comes from the task and the condition.

Seeds (:func:`seed_draws`): seed ``s`` draws q1(0), q2(0) within ±``x0_spread`` of the task's x(0), the
square disturbance's phase in [0, 1) of its period and ``sim.seed`` (the noise streams) from
``SeedSequence([seeds.seed, s])``: every controller and condition sees the same n seeds (common random
numbers), so a difference between two controllers is not sampling noise.
"""

from __future__ import annotations

import copy
import hashlib
import json
import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_mujoco.errors import ConfigError

LIBRARY_NAME = "benchmark/conditions.yaml"
MAX_LIBRARY_BYTES = 200_000
MASS_KEYS = ("m1", "me", "I1", "Ie")  # the arm's masses and inertias (eq. 76) a mismatch scales


@dataclass
class Library:
    """A checked condition library (see the module docstring); ``text`` is what its hash covers."""

    source: str
    text: str
    raw: dict[str, Any]
    tasks: dict[str, dict[str, Any]]
    controllers: list[dict[str, Any]]
    conditions: list[dict[str, Any]]
    axes: list[dict[str, Any]]
    _steps: dict[str, float] = field(default_factory=dict)

    @property
    def n_seeds(self) -> int:
        return int(self.raw["seeds"]["n"])

    @property
    def passing(self) -> int:
        return int(self.raw["seeds"]["pass"])

    @property
    def cutoff_hz(self) -> float:
        return float(self.raw["estimator"]["cutoff_hz"])

    @property
    def fine_step(self) -> float:
        return float(self.raw["timing"]["fine_step"])

    @property
    def digest(self) -> str:
        """sha256 of the library's text: a changed condition invalidates every cached result."""
        return hashlib.sha256(self.text.encode("utf-8")).hexdigest()

    def condition(self, name: str) -> dict[str, Any]:
        for c in self.conditions:
            if c["name"] == name:
                return c
        raise ConfigError(f"no condition {name!r} in the library", source=self.source)


def _need(node: Any, key: str, kind: type | tuple[type, ...], source: str) -> Any:
    if not isinstance(node, kind):
        raise ConfigError(f"expected {getattr(kind, '__name__', kind)}, got {node!r}", key=key, source=source)
    return node


def load_library(path: str | Path | None = None) -> Library:
    """Read and check the condition library (default: the packaged one); ConfigError naming file and key."""
    from fuzzy_mujoco.config.loader import read_yaml
    from fuzzy_mujoco.io.resources import config_path

    p = Path(path) if path is not None else config_path(LIBRARY_NAME)
    source = str(p)
    if not p.is_file():
        raise ConfigError("no such condition library", source=source)
    if p.stat().st_size > MAX_LIBRARY_BYTES:
        raise ConfigError(f"file is larger than {MAX_LIBRARY_BYTES} bytes", source=source)
    text = p.read_text(encoding="utf-8")
    raw = _need(read_yaml(p), "<top>", dict, source)
    for key in ("task", "seeds", "estimator", "timing", "tasks", "controllers", "conditions", "axes"):
        if key not in raw:
            raise ConfigError("missing", key=key, source=source)
    tasks = _need(raw["tasks"], "tasks", dict, source)
    controllers = _need(raw["controllers"], "controllers", list, source)
    conditions = _need(raw["conditions"], "conditions", list, source)
    axes = _need(raw["axes"], "axes", list, source)
    for i, c in enumerate(conditions):
        where = f"conditions[{i}]"
        _need(c, where, dict, source)
        _need(c.get("name"), f"{where}.name", str, source)
        for fact in _need(c.get("facts", {}), f"{where}.facts", dict, source):
            if fact not in FACTS:
                raise ConfigError(
                    f"unknown fact; expected one of {', '.join(FACTS)}", key=f"{where}.facts.{fact}", source=source
                )
    for i, a in enumerate(axes):
        if a.get("name") not in FACTS:
            raise ConfigError(
                f"an axis is a fact; expected one of {', '.join(FACTS)}", key=f"axes[{i}].name", source=source
            )
        if not (
            isinstance(a.get("lo"), (int, float)) and isinstance(a.get("hi"), (int, float)) and 0 < a["lo"] < a["hi"]
        ):
            raise ConfigError("expected numbers 0 < lo < hi", key=f"axes[{i}]", source=source)
    for i, e in enumerate(controllers):
        check_entry(e, f"controllers[{i}]", source)
    return Library(source, text, raw, tasks, controllers, conditions, axes)


def check_entry(entry: Any, where: str, source: str) -> None:
    """A controller entry: ``name``, ``label`` and ``config`` (per task) or ``controller`` (a section)."""
    _need(entry, where, dict, source)
    _need(entry.get("name"), f"{where}.name", str, source)
    if ("config" in entry) == ("controller" in entry):
        raise ConfigError("expected exactly one of config (per task) or controller", key=where, source=source)
    if "controller" in entry:
        _need(entry["controller"], f"{where}.controller", dict, source)
    else:
        _need(entry["config"], f"{where}.config", dict, source)


# ---- facts: one function each, the same for every controller ---------------------------------------------

Ctx = dict[str, Any]  # what a fact may read: the library, the run's own controller step


def _set(tree: dict[str, Any], dotted: str, value: Any) -> None:
    node = tree
    *head, last = dotted.split(".")
    for k in head:
        node = node.setdefault(k, {})
    node[last] = value


def _on_grid(value: float, step: float) -> float:
    """``value`` rounded to a whole number (>= 0) of physics steps ``step`` (a delay or period is a FIFO of steps)."""
    return max(0, round(value / step)) * step


def _fine_timing(tree: dict[str, Any], ctx: Ctx) -> None:
    """The physics at the library's fine step; the controller keeps its own period (a multiple of it)."""
    fine = ctx["fine_step"]
    own = ctx["own_step"]
    _set(tree, "sim.timestep", fine)
    if tree.get("controller", {}).get("period") is None and own > fine * (1 + 1e-9):
        _set(tree, "controller.period", _on_grid(own, fine))


def fact_sensor_noise(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """Gaussian noise of std v on every sensed state entry (rad on angles, rad/s on rates)."""
    _set(tree, "sensor.noise.std", float(v))


def fact_encoder_bits(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """Encoders of v bits per revolution (2π/2^v rad per count); velocity by the library's estimator."""
    _set(tree, "sensor.quantization", 2.0 * math.pi / 2.0 ** int(v))
    _set(tree, "sensor.velocity", "difference")
    sensor = tree["sensor"]
    sensor.setdefault("velocity_cutoff", ctx["cutoff_hz"])


def fact_estimator_cutoff_hz(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """The cutoff (Hz) of the velocity estimator, instead of the library's."""
    _set(tree, "sensor.velocity_cutoff", float(v))


def fact_control_period(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """The controller samples and updates every v s (on the fine physics step; u held in between)."""
    fine = ctx["fine_step"]
    _set(tree, "controller.period", max(fine, _on_grid(float(v), fine)))
    _fine_timing(tree, ctx)


def fact_actuator_delay(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """The command reaches the motors v s late (on the fine physics step)."""
    _set(tree, "actuator.delay", _on_grid(float(v), ctx["fine_step"]))
    _fine_timing(tree, ctx)


def fact_actuator_lag(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """A first-order motor lag of time constant v s (on the fine physics step)."""
    _set(tree, "actuator.time_constant", float(v))
    _fine_timing(tree, ctx)


def fact_torque_limit(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """The applied torque is clipped to |u_i| <= v (N·m)."""
    _set(tree, "sim.torque_limit", float(v))


def fact_joint_friction(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """Coulomb friction of v N·m at each joint (MuJoCo's frictionloss)."""
    _set(tree, "plant.params.frictionloss", float(v))


def fact_payload_mass(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """A point mass of v kg at the end of link 2 from the start."""
    _set(tree, "plant.payload.mass", float(v))


def fact_payload_at(tree: dict[str, Any], v: list[float], ctx: Ctx) -> None:
    """[t, m]: a point mass of m kg picked up at the end of link 2 at t s."""
    t, m = float(v[0]), float(v[1])
    tree.setdefault("events", []).append({"t": t, "set": {"plant.payload.mass": m}})


def _scale_masses(tree: dict[str, Any], factor: float) -> None:
    params = tree.get("plant", {}).get("params")
    if tree.get("plant", {}).get("type") != "arm" or not isinstance(params, dict):
        raise ConfigError("a mass mismatch needs the arm task (its masses and inertias)", key="facts.mass_mismatch")
    for k in MASS_KEYS:
        params[k] = float(params[k]) * factor


def fact_mass_mismatch(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """The plant's masses and inertias (m1, me, I1, Ie) are v % above the paper's (what a model assumes)."""
    _scale_masses(tree, 1.0 + float(v) / 100.0)


def fact_mass_mismatch_minus(tree: dict[str, Any], v: float, ctx: Ctx) -> None:
    """The plant's masses and inertias are v % below the paper's."""
    _scale_masses(tree, 1.0 - float(v) / 100.0)


def fact_task(tree: dict[str, Any], v: str, ctx: Ctx) -> None:
    """Marker: the condition runs on task v (applied by :func:`run_config` before the other facts)."""


FACTS: dict[str, Callable[[dict[str, Any], Any, Ctx], None]] = {
    "task": fact_task,
    "sensor_noise": fact_sensor_noise,
    "encoder_bits": fact_encoder_bits,
    "estimator_cutoff_hz": fact_estimator_cutoff_hz,
    "control_period": fact_control_period,
    "actuator_delay": fact_actuator_delay,
    "actuator_lag": fact_actuator_lag,
    "torque_limit": fact_torque_limit,
    "joint_friction": fact_joint_friction,
    "payload_mass": fact_payload_mass,
    "payload_at": fact_payload_at,
    "mass_mismatch": fact_mass_mismatch,
    "mass_mismatch_minus": fact_mass_mismatch_minus,
}
FACT_ORDER = list(FACTS)  # facts apply in this order (the cutoff before the encoder's default)
FACT_ORDER.remove("estimator_cutoff_hz")
FACT_ORDER.insert(1, "estimator_cutoff_hz")


# ---- seeds and configs ------------------------------------------------------------------------------------


def seed_draws(lib: Library, s: int) -> dict[str, Any]:
    """What seed ``s`` draws: x(0) offsets of the two positions (rad), the disturbance phase, ``sim.seed``."""
    seeds = lib.raw["seeds"]
    rng = np.random.default_rng(np.random.SeedSequence([int(seeds["seed"]), int(s)]))
    spread = float(seeds["x0_spread"])
    dq = rng.uniform(-spread, spread, 2)
    return {
        "dq0": [float(dq[0]), float(dq[1])],
        "phase": float(rng.uniform(0.0, 1.0)),
        "sim_seed": int(rng.integers(2**31)),
    }


def controller_section(entry: Mapping[str, Any], task: str) -> tuple[dict[str, Any], float | None]:
    """(controller section, own sim.timestep or None) of a controller entry on a task (``step`` uses ``arm``'s)."""
    if "controller" in entry:
        return copy.deepcopy(dict(entry["controller"])), None
    from fuzzy_mujoco.study.expand import config_tree

    refs = entry["config"]
    ref = refs.get(task, refs.get("arm")) if task in ("arm", "step") else refs.get(task)
    if ref is None:
        raise ConfigError(f"no config for task {task!r}", key=f"controllers.{entry['name']}.config")
    tree = config_tree(ref, Path.cwd(), f"controllers.{entry['name']}.config.{task}", "condition library")
    return copy.deepcopy(tree["controller"]), (tree.get("sim") or {}).get("timestep")


def own_step(lib: Library, entry: Mapping[str, Any], task: str) -> float:
    """The physics step the controller runs at when no timing fact is set (its config's, else recommended)."""
    key = json.dumps([entry["name"], entry.get("controller"), entry.get("config"), task], sort_keys=True, default=repr)
    if key not in lib._steps:
        from fuzzy_mujoco.config.loader import resolve_plan

        tree = base_tree(lib, entry, task)
        lib._steps[key] = resolve_plan(tree, source=f"benchmark: {entry['name']}").sim.timestep
    return lib._steps[key]


def base_tree(lib: Library, entry: Mapping[str, Any], task: str) -> dict[str, Any]:
    """The nominal config tree of a controller on a task: the task, the horizon, the controller's section."""
    if task not in lib.tasks:
        raise ConfigError(f"no task {task!r}; expected one of {', '.join(lib.tasks)}", source=lib.source)
    tree = copy.deepcopy(lib.tasks[task])
    section, step = controller_section(entry, task)
    tree["controller"] = section
    tree["sim"] = {"duration": float(lib.raw["task"]["duration"]), "timestep": step, "integrator": "Euler"}
    tree["metrics"] = {"tracking_tolerance": float(lib.raw["task"]["tracking_tolerance"])}
    tree["output"] = {"timeseries": "off"}
    return tree


def run_config(
    lib: Library, entry: Mapping[str, Any], facts: Mapping[str, Any], s: int, sets: Sequence[str] = ()
) -> dict[str, Any]:
    """The raw config tree of one run: controller ``entry`` under ``facts``, seed ``s``, then ``sets`` (KEY=VALUE).

    ``sets`` are the controller's own overrides (``--set NAME:KEY=VALUE``); a key they set that a fact also
    sets is refused, so an override can never change a condition.
    """
    from fuzzy_mujoco.config.loader import parse_override

    task = str(facts.get("task", "arm"))
    tree = base_tree(lib, entry, task)
    for text in sets:
        parts, value = parse_override(text)
        if parts[0] not in ("controller", "sim") or parts[:2] in (["sim", "duration"], ["sim", "seed"]):
            raise ConfigError("a controller's --set may change controller.* or sim.timestep only", key=".".join(parts))
        _set(tree, ".".join(parts), value)
    ctx = {"fine_step": lib.fine_step, "cutoff_hz": lib.cutoff_hz, "own_step": own_step(lib, entry, task)}
    if tree["sim"]["timestep"] is not None:
        ctx["own_step"] = float(tree["sim"]["timestep"])
    for fact in FACT_ORDER:
        if fact in facts:
            FACTS[fact](tree, facts[fact], ctx)
    d = seed_draws(lib, s)
    x0 = list(tree["plant"]["x0"])
    x0[0] += d["dq0"][0]
    x0[2] += d["dq0"][1]
    tree["plant"]["x0"] = x0
    tree["disturbance"]["phase"] = d["phase"]
    tree["sim"]["seed"] = d["sim_seed"]
    return tree


FACT_WORDS = {
    "task": "task {v}",
    "sensor_noise": "sensor noise σ = {v} (rad, rad/s) on every state entry",
    "encoder_bits": "{v}-bit encoders (2π/2^{v} rad per count), velocity by the estimator",
    "estimator_cutoff_hz": "estimator cutoff {v} Hz",
    "control_period": "control period {v} s",
    "actuator_delay": "command delay {v} s",
    "actuator_lag": "motor lag τ = {v} s",
    "torque_limit": "|u_i| ≤ {v} N·m",
    "joint_friction": "Coulomb friction {v} N·m per joint",
    "payload_mass": "payload {v} kg at the end of link 2",
    "payload_at": "[t, m] = {v}: m kg picked up at t s",
    "mass_mismatch": "masses and inertias +{v} %",
    "mass_mismatch_minus": "masses and inertias −{v} %",
}


def describe(facts: Mapping[str, Any]) -> str:
    """The facts of a condition in words (the docs' table)."""
    return "; ".join(FACT_WORDS[f].format(v=facts[f]) for f in FACT_ORDER if f in facts) or "none"


def condition_rows(lib: Library) -> list[dict[str, Any]]:
    """One row per condition for the docs: name, label, facts in words, and the config keys they set
    (for a controller whose own step is 1 ms: a timing fact also sets its ``controller.period`` to that)."""
    rows = []
    entry = {"name": "(any)", "controller": {"type": "pd"}}
    for c in lib.conditions:
        facts = c.get("facts") or {}
        tree = base_tree(lib, entry, str(facts.get("task", "arm")))
        before = _flat(tree)
        ctx = {"fine_step": lib.fine_step, "cutoff_hz": lib.cutoff_hz, "own_step": 1e-3}
        for fact in FACT_ORDER:
            if fact in facts:
                FACTS[fact](tree, facts[fact], ctx)
        after = _flat(tree)
        keys = {k: v for k, v in after.items() if before.get(k) != v}
        rows.append({"name": c["name"], "label": c.get("label", c["name"]), "facts": describe(facts), "keys": keys})
    return rows


def _flat(tree: Any, prefix: str = "") -> dict[str, Any]:
    if isinstance(tree, dict):
        out: dict[str, Any] = {}
        for k, v in tree.items():
            out.update(_flat(v, f"{prefix}{k}."))
        return out
    return {prefix[:-1]: tree}
