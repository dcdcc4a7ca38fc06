"""Experiment configs: schema defaults, YAML files, ``--set`` overrides, validation and resolution.

The defaults are those of :mod:`fuzzy_mujoco.config.schema` (the paper's Example 1 with controller 1,
Section 5.1(a)). A YAML file and then each ``--set KEY=VALUE`` override them; the result is validated
against the schema of the chosen plant and controller and resolved (per-output scalars broadcast to
lists, the fuzzy inputs made explicit, ``sim.timestep`` the step actually used). The resolved config,
written to ``config.yaml`` in a run folder, runs the same experiment again.

Every problem raises :class:`ConfigError` naming the file, the dotted key and what was expected.
Notices that are not errors (a deprecated value, a step above the controller's stable one) go to the
``notices`` list the caller passes (the CLI prints them), or else to :func:`warnings.warn` as
:class:`ConfigWarning`.
"""

from __future__ import annotations

import ipaddress
import warnings as _warnings
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fuzzy_mujoco.config import schema
from fuzzy_mujoco.config.bounded_yaml import parse_yaml, read_yaml
from fuzzy_mujoco.config.plan_builder import (
    build_stages,
    key_tree_of,
    make_plan,
    output_options,
    plant_info_of,
    resolve_controller,
)
from fuzzy_mujoco.config.schema import ENGINES, INTEGRATORS, RERUN_MODES, Vec  # noqa: F401  (re-exported)
from fuzzy_mujoco.config.section_memo import plain_copy, validate_config
from fuzzy_mujoco.config.stage_checks import (
    check_disturbance_list,
    pop_disturbance_list,
    resolve_reference_file,
)
from fuzzy_mujoco.config.validator import (
    Context,
    count_nodes,
    suggest,
    url_host,
)
from fuzzy_mujoco.controllers import (
    available_controllers,
    get_controller_class,
)
from fuzzy_mujoco.errors import ConfigError, short_repr
from fuzzy_mujoco.io.run_folder import dump_config  # noqa: F401  (re-exported: config.yaml's text)
from fuzzy_mujoco.io.series_store import parse_stride
from fuzzy_mujoco.sim.run_plan import RunPlan

__all__ = [
    "ConfigWarning",
    "config_warnings",
    "dump_config",
    "load_config",
    "load_plan",
    "parse_override",
    "read_yaml",
    "rerun_stride",
    "resolve_config",
    "resolve_plan",
]


class ConfigWarning(UserWarning):
    """A config that runs but probably not as meant (a deprecated value, an unsafe step)."""


def parse_override(text: str) -> tuple[list[str], Any]:
    """``"a.b=VALUE"`` → (["a", "b"], VALUE parsed as YAML, bounded like a file)."""
    if not isinstance(text, str):
        raise ConfigError(f"expected KEY=VALUE, got {short_repr(text)}", source="--set")
    if "=" not in text:
        raise ConfigError(f"expected KEY=VALUE (e.g. sim.duration=5), got {short_repr(text)}", source="--set")
    key, raw = text.split("=", 1)
    parts = key.strip().split(".")
    if not all(parts):
        raise ConfigError(f"expected a dotted key like sim.timestep, got {short_repr(key)}", source="--set")
    key = ".".join(parts)
    try:
        value = parse_yaml(raw, "--set", key=key) if raw.strip() else None
    except ConfigError as exc:
        if exc.message.startswith("YAML syntax error"):
            raise ConfigError(f"value {short_repr(raw)} is not valid YAML", key=key, source="--set") from None
        raise
    return parts, value


def set_dotted(tree: dict, parts: list[str], value: Any, source: str) -> None:
    """``tree[parts[0]]...[parts[-1]] = value``, making mappings on the way; ConfigError below a non-mapping."""
    node = tree
    for i, k in enumerate(parts[:-1]):
        nxt = node.get(k)
        if nxt is None:
            nxt = node[k] = {}
        if not isinstance(nxt, dict):
            raise ConfigError(
                "cannot set a key below a value that is not a mapping", key=".".join(parts[: i + 1]), source=source
            )
        node = nxt
    node[parts[-1]] = value


def _flat_paths(keys: list[schema.Key]) -> set[str]:
    return {k.path for k in keys}


def _owner_hint(path: str, ctrl_type: str, plant_type: str) -> str:
    """For a key unknown here: `` — it belongs to controller.type X`` when another plugin has it."""
    if path.startswith("controller."):
        owners = []
        for name in available_controllers():
            if name == ctrl_type:
                continue
            try:
                paths = _flat_paths(schema.controller_keys(get_controller_class(name)))
            except Exception:  # noqa: BLE001, S112 - a broken third-party plugin must not hide the user's error  # nosec B112  # a broken plugin is skipped; the user's own error is still raised
                continue
            if any(p == path or path.startswith(p + ".") or p.startswith(path + ".") for p in paths):
                owners.append(name)
        if owners:
            return (
                f"; it belongs to controller.type {' or '.join(owners)}, this config has controller.type "
                f"{ctrl_type} (set controller.type: {owners[0]})"
            )
    if path.startswith("plant.params."):
        from fuzzy_mujoco.plants.plant import available_plants, get_plant_class

        param = path[len("plant.params.") :].split(".")[0]
        owners = [n for n in available_plants() if n != plant_type and param in get_plant_class(n).PARAM_DEFAULTS]
        if owners:
            return f"; it belongs to plant.type {' or '.join(owners)}, this config has plant.type {plant_type}"
    elif path.startswith("plant."):  # a plant-level key of another plant (plant.model of mjcf)
        from fuzzy_mujoco.plants.plant import available_plants, known_plant

        owners = [n for n in available_plants() if path in {k.path for k in getattr(known_plant(n), "KEYS", ())}]
        if owners:
            return f"; it belongs to plant.type {' or '.join(owners)}, this config has plant.type {plant_type}"
    return ""


def _plugins(raw: Mapping[str, Any]) -> tuple[Any, Any]:
    from fuzzy_mujoco.plants.plant import get_plant_class

    plant_raw = raw.get("plant", {}) or {}
    ctrl_raw = raw.get("controller", {}) or {}
    if not isinstance(plant_raw, dict):
        raise ConfigError(f"expected a mapping, got {short_repr(plant_raw)}", key="plant")
    if not isinstance(ctrl_raw, dict):
        raise ConfigError(f"expected a mapping, got {short_repr(ctrl_raw)}", key="controller")
    plant_type = plant_raw.get("type", "arm")
    try:  # a registered plant needs no scan of the installed entry points (~5 ms, once per config)
        plant_cls = get_plant_class(plant_type)
    except ConfigError:
        if not isinstance(plant_type, str):
            raise
        from fuzzy_mujoco.plants.plant import available_plants

        known = available_plants()  # built-ins and installed entry points
        raise ConfigError(
            f"unknown plant {plant_type!r}{suggest(plant_type, known)}; expected one of {', '.join(known)}"[:300],
            key="plant.type",
        ) from None
    ctrl_type = ctrl_raw.get("type", "direct")
    if not isinstance(ctrl_type, str):
        raise ConfigError(f"expected a controller name, got {short_repr(ctrl_type)}", key="controller.type")
    if len(ctrl_type) > 100:
        raise ConfigError(f"unknown controller {short_repr(ctrl_type)}", key="controller.type")
    return plant_cls, get_controller_class(ctrl_type)


MAX_RUN_STEPS = 1_000_000_000
"""Physics steps of one run whatever it records (bounded work: about an hour at 3.5 µs a step). Memory
does not grow with them (issue 10); what is recorded is bounded by ``schema.MAX_STEPS`` rows."""


def _resolve_timestep(cfg: dict, plant_cls: Any, ctrl_cls: Any) -> None:
    """``sim.timestep: null`` → the controller's recommended step for the plant; at least one step per run."""
    sim = cfg["sim"]
    if sim["timestep"] is None:
        from fuzzy_mujoco.plants.plant import timestep_advice

        recommended = timestep_advice(plant_cls, ctrl_cls)[0]
        sim["timestep"] = float(recommended) if recommended else schema.FALLBACK_TIMESTEP
    if sim["duration"] < sim["timestep"]:
        raise ConfigError(
            f"expected at least one physics step: {sim['duration']:g} s is shorter than sim.timestep = "
            f"{sim['timestep']:g} s",
            key="sim.duration",
        )
    steps = sim["duration"] / sim["timestep"]
    stride = parse_stride(cfg["output"].get("timeseries", "full"))
    rows = steps / stride if stride else 0.0
    what = "every step" if stride == 1 else f"one step in {stride}"
    if rows > schema.MAX_STEPS:
        raise ConfigError(
            f"{sim['duration']:g} s at sim.timestep = {sim['timestep']:g} s is {steps:.3g} steps; a run "
            f"records {what} (output.timeseries), so at most {schema.MAX_STEPS:,} recorded rows are "
            "accepted: record fewer (output.timeseries: every:K or off), shorten the run or lengthen "
            "the step",
            key="sim.duration",
        )
    if steps > MAX_RUN_STEPS:
        raise ConfigError(
            f"{sim['duration']:g} s at sim.timestep = {sim['timestep']:g} s is {steps:.3g} steps; at "
            f"most {MAX_RUN_STEPS:,} are accepted: shorten the run or lengthen the step",
            key="sim.duration",
        )


def resolve_config(
    raw: Mapping[str, Any],
    source: str = "<defaults>",
    notices: list[str] | None = None,
    base_dir: str | Path | None = None,
) -> dict[str, Any]:
    """Validate a raw config tree (file + overrides) and return the fully resolved config.

    Parameters
    ----------
    raw
        The config as plain data (a parsed YAML file with overrides applied, or a dict).
    source
        What the values came from, named in errors (a file, ``--set``).
    notices
        Where deprecation notices go; None: :func:`warnings.warn` as :class:`ConfigWarning`.
    base_dir
        The folder a relative ``reference.file`` is read from (the config file's); None: the working one.
    """
    return resolve_plan(raw, source, notices, base_dir).cfg


def resolve_plan(
    raw: Mapping[str, Any],
    source: str = "<defaults>",
    notices: list[str] | None = None,
    base_dir: str | Path | None = None,
) -> RunPlan:
    """:func:`resolve_config`, and the run's :class:`~fuzzy_mujoco.sim.run_plan.RunPlan`: every stage
    built once while validating (a builder's ConfigError names its key), ``RunPlan.cfg`` the resolved config."""
    try:
        count_nodes(raw)  # bounded before any copy or walk of a shared or self-containing structure
        raw = plain_copy(dict(raw))  # copy.deepcopy, faster for plain data
        plant_cls, ctrl_cls = _plugins(raw)
        plant_cls = plant_cls.for_config(raw.get("plant") or {}, base_dir)  # its shape may depend on its keys
        keys = key_tree_of(plant_cls, ctrl_cls)
        ctx = Context(p=plant_cls.P, n_state=len(plant_cls.STATE_NAMES), tree=keys)
        ctx.hint = lambda path: _owner_hint(path, ctrl_cls.name, plant_cls.name)
        terms = pop_disturbance_list(raw)
        # each distinct section walked once per process; controller read only, until resolve_controller replaces it
        cfg = validate_config(raw, keys, ctx, shared=("controller",))
        if terms is not None:
            cfg["disturbance"] = check_disturbance_list(terms, keys, ctx)
        plant_cls.validate_params(cfg["plant"]["params"])
        plant_cls.resolve(cfg["plant"])
        _resolve_timestep(cfg, plant_cls, ctrl_cls)
        resolve_reference_file(cfg, base_dir)
        stages = build_stages(cfg, plant_cls)  # validation is construction: each stage once, for the run
        cfg["controller"] = resolve_controller(ctrl_cls, cfg["controller"], plant_info_of(plant_cls))
        plan = make_plan(cfg, plant_cls, stages)
    except ConfigError as exc:
        if exc.source is None:
            exc.source = source
            exc.args = (str(exc),)
        raise
    _emit(ctx.notices, notices)
    return plan


def _emit(found: list[str], notices: list[str] | None) -> None:
    if notices is not None:
        notices.extend(found)
    else:
        for text in found:
            _warnings.warn(text, ConfigWarning, stacklevel=3)


def is_loopback(url: str) -> bool:
    """Whether a URL's host is this machine (``localhost`` or a loopback address); never resolves a name."""
    host = url_host(url)
    if host is None:
        return False
    if host.lower() == "localhost":
        return True
    try:
        return ipaddress.ip_address(host).is_loopback
    except ValueError:
        return False


def config_warnings(cfg: Mapping[str, Any]) -> list[str]:
    """Notices about a resolved config that runs but probably not as meant: a step above the stable one.

    Pure: the same resolved config (e.g. a run folder's ``config.yaml``) gives the same notices.
    """
    from fuzzy_mujoco.plants.plant import get_plant_class, timestep_advice

    ctrl_cls = get_controller_class(cfg["controller"]["type"])
    plant, dt = cfg["plant"]["type"], cfg["sim"]["timestep"]
    recommended, stable = timestep_advice(get_plant_class(plant), ctrl_cls)
    if stable is None or dt <= stable:
        return []
    safe = recommended or stable
    return [
        (
            f"sim.timestep: {dt:g} s is above the largest stable step of controller {ctrl_cls.name} on the "
            f"{plant} plant ({stable:g} s); the run may diverge: use sim.timestep={safe:g} (or leave it unset)"
        )
    ]


def _check_remote_url(cfg: Mapping[str, Any], path: Any, set_keys: set[str]) -> None:
    """A config file alone may not send data off the machine: a non-loopback URL needs the command line."""
    out = cfg["output"]
    url = out["rerun_url"]
    if path is None or out["rerun"] != "connect" or url is None or "output.rerun_url" in set_keys or is_loopback(url):
        return
    raise ConfigError(
        f"{short_repr(url_host(url))} is not this machine, and a config file may not send data off "
        "it by itself; pass the URL on the command line: --rerun connect URL (or --set "
        "output.rerun_url=URL)",
        key="output.rerun_url",
        source=str(path),
    )


def load_config(
    path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = (), notices: list[str] | None = None
) -> dict[str, Any]:
    """Defaults ← the YAML file at ``path`` (if any) ← each ``KEY=VALUE`` override; resolved.

    The resolved config of :func:`load_plan` (which see for the parameters and errors).
    """
    return load_plan(path, overrides, notices).cfg


def load_plan(
    path: str | Path | None = None, overrides: list[str] | tuple[str, ...] = (), notices: list[str] | None = None
) -> RunPlan:
    """Defaults ← the YAML file at ``path`` (if any) ← each ``KEY=VALUE`` override; resolved into the run's
    :class:`~fuzzy_mujoco.sim.run_plan.RunPlan` (``.cfg`` the resolved config).

    Parameters
    ----------
    notices
        Collects one-line notices (deprecated values, a step above the controller's stable one) for
        the caller to print; None: they go to :func:`warnings.warn` as :class:`ConfigWarning`.

    Raises
    ------
    ConfigError
        One line naming the file (or ``--set``), the dotted key and what was expected.
    """
    if isinstance(overrides, (str, bytes)):
        raise ConfigError("expected a list of KEY=VALUE strings, got one string", source="--set")
    raw: dict[str, Any] = read_yaml(path) if path is not None else {}
    source = str(path) if path is not None else "<defaults>"
    set_keys = set()
    for text in overrides:
        parts, value = parse_override(text)
        set_dotted(raw, parts, value, "--set")
        set_keys.add(".".join(parts))
    found: list[str] = []
    try:
        plan = resolve_plan(raw, source=source, notices=found, base_dir=Path(path).parent if path is not None else None)
        _check_remote_url(plan.cfg, path, set_keys)
    except ConfigError as exc:
        if exc.key and any(
            exc.key == k or exc.key.startswith((k + ".", k + "[")) or k.startswith(exc.key + ".") for k in set_keys
        ):
            if exc.source not in (None, source, "--set"):  # a file the value names (reference.file): keep it
                exc.message = f"{exc.message} (tried {exc.source})"
            exc.source = "--set"
            exc.args = (str(exc),)
        raise
    _emit(found + config_warnings(plan.cfg), notices)
    return plan


def rerun_stride(cfg: Mapping[str, Any]) -> int:
    """The k of ``output.rerun_every`` (``auto``: the smallest k with k·dt ≥ 1 ms)."""
    return output_options(cfg, float(cfg["sim"]["timestep"])).rerun_every
