"""fuzzy-mujoco: a MuJoCo testbed for the adaptive fuzzy controllers of Boulkroune et al. (2009).

The public API (:mod:`fuzzy_mujoco.api`) is imported on first use, so ``import fuzzy_mujoco`` stays cheap
(no MuJoCo, numba or rerun import until a run needs them)::

    import fuzzy_mujoco as fm
    r = fm.run("paper/ex1_controller3", overrides=["sim.duration=5"])
    r.save("runs/my-run"); r2 = fm.load_run("runs/my-run")
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

__version__ = "0.1.0"

if TYPE_CHECKING:  # the names below, for type checkers and IDEs
    from fuzzy_mujoco.api import (
        ConfigInfo,
        ConfigLike,
        OverridesLike,
        RerunOptions,
        RunResult,
        UnsuitableEnvironment,
        controllers,
        list_configs,
        load_config,
        load_run,
        plants,
        run,
    )
    from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError

_API = ("ConfigInfo", "ConfigLike", "OverridesLike", "RerunOptions", "RunResult", "UnsuitableEnvironment",
        "controllers", "list_configs", "load_config", "load_run", "plants", "run")
_ERRORS = ("ConfigError", "FuzzyMujocoError")

__all__ = ["__version__", *_API, *_ERRORS]


def __getattr__(name: str) -> Any:
    """Import the public API lazily (PEP 562)."""
    if name in _API:
        value = getattr(importlib.import_module("fuzzy_mujoco.api"), name)
    elif name in _ERRORS:
        value = getattr(importlib.import_module("fuzzy_mujoco.errors"), name)
    else:
        raise AttributeError(f"module 'fuzzy_mujoco' has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(set(globals()) | set(__all__))
