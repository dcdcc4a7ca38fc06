"""The one way a run is finished: its metrics and verdict from its own config, into a :class:`RunResult`.

Every entry point (the CLI, :func:`fuzzy_mujoco.run`, the sweep worker, scripts) steps a run through
:func:`fuzzy_mujoco.sim.engine.run`, which ends in :func:`finish_run`. What the metrics are taken over is
fixed before the first step by :func:`metrics_plan`, from the run's plan and its reference
stage: the tail window (whole periods of a periodic reference), ``metrics.tracking_tolerance``,
``sim.torque_limit`` and the step of a step reference. No caller computes a verdict of its own, so a
sweep, ``fm.run`` and the CLI cannot disagree on it (issue 16).
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fuzzy_mujoco.io.metrics import MetricsPlan, OnlineMetrics, commensurate_period
from fuzzy_mujoco.io.result import RunResult
from fuzzy_mujoco.io.sign_report import SignSampler, report_from_samples
from fuzzy_mujoco.io.step_response import StepSpec
from fuzzy_mujoco.sim.references import ReferenceParams
from fuzzy_mujoco.sim.run_plan import RunPlan
from fuzzy_mujoco.sim.trajectories import REF_MULTISINE, REF_STEP, RefParams


def reference_period(ref: RefParams | ReferenceParams) -> float | None:
    """The fundamental period (s) of a ``sinusoid`` / ``multisine`` reference: 2π over the greatest common
    divisor of the frequencies of its non-zero terms, over every output (one window serves them all);
    None for ``step``, ``file``, a constant, or incommensurate frequencies.

    ``ref`` is the parameters of the run's reference stage: :class:`ReferenceParams` of ``sinusoid``
    (per output A, ω), or :class:`RefParams` of the other types."""
    if isinstance(ref, ReferenceParams):
        amp, freq = np.asarray(ref.amplitude, float), np.asarray(ref.frequency, float)
    elif ref.kind == REF_MULTISINE:
        amp, freq = np.asarray(ref.amp, float), np.asarray(ref.freq, float)
    else:
        return None
    return commensurate_period(freq[amp != 0.0].tolist())


def reference_step(ref: RefParams | ReferenceParams) -> StepSpec | None:
    """The first step of each output of a ``step`` reference (None for any other type)."""
    if isinstance(ref, ReferenceParams) or ref.kind != REF_STEP:
        return None
    return StepSpec.first_steps(ref.offset, ref.times, ref.heights)


def metrics_plan(plan: RunPlan, ref: RefParams | ReferenceParams) -> MetricsPlan:
    """The :class:`MetricsPlan` of a run of the plan ``plan`` whose reference stage has the parameters ``ref``."""
    limit = plan.sim.torque_limit
    return MetricsPlan.make(
        plan.sim.timestep,
        plan.sim.n_steps,
        reference_period(ref),
        plan.tolerance,
        None if limit is None else np.asarray(limit, float),
        reference_step(ref),
    )


class Online:
    """Figures taken as the run goes: the metrics (every step) and the plant's sign report (sampled)."""

    def __init__(self, plan: MetricsPlan, exp: Any):
        self.exp = exp
        self.metrics = OnlineMetrics(plan)
        self.signs = SignSampler(plan.n_steps, len(exp.info.state_names))
        self.last_t = 0.0

    def update(self, views: Mapping[str, np.ndarray], lo: int) -> None:
        if len(views["t"]):
            self.metrics.update(views, lo)
            self.signs.update(views["x"], lo)
            self.last_t = float(views["t"][-1])

    def plant_metrics(self) -> dict[str, Any]:
        """The plant's true sign structure along the run (Lemma 2, Assumption 2): ``true_D``,
        ``D_constant``, ``min_abs_leading_minor``, ``G_definite``; from the sampled states."""
        xs = self.signs.samples()
        if len(xs) == 0:
            return {}
        plant = self.exp.plant
        batch, inverse = getattr(plant, "gain_matrices", None), getattr(plant, "gain_inverse", None)
        rep = report_from_samples(plant.gain_matrix, xs, batch, inverse)
        return {
            "true_D": rep["true_D"],
            "D_constant": rep["D_constant"],
            "min_abs_leading_minor": rep["min_abs_leading_minor"],
            "G_definite": rep["definite"],
        }


@dataclass
class Outcome:
    """How the stepping ended: ``status``, ``message``, the loop's wall time (s), the phases (s)."""

    status: str = "completed"
    message: str = ""
    wall: float = 0.0
    timing: dict[str, Any] = field(default_factory=dict)


def finish_run(
    plan: RunPlan,
    online: Online,
    series: Any,
    rows: int,
    outcome: Outcome,
    engine: str,
    mujoco_warnings: list[str],
) -> RunResult:
    """The RunResult of a run: its metrics with the plan's verdict, the plant's sign report, the step
    count, the engine, MuJoCo's warnings, and the resolved config (so ``save`` works on any result)."""
    dt = online.metrics.dt
    metrics = online.metrics.result(outcome.status, rows * dt, outcome.message)
    metrics.update(online.plant_metrics())
    metrics["n_steps"] = rows
    metrics["wall_time_s"] = outcome.wall
    metrics["engine"] = engine
    if mujoco_warnings:
        metrics["mujoco_warnings"] = list(mujoco_warnings)
    return RunResult(
        outcome.status,
        outcome.message,
        series,
        metrics,
        outcome.wall,
        extra={"engine": engine, "timing": outcome.timing},
        config=plan.cfg,
    )
