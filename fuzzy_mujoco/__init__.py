"""fuzzy-mujoco: a MuJoCo testbed for the adaptive fuzzy controllers of Boulkroune et al. (2009).

The public API (:mod:`fuzzy_mujoco.api`) is imported on first use, so ``import fuzzy_mujoco`` stays cheap
(no MuJoCo, numba or rerun import until a run needs them)::

    import fuzzy_mujoco as fm
    r = fm.run("paper/ex1_controller3", overrides=["sim.duration=5"])
    r.save("runs/my-run"); r2 = fm.load_run("runs/my-run")
"""

from __future__ import annotations

import importlib
import sys
import types
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:  # the names below, for type checkers and IDEs
    from fuzzy_mujoco.api import (
        ConfigInfo,
        ConfigLike,
        ConfigWarning,
        OverridesLike,
        RerunOptions,
        RunResult,
        SweepResult,
        UnsuitableEnvironment,
        controllers,
        list_configs,
        list_studies,
        load_config,
        load_run,
        plants,
        run,
        sweep,
    )
    from fuzzy_mujoco.api.env import make_env
    from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError, PluginError
    from fuzzy_mujoco.study import benchmark, compare, load_sweep  # type: ignore[no-redef]  # mypy sees the submodule too

_API = (
    "ConfigInfo",
    "ConfigLike",
    "ConfigWarning",
    "OverridesLike",
    "RerunOptions",
    "RunResult",
    "SweepResult",
    "UnsuitableEnvironment",
    "controllers",
    "list_configs",
    "list_studies",
    "load_config",
    "load_run",
    "plants",
    "run",
    "sweep",
)
_ERRORS = ("ConfigError", "FuzzyMujocoError", "PluginError")
_STUDY = {
    "benchmark": "fuzzy_mujoco.study.benchmark_suite",
    "compare": "fuzzy_mujoco.study.compare",
    "load_sweep": "fuzzy_mujoco.study.results",
}
"""Name → the module defining it (not ``fuzzy_mujoco.study``, whose ``compare`` attribute becomes the
submodule once ``fuzzy_mujoco.study.compare`` is imported)."""

__all__ = [
    "ConfigError",
    "ConfigInfo",
    "ConfigLike",
    "ConfigWarning",
    "FuzzyMujocoError",
    "OverridesLike",
    "PluginError",
    "RerunOptions",
    "RunResult",
    "SweepResult",
    "UnsuitableEnvironment",
    "__version__",
    "benchmark",
    "compare",
    "controllers",
    "list_configs",
    "list_studies",
    "load_config",
    "load_run",
    "load_sweep",
    "make_env",
    "plants",
    "run",
    "sweep",
]


_CALLABLE_SUBPACKAGES = ("controllers", "plants")


class _CallableModule(types.ModuleType):
    """``fuzzy_mujoco.controllers`` and ``fuzzy_mujoco.plants`` are subpackages *and* the API's listings:
    ``fm.controllers()`` calls :func:`fuzzy_mujoco.api.catalog.controllers` (likewise ``plants``), while
    ``from fuzzy_mujoco.controllers import Controller`` keeps working."""

    def __call__(self) -> list[str]:
        catalog = importlib.import_module("fuzzy_mujoco.api.catalog")
        return getattr(catalog, self.__name__.rsplit(".", 1)[1])()


def _callable(module: types.ModuleType) -> types.ModuleType:
    if not isinstance(module, _CallableModule):
        module.__class__ = _CallableModule
    return module


class _Package(types.ModuleType):
    """This package's module type: a subpackage imported directly is made callable on first access."""

    def __getattribute__(self, name: str) -> Any:
        value = super().__getattribute__(name)
        if name in _CALLABLE_SUBPACKAGES and isinstance(value, types.ModuleType):
            return _callable(value)
        return value


sys.modules[__name__].__class__ = _Package


def __getattr__(name: str) -> Any:
    """Import the public API lazily (PEP 562)."""
    if name in _CALLABLE_SUBPACKAGES:
        return _callable(importlib.import_module(f"fuzzy_mujoco.{name}"))
    if name in _API:
        value = getattr(importlib.import_module("fuzzy_mujoco.api"), name)
    elif name in _ERRORS:
        value = getattr(importlib.import_module("fuzzy_mujoco.errors"), name)
    elif name == "make_env":  # the Gymnasium environment (the gym extra)
        value = importlib.import_module("fuzzy_mujoco.api.env").make_env
    elif name in _STUDY:  # their errors speak the API's words too (out=, by=)
        words = importlib.import_module("fuzzy_mujoco.api.words")
        value = words.speaks_api(getattr(importlib.import_module(_STUDY[name]), name))
    else:
        raise AttributeError(f"module 'fuzzy_mujoco' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
