"""Experiment configs: built-in defaults, YAML files, ``--set`` overrides, validation.

The built-in defaults are the paper's Example 1 with controller 1 (Section 5.1(a)). A YAML
file and then each ``--set KEY=VALUE`` override them; the result is validated against the
defaults' shape (every key known, every value of the default's type and in range) and
resolved (per-output scalars broadcast to lists, the fuzzy inputs made explicit). The resolved
config, written to ``config.yaml`` in a run folder, runs the same experiment again.

Every problem raises :class:`ConfigError` naming the file, the dotted key and what was expected.
"""

from __future__ import annotations

import copy
import difflib
import math
import re
from pathlib import Path
from typing import Any, Mapping

import yaml

from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.controllers import PlantInfo, get_controller_class
from fuzzy_mujoco.controllers.fuzzy_terms import Vec
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim.references import DISTURBANCE_KINDS, REFERENCE_KINDS

RERUN_MODES = ("off", "save", "spawn", "connect")
INTEGRATORS = ("Euler", "implicitfast", "implicit", "RK4")
ENGINES = ("auto", "compiled", "interpreted", "reference")  # reference: deprecated alias of interpreted

BASE_DEFAULTS: dict[str, Any] = {
    "plant": {"type": "arm", "control_direction": 1, "x0": None, "params": None},
    "sim": {
        "duration": paper.DURATION,  # s, Figs. 2-7
        "timestep": 0.001,  # s; chosen (the paper prints none)
        "integrator": "Euler",
        "divergence_bound": 1.0e6,  # |x_j| beyond this ends the run as diverged
        "torque_limit": None,  # null, or |u_i| ≤ limit_i (per output): the actuators saturate
        "engine": "auto",  # auto: compiled when supported, else the numpy reference
    },
    "reference": {
        "type": "sinusoid",
        "amplitude": Vec(paper.YD_AMPLITUDE),
        "frequency": Vec(paper.YD_FREQUENCY),
        "phase": Vec(0.0),
        "offset": Vec(0.0),
    },
    "disturbance": {
        "type": "square",
        "amplitude": Vec(paper.DISTURBANCE_AMPLITUDE),
        "period": Vec(paper.DISTURBANCE_PERIOD),
        "phase": Vec(0.0),
    },
    "controller": {"type": "direct"},
    # rerun_every: stream every k-th step to rerun; "auto" (null) = the smallest k with k·dt ≥ 1 ms
    "output": {"rerun": "off", "rerun_url": None, "rerun_every": None, "progress": "auto"},
}

BASE_CONSTRAINTS: dict[str, Any] = {
    "plant.control_direction": (1, -1),
    "sim.duration": "positive",
    "sim.timestep": "positive",
    "sim.integrator": INTEGRATORS,
    "sim.divergence_bound": "positive",
    "sim.engine": ENGINES,
    "reference.type": REFERENCE_KINDS,
    "disturbance.type": DISTURBANCE_KINDS,
    "disturbance.period": "positive",
    "output.rerun": RERUN_MODES,
    "output.progress": ("auto", "on", "off"),
}


def _suggest(key: str, options: list[str]) -> str:
    close = difflib.get_close_matches(key, options, n=1)
    return f" (did you mean {close[0]!r}?)" if close else ""


def _type_name(default: Any) -> str:
    if isinstance(default, Vec):
        return "a number or a list of one number per output"
    if isinstance(default, bool):
        return "true or false"
    if isinstance(default, int):
        return "an integer"
    if isinstance(default, float):
        return "a number"
    if isinstance(default, str):
        return "a string"
    if isinstance(default, dict):
        return "a mapping"
    return "a value"


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


_FLOAT_TEXT = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+$")


def _numeric_text(v: Any) -> Any:
    # YAML 1.1 reads "5e-4" (no dot) as a string; take it as the number it plainly is.
    if isinstance(v, str) and _FLOAT_TEXT.match(v.strip()):
        return float(v)
    return v


def _check_leaf(value: Any, default: Any, key: str, p: int) -> Any:
    """Type-check one value against its default; return it in canonical form."""
    bad = ConfigError(f"expected {_type_name(default)}, got {value!r}", key=key)
    if isinstance(default, float):
        value = [_numeric_text(v) for v in value] if isinstance(value, list) else _numeric_text(value)
    if isinstance(default, Vec):
        vals = [value] * p if _is_number(value) else value
        if not isinstance(vals, list) or not all(_is_number(v) for v in vals):
            raise bad
        if len(vals) != p:
            raise ConfigError(f"expected {p} values (one per output), got {len(vals)}", key=key)
        out = [float(v) for v in vals]
        if not all(math.isfinite(v) for v in out):
            raise ConfigError(f"expected finite numbers, got {value!r}", key=key)
        return out
    if isinstance(default, bool):
        if not isinstance(value, bool):
            raise bad
        return value
    if isinstance(default, int):
        if not isinstance(value, int) or isinstance(value, bool):
            raise bad
        return value
    if isinstance(default, float):
        if not _is_number(value) or not math.isfinite(value):
            raise ConfigError(f"expected a finite number, got {value!r}", key=key)
        return float(value)
    if isinstance(default, str):
        if not isinstance(value, str):
            raise bad
        return value
    return value  # None default: free-form, checked by its consumer


def _check_constraint(value: Any, rule: Any, key: str) -> None:
    vals = value if isinstance(value, list) else [value]
    if isinstance(rule, tuple):
        if value not in rule:
            raise ConfigError(f"expected one of {', '.join(map(str, rule))}, got {value!r}", key=key)
    elif rule == "positive":
        if not all(v > 0 for v in vals):
            raise ConfigError(f"expected a positive finite number, got {value!r}", key=key)
    elif rule == "nonnegative":
        if not all(v >= 0 for v in vals):
            raise ConfigError(f"expected a non-negative number, got {value!r}", key=key)
    elif rule.startswith("int>="):
        lo = int(rule[5:])
        if not all(isinstance(v, int) and v >= lo for v in vals):
            raise ConfigError(f"expected an integer >= {lo}, got {value!r}", key=key)


def _validate(tree: Any, defaults: Mapping[str, Any], constraints: Mapping[str, Any], prefix: str, p: int) -> dict:
    """Check ``tree`` against ``defaults`` recursively; return defaults overlaid with ``tree``."""
    if not isinstance(tree, dict):
        raise ConfigError(f"expected a mapping, got {tree!r}", key=prefix or None)
    for k in tree:
        if not isinstance(k, str) or k not in defaults:
            where = f"{prefix}.{k}" if prefix else str(k)
            raise ConfigError(f"unknown key{_suggest(str(k), list(defaults))}", key=where)
    out: dict[str, Any] = {}
    for k, default in defaults.items():
        key = f"{prefix}.{k}" if prefix else k
        if isinstance(default, dict) and default:
            out[k] = _validate(tree.get(k, {}), default, constraints, key, p)
            continue
        value = tree.get(k, default)
        if isinstance(default, dict):  # empty-dict default: a free-form mapping
            if not isinstance(value, dict):
                raise ConfigError(f"expected a mapping, got {value!r}", key=key)
            out[k] = copy.deepcopy(value)
            continue
        out[k] = _check_leaf(value, default, key, p)
        if key in constraints and out[k] is not None:
            _check_constraint(out[k], constraints[key], key)
    return out


def read_yaml(path: str | Path) -> dict[str, Any]:
    """Read one YAML mapping with the safe loader (no ``!!python`` tags execute)."""
    path = Path(path)
    src = str(path)
    if not path.exists():
        raise ConfigError("file not found", source=src)
    if path.is_dir():
        raise ConfigError("is a folder, expected a YAML file", source=src)
    try:
        text = path.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read: {exc.__class__.__name__}: {exc}", source=src) from None
    try:
        data = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}: " if mark else ""
        problem = getattr(exc, "problem", None) or str(exc).splitlines()[0]
        raise ConfigError(f"YAML syntax error: {where}{problem}", source=src) from None
    if data is None:
        return {}
    if not isinstance(data, dict):
        raise ConfigError(f"expected a mapping at the top level, got {type(data).__name__}", source=src)
    return data


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b=VALUE"`` → (["a", "b"], VALUE parsed as YAML)."""
    if "=" not in text:
        raise ConfigError(f"expected KEY=VALUE, got {text!r}", source="--set")
    key, raw = text.split("=", 1)
    parts = key.strip().split(".")
    if not all(parts):
        raise ConfigError(f"expected a dotted key like sim.timestep, got {key!r}", source="--set")
    try:
        value = yaml.safe_load(raw) if raw.strip() else None
    except yaml.YAMLError:
        raise ConfigError(f"value {raw!r} is not valid YAML", key=key, source="--set") from None
    return parts, value


def _set(tree: dict, parts: list[str], value: Any, source: str) -> None:
    node = tree
    for i, k in enumerate(parts[:-1]):
        nxt = node.get(k)
        if nxt is None:
            nxt = node[k] = {}
        if not isinstance(nxt, dict):
            raise ConfigError("cannot set a key below a value that is not a mapping", key=".".join(parts[: i + 1]), source=source)
        node = nxt
    node[parts[-1]] = value


def _normalise_rerun(tree: dict) -> None:
    # YAML 1.1 reads a bare ``off`` / ``on`` as false / true; take them as the modes they spell.
    out = tree.get("output")
    if isinstance(out, dict):
        if out.get("rerun") is False:
            out["rerun"] = "off"
        if isinstance(out.get("progress"), bool):
            out["progress"] = "on" if out["progress"] else "off"


def resolve_config(raw: Mapping[str, Any], source: str = "<defaults>") -> dict[str, Any]:
    """Validate a raw config tree (file + overrides) and return the fully resolved config."""
    from fuzzy_mujoco.plants.plant import get_plant_class

    raw = copy.deepcopy(dict(raw))
    _normalise_rerun(raw)
    try:
        plant_raw = raw.get("plant", {}) or {}
        ctrl_raw = raw.get("controller", {}) or {}
        if not isinstance(plant_raw, dict):
            raise ConfigError(f"expected a mapping, got {plant_raw!r}", key="plant")
        if not isinstance(ctrl_raw, dict):
            raise ConfigError(f"expected a mapping, got {ctrl_raw!r}", key="controller")
        plant_cls = get_plant_class(plant_raw.get("type", BASE_DEFAULTS["plant"]["type"]))
        ctrl_type = ctrl_raw.get("type", BASE_DEFAULTS["controller"]["type"])
        if not isinstance(ctrl_type, str):
            raise ConfigError(f"expected a controller name, got {ctrl_type!r}", key="controller.type")
        ctrl_cls = get_controller_class(ctrl_type)
        defaults = copy.deepcopy(BASE_DEFAULTS)
        defaults["plant"]["params"] = dict(plant_cls.PARAM_DEFAULTS) or {}
        defaults["plant"]["x0"] = [float(v) for v in plant_cls.X0_DEFAULT]
        defaults["controller"] = {"type": ctrl_type, **copy.deepcopy(ctrl_cls.DEFAULTS)}
        constraints = dict(BASE_CONSTRAINTS)
        constraints.update({f"plant.params.{k}": v for k, v in plant_cls.PARAM_CONSTRAINTS.items()})
        constraints.update({f"controller.{k}": v for k, v in ctrl_cls.CONSTRAINTS.items()})
        cfg = _validate(raw, defaults, constraints, "", plant_cls.P)
        x0 = cfg["plant"]["x0"]
        n = len(plant_cls.STATE_NAMES)
        if not isinstance(x0, list) or len(x0) != n or not all(_is_number(v) and math.isfinite(v) for v in x0):
            raise ConfigError(f"expected a list of {n} finite numbers, got {x0!r}", key="plant.x0")
        cfg["plant"]["x0"] = [float(v) for v in x0]
        plant_cls.validate_params(cfg["plant"]["params"])
        cfg["sim"]["torque_limit"] = _torque_limit(cfg["sim"]["torque_limit"], plant_cls.P)
        info = plant_info(cfg)
        cfg["controller"] = ctrl_cls.resolve(cfg["controller"], info)
        every = cfg["output"]["rerun_every"]
        if every is None:
            every = cfg["output"]["rerun_every"] = "auto"
        if not (every == "auto" or (isinstance(every, int) and not isinstance(every, bool) and every >= 1)):
            raise ConfigError(f"expected auto or an integer >= 1, got {every!r}", key="output.rerun_every")
        if cfg["output"]["rerun"] == "connect" and cfg["output"]["rerun_url"] is not None:
            if not isinstance(cfg["output"]["rerun_url"], str):
                raise ConfigError("expected a URL string", key="output.rerun_url")
    except ConfigError as exc:
        if exc.source is None:
            exc.source = source
            exc.args = (str(exc),)
        raise
    return cfg


def _torque_limit(value: Any, p: int) -> list[float] | None:
    if value is None:
        return None
    value = [_numeric_text(v) for v in value] if isinstance(value, list) else _numeric_text(value)
    vals = [value] * p if _is_number(value) else value
    if not (isinstance(vals, list) and len(vals) == p and all(_is_number(v) and v > 0 for v in vals)):
        raise ConfigError(f"expected null, a positive number or {p} positive numbers, got {value!r}",
                          key="sim.torque_limit")
    return [float(v) for v in vals]


RERUN_AUTO_PERIOD = 1e-3  # s: "auto" streams to rerun at most at 1 kHz of simulated time


def rerun_stride(cfg: Mapping[str, Any]) -> int:
    """The k of ``output.rerun_every`` (``auto``: the smallest k with k·dt ≥ 1 ms)."""
    every = cfg["output"]["rerun_every"]
    if every == "auto":
        return max(1, math.ceil(RERUN_AUTO_PERIOD / cfg["sim"]["timestep"] - 1e-9))
    return int(every)


def plant_info(cfg: Mapping[str, Any]) -> PlantInfo:
    """The PlantInfo a controller is built with, from a resolved config."""
    from fuzzy_mujoco.plants.plant import get_plant_class

    cls = get_plant_class(cfg["plant"]["type"])
    return PlantInfo(p=cls.P, degrees=cls.DEGREES, state_names=cls.STATE_NAMES)


def load_config(path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = ()) -> dict[str, Any]:
    """Defaults ← the YAML file at ``path`` (if any) ← each ``KEY=VALUE`` override; resolved.

    Raises
    ------
    ConfigError
        One line naming the file (or ``--set``), the dotted key and what was expected.
    """
    raw: dict[str, Any] = read_yaml(path) if path is not None else {}
    source = str(path) if path is not None else "<defaults>"
    set_keys = set()
    for text in overrides:
        parts, value = parse_override(text)
        _set(raw, parts, value, "--set")
        set_keys.add(".".join(parts))
    try:
        return resolve_config(raw, source=source)
    except ConfigError as exc:
        if exc.key and any(exc.key == k or exc.key.startswith(k + ".") or k.startswith(exc.key + ".") for k in set_keys):
            exc.source = "--set"
            exc.args = (str(exc),)
        raise


def dump_config(cfg: Mapping[str, Any]) -> str:
    """The resolved config as YAML text (plain types only)."""
    return yaml.safe_dump(_plain(cfg), sort_keys=False, default_flow_style=None)


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, Vec):
        return float(v)
    return v
