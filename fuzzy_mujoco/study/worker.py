"""One worker of a sweep: a :class:`Runner` turns run indices into result rows.

A backend builds one :class:`Runner` per worker (process, thread or Ray actor-less task) and calls
:meth:`Runner.run_batch`. Everything a run costs lives behind :meth:`Runner.execute`, so a cheaper
runner (one that keeps the MuJoCo model and the compiled chain across runs of the same structure) can
replace it without touching the backends: pass its class as ``runner=`` to :func:`fuzzy_mujoco.study.sweep`.

A row is a mapping of column → CSV cell (text): ``run``, the swept keys, ``status``, ``t_end``, every
scalar metric (per-output metrics as ``name.1``, ``name.2``), ``wall_time_s`` and ``message``.
Cells are written with ``repr`` for floats, so a table read back holds the very same numbers.
"""

from __future__ import annotations

import json
import math
import os
import signal
import time
import traceback
import uuid
from collections import OrderedDict
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fuzzy_mujoco.errors import FuzzyMujocoError, one_line
from fuzzy_mujoco.study.expand import Plan

# The metrics of fuzzy_mujoco.io.metrics and the plant's sign report, in the order the table shows them;
# any other metric follows in alphabetical order.
METRIC_ORDER = (
    "rms_error",
    "rms_error_tail",
    "tail_window",
    "iae",
    "ise",
    "max_abs_error_tail",
    "max_abs_torque",
    "control_energy",
    "theta_norm_max",
    "theta_norm_final",
    "zeta_final",
    "nussbaum_max_abs",
    "k0_final",
    "saturated_fraction",
    "true_D",
    "D_constant",
    "min_abs_leading_minor",
    "G_definite",
    "n_steps",
)
LEAD, TRAIL = ("status", "t_end"), ("wall_time_s", "message")
FINISHED = ("completed", "diverged", "failed")  # a row with one of these is final; resume skips its run


def cell(value: Any) -> str:
    """A CSV cell: floats by ``repr`` (exact), booleans ``true``/``false``, None empty, lists as JSON."""
    if type(value) is float and value - value == 0.0:  # a finite float: most cells (the rest as below)
        return repr(value)
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return (
            repr(value) if math.isfinite(value) else ("nan" if math.isnan(value) else ("inf" if value > 0 else "-inf"))
        )
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, separators=(",", ":"))
    text = str(value)
    return text if text.isprintable() else one_line(text)  # printable: one_line would give it back as is


_NOT_METRICS = frozenset(("status", "message", "t_end", "wall_time_s"))


def metric_cells(metrics: Mapping[str, Any]) -> dict[str, str]:
    """Every scalar metric as a cell; a list of numbers as ``name.1``, ``name.2``, ... (one per output)."""
    out: dict[str, str] = {}
    for name, value in metrics.items():
        if name in _NOT_METRICS:
            continue
        if isinstance(value, (list, tuple)):
            if all(isinstance(v, (int, float)) for v in value):
                for i, v in enumerate(value, 1):
                    if type(v) is not bool:
                        v = float(v)
                        if v - v == 0.0:  # finite: cell's own first case, without the call
                            out[f"{name}.{i}"] = repr(v)
                            continue
                    out[f"{name}.{i}"] = cell(v)
        elif isinstance(value, (int, float, str, bool)) or value is None:
            out[name] = cell(value)
    return out


def metric_sort_key(column: str) -> tuple[int, str, int]:
    """Order of metric columns: :data:`METRIC_ORDER`, then alphabetical; outputs numerically."""
    name, _, idx = column.rpartition(".")
    if not (idx.isdigit() and name):
        name, idx = column, "0"
    rank = METRIC_ORDER.index(name) if name in METRIC_ORDER else len(METRIC_ORDER)
    return rank, name, int(idx)


def order_columns(columns: list[str] | set[str], swept: list[str]) -> list[str]:
    """The table's column order: run, swept keys, status, t_end, metrics, wall_time_s, message."""
    metrics = sorted((c for c in columns if c not in ("run", *swept, *LEAD, *TRAIL)), key=metric_sort_key)
    return ["run", *swept, *LEAD, *metrics, *TRAIL]


class EventStop:
    """The ``stop`` a run checks (``.set``, ``.reason``), backed by a threading or multiprocessing Event."""

    def __init__(self, event: Any, reason: str = "interrupted"):
        self._event = event
        self.reason = reason

    @property
    def set(self) -> bool:
        return bool(self._event is not None and self._event.is_set())


@dataclass
class Context:
    """What every worker of one sweep shares: its plan, its folder and whether runs get folders."""

    plan: Plan
    out_dir: str
    per_run_folders: bool = False
    token: str = field(default_factory=lambda: uuid.uuid4().hex)  # tells one sweep's workers from another's


PLANTS_KEPT = 4  # compiled MuJoCo models a worker keeps (one per plant structure; a few MB each at most)


def plant_structure(plan: Any) -> str:
    """What a plant's compiled model depends on: its type, parameters (with the joint terms), payload, control
    direction, step, integrator, and events (a config with events never reuses a model: they change it).
    ``plan``: a run's :class:`~fuzzy_mujoco.sim.run_plan.RunPlan` (or a resolved config)."""
    from fuzzy_mujoco.config.plan_builder import build_plan

    plan = build_plan(plan)
    pc, sim = plan.plant, plan.sim
    return json.dumps(
        [
            pc["type"],
            pc.get("params"),
            pc.get("payload"),
            pc["control_direction"],
            sim.timestep,
            sim.integrator,
            list(plan.event_list),
        ],
        sort_keys=True,
        default=repr,
    )


def run_folder_name(run: int) -> str:
    """``runs/000017``: the folder of run 17 (six digits sort up to a million runs)."""
    return f"runs/{run:06d}"


class Runner:
    """Runs one index at a time: resolve its config, run it, make its row (never raises for a run's fault).

    Parameters
    ----------
    context
        The sweep's shared :class:`Context`.
    stop
        Checked by the run (``stop.set``) every chunk of steps; when set, the run ends as interrupted and
        :meth:`run` returns None (its row is not written; ``--resume`` runs it again).
    """

    def __init__(self, context: Context, stop: Any = None):
        self.context = context
        self.stop = stop
        self._plants: OrderedDict[str, Any] = OrderedDict()

    def execute(self, plan: Any) -> Any:
        """Run one run's :class:`~fuzzy_mujoco.sim.run_plan.RunPlan` (``plan.cfg`` its resolved config);
        returns a :class:`fuzzy_mujoco.io.result.RunResult`. Override to swap.

        The MuJoCo model is built once per structure and reused (see :meth:`experiment`). The engine
        finishes the run as the CLI and ``fm.run`` do (:mod:`fuzzy_mujoco.sim.run_finish`): the row's
        verdict is at the run's own ``metrics.tracking_tolerance``, MuJoCo's warnings are in its metrics.
        """
        from fuzzy_mujoco.sim.engine import run

        exp = self.experiment(plan)
        return run(exp.plan, experiment=exp, stop=self.stop)

    def experiment(self, plan: Any) -> Any:
        """The run's experiment (of a plan or a resolved config), with a plant kept from an earlier run of
        the same structure.

        The structure is what the compiled model depends on (:func:`plant_structure`): a run that only
        changes gains, x(0), the reference or the duration reuses the model and resets its ``MjData``
        (``mj_resetData``, x(0), ``mj_forward``: the very state a new plant starts from); a change of a
        physical parameter, the step or the integrator compiles a new model. At most
        :data:`PLANTS_KEPT` models are kept per worker.
        """
        import numpy as np

        from fuzzy_mujoco.config.plan_builder import build_plan
        from fuzzy_mujoco.plants.data_pool import recycle_data
        from fuzzy_mujoco.sim.experiment import Experiment

        plan = build_plan(plan)
        key = plant_structure(plan)
        plant = self._plants.pop(key, None)
        if plant is not None:
            plant.reset(np.asarray(plan.plant["x0"], float))
        exp = Experiment.from_config(plan, plant=plant)
        self._plants[key] = exp.plant
        while len(self._plants) > PLANTS_KEPT:
            recycle_data(self._plants.popitem(last=False)[1].data)  # no run uses it again: its MjData may
        return exp

    def run(self, index: int) -> dict[str, str] | None:
        """The row of run ``index``, or None if the sweep was stopped while it ran."""
        from fuzzy_mujoco.config.plan_builder import with_output

        plan = self.context.plan
        values = plan.values(index)
        t0 = time.perf_counter()
        run_plan = result = None
        try:
            run_plan = plan.run_plan(index)
            wants_folder = self._wants_folder(index)
            if not wants_folder:  # metrics only: nothing to record (the metrics are taken online anyway)
                run_plan = with_output(run_plan, timeseries="off")
            result = self.execute(run_plan)
            status, message, metrics = result.status, result.message, dict(result.metrics)
        except FuzzyMujocoError as exc:
            status, message, metrics = "failed", one_line(str(exc)), {}
        except Exception as exc:  # noqa: BLE001 - a run's own fault stays in its row; the sweep goes on
            where = traceback.extract_tb(exc.__traceback__)[-1]
            status = "failed"
            message = one_line(f"{type(exc).__name__}: {exc} ({Path(where.filename).name}:{where.lineno})")
            metrics = {}
        if status == "interrupted" or (self.stop is not None and self.stop.set and status != "completed"):
            return None
        wall = time.perf_counter() - t0
        row = {
            "run": str(index),
            **{k: cell(v) for k, v in values.items()},
            "status": status,
            "t_end": cell(metrics.get("t_end", 0.0)),
            **metric_cells(metrics),
            "wall_time_s": cell(wall),
            "message": one_line(message or ""),
        }
        if run_plan is not None and result is not None and wants_folder:
            self._write_folder(index, run_plan.cfg, result)
        return row

    def _wants_folder(self, index: int) -> bool:
        """A run folder when the spec says ``per_run_folders: true`` or the run's config asks for series."""
        if self.context.per_run_folders:
            return True
        return self.context.plan.asks_series(index)  # output.timeseries arrives with the flat-memory chain

    def _write_folder(self, index: int, cfg: Mapping[str, Any], result: Any) -> None:
        """Run ``index``'s folder, written by the same writer as the CLI's (its config is ``cfg``)."""
        from fuzzy_mujoco.io.run_folder import write_run

        folder = Path(self.context.out_dir) / run_folder_name(index)
        folder.mkdir(parents=True, exist_ok=True)
        if result.config is None:  # a custom execute() that built its result on its own
            result.config = dict(cfg)
        write_run(folder, result)

    def iter_batch(self, indices: list[int]) -> Iterator[dict[str, str]]:
        """Rows of ``indices`` in order, one as each run ends; stops early when the sweep is stopped."""
        for i in indices:
            if self.stop is not None and self.stop.set:
                return
            _test_crash(i, self.context.out_dir)
            row = self.run(i)
            if row is None:
                return
            yield row

    def run_batch(self, indices: list[int]) -> list[dict[str, str]]:
        """Rows of ``indices`` in order, stopping early (fewer rows) when the sweep is stopped."""
        return list(self.iter_batch(indices))


CRASH_ENV = "FUZZY_MUJOCO_TEST_CRASH"  # tests only: RUN[,RUN...][:kill|exit|raise][:once]; never read from configs


def _test_crash(index: int, out_dir: str) -> None:
    """Crash this worker on purpose before run ``index`` when the environment asks (tests and the demo).

    ``kill`` sends SIGKILL to this process, ``exit`` ends it with status 7 (``os._exit``), ``raise`` raises
    SystemExit (what a thread worker can meet); ``once`` only on the first try (a marker file in the sweep
    folder). Only the environment of the process that runs the sweep can ask for it, never a config or a spec.
    """
    text = os.environ.get(CRASH_ENV)
    if not text:
        return
    runs, _, rest = text.partition(":")
    how, _, once = rest.partition(":")
    if str(index) not in runs.split(","):
        return
    if once:
        marker = Path(out_dir) / f".test-crash-{index}"
        if marker.exists():
            return
        marker.touch()
    if how == "raise":
        raise SystemExit(7)
    if how == "exit":
        os._exit(7)
    os.kill(os.getpid(), signal.SIGKILL)


def crash_row(plan: Plan, index: int, reason: str, tries: int) -> dict[str, str]:
    """The ``failed`` row of run ``index`` whose worker died under it ``tries`` times (``reason``: how)."""
    return {
        "run": str(index),
        **{k: cell(v) for k, v in plan.values(index).items()},
        "status": "failed",
        "t_end": cell(0.0),
        "wall_time_s": "",
        "message": one_line(f"the worker running it died {tries} times: {reason}"),
    }


RunnerFactory = Callable[[Context, Any], Runner]
