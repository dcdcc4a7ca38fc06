"""Studies: sweeps and Monte-Carlo over configs (:func:`sweep`), their tables (:func:`load_sweep`) and
side-by-side comparison of runs and sweeps (:func:`compare`), the benchmark (:func:`benchmark`)."""

from __future__ import annotations

from typing import Any


def sweep(spec: Any = None, overrides: Any = None, **kwargs: Any) -> Any:
    """Run a sweep and return its :class:`~fuzzy_mujoco.api.sweeping.SweepResult` (see
    :func:`fuzzy_mujoco.api.sweeping.sweep`, which is ``fuzzy_mujoco.sweep``)."""
    from fuzzy_mujoco.api.sweeping import sweep as _sweep

    return _sweep(spec, overrides, **kwargs)


def load_sweep(folder: Any) -> Any:
    """A sweep folder's table as a pandas DataFrame (see :func:`fuzzy_mujoco.study.results.load_sweep`)."""
    from fuzzy_mujoco.study.results import load_sweep as _load

    return _load(folder)


def benchmark(controllers: Any = (), **kwargs: Any) -> Any:
    """Score controllers on the benchmark (see :func:`fuzzy_mujoco.study.benchmark_suite.benchmark`)."""
    import importlib  # by name: a static import here makes mypy read study.compare as the module

    return importlib.import_module("fuzzy_mujoco.study.benchmark_suite").benchmark(controllers, **kwargs)


def compare(paths: Any, **kwargs: Any) -> Any:
    """Overlay figures and a summary table of runs or sweeps (see :func:`fuzzy_mujoco.study.compare.compare`)."""
    from fuzzy_mujoco.study.compare import compare as _compare

    return _compare(paths, **kwargs)


__all__ = ["benchmark", "compare", "load_sweep", "sweep"]
