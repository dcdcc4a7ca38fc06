"""The public Python API: run an experiment, load a run folder back, list what the package ships.

>>> import fuzzy_mujoco as fm
>>> r = fm.run("paper/ex1_controller3", overrides=["sim.duration=5"])  # doctest: +SKIP
>>> r.status, r.metrics["rms_error_tail"], r.series["e"], r.config        # doctest: +SKIP
>>> r.save("runs/my-run")                                                 # doctest: +SKIP
>>> r2 = fm.load_run("runs/my-run")                                       # doctest: +SKIP

The ``fuzzy-mujoco`` command is a thin layer over these functions.
"""

from __future__ import annotations

from pathlib import Path

from fuzzy_mujoco.api import configs as _configs
from fuzzy_mujoco.api import running as _running
from fuzzy_mujoco.api import sweeping as _sweeping
from fuzzy_mujoco.api.catalog import ConfigInfo, list_configs, list_controllers, list_plants
from fuzzy_mujoco.api.configs import ConfigLike, OverridesLike, list_studies
from fuzzy_mujoco.api.running import RerunOptions
from fuzzy_mujoco.api.sweeping import SweepResult
from fuzzy_mujoco.api.words import speaks_api
from fuzzy_mujoco.config.loader import ConfigWarning
from fuzzy_mujoco.io.result import RunResult
from fuzzy_mujoco.registry import PluginRecord
from fuzzy_mujoco.viz.viewer import UnsuitableEnvironment

# errors raised through these speak the API's words (overrides=, out=), not the CLI's (--set, --out)
run = speaks_api(_running.run)
load_config = speaks_api(_configs.load_config)
sweep = speaks_api(_sweeping.sweep)


@speaks_api
def load_run(path: str | Path) -> RunResult:
    """A run folder read back: its resolved config, metrics and time series.

    Parameters
    ----------
    path
        A folder written by :func:`run` (with ``out``/``runs_root``), :meth:`RunResult.save` or
        ``fuzzy-mujoco run``.

    Returns
    -------
    RunResult
        ``status`` and ``message`` from ``metrics.json``, ``config`` from ``config.yaml`` (validated again),
        ``series`` from ``timeseries.npz``, ``run_dir`` = ``path``.

    Raises
    ------
    FuzzyMujocoError
        If the folder or one of its files is missing, too large or unreadable (one line).
    """
    from fuzzy_mujoco.config.loader import load_config as _load_file
    from fuzzy_mujoco.io.run_folder import read_run

    run_dir = Path(path)
    metrics, series = read_run(run_dir)
    config = _load_file(run_dir / "config.yaml")
    return RunResult(
        status=str(metrics.get("status", "")),
        message=str(metrics.get("message", "")),
        series=series,
        metrics=metrics,
        wall_time=float(metrics.get("wall_time_s") or 0.0),
        config=config,
        run_dir=run_dir,
    )


__all__ = [
    "ConfigInfo",
    "ConfigLike",
    "ConfigWarning",
    "OverridesLike",
    "PluginRecord",
    "RerunOptions",
    "RunResult",
    "SweepResult",
    "UnsuitableEnvironment",
    "list_configs",
    "list_controllers",
    "list_plants",
    "list_studies",
    "load_config",
    "load_run",
    "run",
    "sweep",
]
"""This module's share of the public names; :data:`fuzzy_mujoco.PUBLIC` is the list (a test holds the two
together)."""
