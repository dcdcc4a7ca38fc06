"""fuzzy-mujoco: a MuJoCo testbed for the adaptive fuzzy controllers of Boulkroune et al. (2009).

The public API (:mod:`fuzzy_mujoco.api`) is imported on first use, so ``import fuzzy_mujoco`` stays cheap
(no MuJoCo, numba or rerun import until a run needs them)::

    import fuzzy_mujoco as fm
    r = fm.run("paper/ex1_controller3", overrides=["sim.duration=5"])
    r.save("runs/my-run"); r2 = fm.load_run("runs/my-run")
    [c.name for c in fm.list_controllers()]   # what controller.type accepts, as typed records

:data:`_PUBLIC` is the one list of the public names (``__all__``, this module's lazy imports, the
``TYPE_CHECKING`` imports below, :data:`fuzzy_mujoco.api.__all__` and docs/api.md are checked against it by
``tests/test_public_names.py``). ``fm.controllers`` and ``fm.plants`` are the subpackages (the plugin
interfaces); the listings are :func:`list_controllers` and :func:`list_plants` (docs/api.md says what changed).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

# ruff: noqa: F401  (the TYPE_CHECKING imports are the public names for type checkers; __all__ is computed)
if TYPE_CHECKING:  # the names of _PUBLIC, for type checkers and IDEs
    from fuzzy_mujoco.api import (
        ConfigInfo,
        ConfigLike,
        ConfigWarning,
        OverridesLike,
        PluginRecord,
        RerunOptions,
        RunResult,
        SweepResult,
        UnsuitableEnvironment,
        list_configs,
        list_controllers,
        list_plants,
        list_studies,
        load_config,
        load_run,
        run,
        sweep,
    )
    from fuzzy_mujoco.api.env import make_env
    from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError, PluginError
    from fuzzy_mujoco.study.benchmark_suite import benchmark
    from fuzzy_mujoco.study.compare import compare
    from fuzzy_mujoco.study.results import load_sweep

_API = "fuzzy_mujoco.api"
_PUBLIC: dict[str, str] = {
    "ConfigError": "fuzzy_mujoco.errors",
    "ConfigInfo": _API,
    "ConfigLike": _API,
    "ConfigWarning": _API,
    "FuzzyMujocoError": "fuzzy_mujoco.errors",
    "OverridesLike": _API,
    "PluginError": "fuzzy_mujoco.errors",
    "PluginRecord": _API,
    "RerunOptions": _API,
    "RunResult": _API,
    "SweepResult": _API,
    "UnsuitableEnvironment": _API,
    "benchmark": "fuzzy_mujoco.study.benchmark_suite",
    "compare": "fuzzy_mujoco.study.compare",
    "list_configs": _API,
    "list_controllers": _API,
    "list_plants": _API,
    "list_studies": _API,
    "load_config": _API,
    "load_run": _API,
    "load_sweep": "fuzzy_mujoco.study.results",
    "make_env": "fuzzy_mujoco.api.env",
    "run": _API,
    "sweep": _API,
}
"""The public names, each with the module that defines it: the one list (see the module docstring). The
study's names come from their own modules, not ``fuzzy_mujoco.study``, whose ``compare`` attribute becomes
the submodule once ``fuzzy_mujoco.study.compare`` is imported."""

__all__ = ["__version__", *_PUBLIC]

_SUBPACKAGES = ("controllers", "plants")
"""Imported on first access like the API, so ``fm.controllers.Controller`` works after ``import fuzzy_mujoco``."""


def __getattr__(name: str) -> Any:
    """Import the public API lazily (PEP 562)."""
    if name in _SUBPACKAGES:
        return importlib.import_module(f"fuzzy_mujoco.{name}")
    if name not in _PUBLIC:
        raise AttributeError(f"module 'fuzzy_mujoco' has no attribute {name!r}")
    value = getattr(importlib.import_module(_PUBLIC[name]), name)
    if _PUBLIC[name].startswith("fuzzy_mujoco.study."):  # their errors speak the API's words too (out=, by=)
        value = importlib.import_module("fuzzy_mujoco.api.words").speaks_api(value)
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
