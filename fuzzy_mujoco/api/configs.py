"""Turning what a caller passes (a path, a packaged name, a dict, a loaded config; overrides) into a config."""

from __future__ import annotations

import copy
import os
import sys
import warnings
from collections.abc import Mapping, Sequence
from typing import TYPE_CHECKING, Any, Union

import yaml

from fuzzy_mujoco.errors import ConfigError, one_line

if TYPE_CHECKING:
    from fuzzy_mujoco.sim.run_plan import RunPlan

ConfigLike = Union[str, "os.PathLike[str]", Mapping[str, Any], "RunPlan", None]
"""A YAML path, a packaged experiment name (``paper/ex1_controller3``), a config tree, a loaded config or
a run's plan (:func:`fuzzy_mujoco.config.loader.load_plan`); None for the built-in defaults (Example 1 with
controller 1)."""

OverridesLike = Sequence[str] | Mapping[str, Any] | None
"""``["sim.duration=5", ...]`` (YAML values, as ``--set``) or ``{"sim.duration": 5, ...}`` (dotted keys)."""

_EXPECTED = "expected a list of KEY=VALUE strings or a dict of dotted keys"


def _short(v: Any, limit: int = 60) -> str:
    text = repr(v)
    return text if len(text) <= limit else text[: limit - 3] + "..."


def _yaml_value(key: str, value: Any) -> str:
    """The YAML text of one dict override value, so that it reads back as the same value."""
    if hasattr(value, "tolist"):  # numpy scalars and arrays
        value = value.tolist()
    try:
        text = yaml.safe_dump([value], default_flow_style=True, width=1 << 30).strip()
    except yaml.YAMLError:
        raise ConfigError(
            f"expected a YAML value (number, string, list, mapping), got {_short(value)}", key=key, source="overrides"
        ) from None
    return text[1:-1]


def override_strings(overrides: OverridesLike) -> list[str]:
    """``overrides`` as ``KEY=VALUE`` strings, each checked for its ``=`` and a dotted key.

    Raises
    ------
    ConfigError
        For a bare string (not a list), a non-string item or key, or an item without ``=``.
    """
    if overrides is None:
        return []
    if isinstance(overrides, (str, bytes)):
        raise ConfigError(f"{_EXPECTED}, got the string {_short(overrides)}; wrap it in a list", source="overrides")
    if isinstance(overrides, Mapping):
        out = []
        for key, value in overrides.items():
            if not isinstance(key, str) or not key or "=" in key:
                raise ConfigError(f"{_EXPECTED}; the key {_short(key)} is not a dotted key", source="overrides")
            out.append(f"{key}={_yaml_value(key, value)}")
        return out
    if not isinstance(overrides, (list, tuple)):
        raise ConfigError(f"{_EXPECTED}, got {type(overrides).__name__}", source="overrides")
    for item in overrides:
        if not isinstance(item, str):
            raise ConfigError(f"{_EXPECTED}; the item {_short(item)} is not a string", source="overrides")
        if "=" not in item:
            raise ConfigError(
                f"expected KEY=VALUE, got {_short(item)} (no '='), e.g. --set sim.duration=5", source="--set"
            )
    return list(overrides)


def override_keys(strings: Sequence[str]) -> set[str]:
    """The dotted keys of ``KEY=VALUE`` strings."""
    return {s.split("=", 1)[0].strip() for s in strings}


def _load(config: ConfigLike, strings: list[str]) -> Any:
    """The :class:`~fuzzy_mujoco.sim.run_plan.RunPlan` of ``config`` with the overrides ``strings``."""
    from fuzzy_mujoco.api.catalog import config_source
    from fuzzy_mujoco.config.loader import load_plan, parse_override, resolve_plan, set_dotted
    from fuzzy_mujoco.sim.run_plan import RunPlan

    if isinstance(config, RunPlan):  # a loaded plan: as it is, or its config with the overrides
        if not strings:
            return config
        config = config.cfg
    if config is None:
        return load_plan(None, strings)
    if isinstance(config, (str, os.PathLike)):
        return load_plan(config_source(os.fspath(config)), strings)
    if isinstance(config, Mapping):
        tree = copy.deepcopy(dict(config))
        for text in strings:
            parts, value = parse_override(text)
            set_dotted(tree, parts, value, "overrides")
        return resolve_plan(tree, source="<dict>")
    raise ConfigError(
        f"expected a path, a packaged experiment name, a dict or a loaded config, got {type(config).__name__}",
        source="config",
    )


def load(config: ConfigLike = None, overrides: OverridesLike = None) -> tuple[dict[str, Any], list[str]]:
    """The resolved config of ``config`` with ``overrides``, and the config warnings (one line each)."""
    plan, found = load_plan(config, overrides)
    return plan.cfg, found


def load_plan(config: ConfigLike = None, overrides: OverridesLike = None) -> tuple[Any, list[str]]:
    """The run's :class:`~fuzzy_mujoco.sim.run_plan.RunPlan` (``.cfg`` its resolved config) and the config
    warnings (one line each).

    Warnings are what the loader reports through :mod:`warnings` or a ``config_warnings(cfg)`` function.

    Raises
    ------
    ConfigError
        One line naming the file (or ``--set``/``overrides``), the key and what was expected.
    """
    strings = override_strings(overrides)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        plan = _load(config, strings)
    found = [
        one_line(str(w.message))
        for w in caught
        if not issubclass(w.category, (DeprecationWarning, PendingDeprecationWarning))
        or "fuzzy_mujoco" in str(w.filename)
    ]
    from fuzzy_mujoco.config import loader

    extra = getattr(loader, "config_warnings", None)
    if callable(extra):
        found += [one_line(str(w)) for w in extra(plan.cfg) if one_line(str(w)) not in found]  # nosec B610  # not Django; `extra` is a local list of loader warnings
    return plan, found


PACKAGE_DIR = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def warn_config(found: Sequence[str]) -> None:
    """Send config warnings through :mod:`warnings` as ``ConfigWarning``, attributed to the caller's line
    (the first frame outside this package, so a filter on the user's module applies)."""
    from fuzzy_mujoco.config.loader import ConfigWarning

    level, frame = 2, sys._getframe(1)  # stacklevel 2 is the caller of warn_config
    while frame is not None and os.path.abspath(frame.f_code.co_filename).startswith(PACKAGE_DIR + os.sep):
        level, frame = level + 1, frame.f_back  # type: ignore[assignment]
    for text in found:
        warnings.warn(text, ConfigWarning, stacklevel=level)


def list_studies() -> list[tuple[str, str]]:
    """(name, description) of the packaged sweep specs, e.g. ``("studies/timestep", "the six ...")``.

    A name works as ``fm.sweep(name)`` and ``fuzzy-mujoco sweep NAME`` from any folder.
    """
    from fuzzy_mujoco.api.catalog import CONFIGS_DIR

    out = []
    for path in sorted((CONFIGS_DIR / "studies").glob("*.yaml")):
        try:
            raw = yaml.safe_load(path.read_text(encoding="utf-8")) or {}
        except (OSError, yaml.YAMLError):
            raw = {}
        desc = raw.get("description", "") if isinstance(raw, dict) else ""
        out.append((f"studies/{path.stem}", str(desc)))
    return out


def load_config(config: ConfigLike = None, overrides: OverridesLike = None) -> dict[str, Any]:
    """The resolved config of a path, a packaged name, a dict or a loaded config, with overrides.

    Parameters
    ----------
    config
        A YAML path (an existing path wins), a packaged experiment name such as ``paper/ex1_controller3``
        (with or without ``.yaml``; :func:`fuzzy_mujoco.list_configs`), a config tree or a loaded config;
        None for the built-in defaults.
    overrides
        ``["sim.duration=5"]`` (YAML values) or ``{"sim.duration": 5}`` (dotted keys).

    Returns
    -------
    dict
        The fully resolved config (every key present, per-output values as lists).

    Raises
    ------
    ConfigError
        One line naming the file, the key and what was expected.

    Warns
    -----
    ConfigWarning
        A config that runs but probably not as meant (a step above the controller's stable one).
    """
    cfg, found = load(config, overrides)
    warn_config(found)
    return cfg
