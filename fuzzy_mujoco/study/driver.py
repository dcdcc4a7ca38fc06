"""Running a sweep: check every run, make the folder, run the missing runs, keep the table, summarise.

:func:`run_sweep` is what ``fuzzy-mujoco sweep`` calls; :func:`sweep` is the Python entry point that
returns the table. Order of work: the spec and every run's config are checked first (a bad one raises
a one-line :class:`ConfigError` naming the run and the key, and nothing is written; a new sweep of
:data:`POOL_CHECK_MIN` runs or more on local worker processes has the workers check their own share,
:func:`_check_in_pool`); then the folder
gets ``sweep.yaml`` and ``results.csv`` grows as runs finish; SIGINT/SIGTERM stop the sweep with every
finished row kept (``--resume DIR`` runs only what is missing); at the end the table is rewritten in
run order and a summary lists the best and worst runs by ``rank_by``.
"""

from __future__ import annotations

import math
import signal
import sys
import threading
import time
import warnings
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Unpack

import yaml

from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError
from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.study import backends
from fuzzy_mujoco.study.execution import BACKENDS, Execution, ExecutionOptions
from fuzzy_mujoco.study.expand import KEEP_RESOLVED, MAX_SHAPES, Plan
from fuzzy_mujoco.study.pool import Pool, Work
from fuzzy_mujoco.study.results import CSV_NAME, SPEC_NAME, ResultsTable, load_sweep, read_table
from fuzzy_mujoco.study.spec import MAX_STORED_BYTES, Spec, check_spec, read_spec, set_spec_key
from fuzzy_mujoco.study.worker import Context, Runner


@dataclass
class Outcome:
    """How a sweep ended: its folder, counts per status, and whether it was stopped."""

    folder: Path
    n_runs: int
    counts: dict[str, int] = field(default_factory=dict)
    interrupted: bool = False
    ran: int = 0
    wall_time: float = 0.0
    best: list[dict[str, Any]] = field(default_factory=list)
    worst: list[dict[str, Any]] = field(default_factory=list)
    rank_by: str = ""
    swept: list[str] = field(default_factory=list)

    @property
    def missing(self) -> int:
        return self.n_runs - sum(self.counts.values())

    @property
    def exit_code(self) -> int:
        """0 every run completed; 3 some diverged or failed; 4 stopped before the end."""
        if self.interrupted or self.missing:
            return 4
        return 0 if self.counts.get("completed", 0) == self.n_runs else 3


def load_spec(spec: str | Path | Mapping[str, Any], sets: tuple[str, ...] | list[str] = ()) -> Spec:
    """A checked :class:`Spec` from a YAML path or a mapping, with ``--set`` overrides.

    ``--set`` keys under ``grid.``, ``samples.``, ``seed``, ``per_run_folders`` or ``rank_by`` change the
    spec; any other key is appended to the spec's ``overrides`` (it changes the base config of every run).
    """
    if isinstance(spec, Mapping):
        raw, source, folder = dict(spec), "<spec>", Path.cwd()
    else:
        raw, source, folder = read_spec(spec), str(spec), Path(spec).resolve().parent
    extra = []
    for text in sets:
        if not set_spec_key(raw, text):
            extra.append(text)
    if extra:
        raw["overrides"] = list(raw.get("overrides") or []) + extra
    return check_spec(raw, source=source, folder=folder)


def _stored_spec(folder: Path) -> Spec:
    path = folder / SPEC_NAME
    if not path.is_file():
        raise FuzzyMujocoError(f"--resume {folder}: no {SPEC_NAME}; not a sweep folder")
    return check_spec(read_spec(path, MAX_STORED_BYTES), source=str(path), folder=folder)


def _spec_text(spec: Spec) -> str:
    # allow_unicode: UTF-8 as written, not \\u escapes (which could take a spec past the size limit)
    return yaml.safe_dump(spec.to_mapping(), sort_keys=False, default_flow_style=None, allow_unicode=True)


def _prepare(spec: Any, sets: Any, resume: Any, defer: bool = False) -> tuple[Spec, Plan, Path | None]:
    """Check the spec and every run (writing nothing); the folder to resume, or None for a new sweep.

    ``defer``: of a new sweep of at least :data:`POOL_CHECK_MIN` runs, check only run 0 here; the worker
    processes check the rest (:func:`_check_in_pool`)."""
    if resume is not None:
        folder = Path(resume)
        stored = _stored_spec(folder)
        plan = Plan(stored)
        if spec is not None:
            given = load_spec(spec, sets)
            Plan(given)  # reads its bases, so the comparison sees the same trees
            if _spec_text(given) != _spec_text(stored):
                raise FuzzyMujocoError(
                    f"--resume {folder}: {spec} (with --set) is not the spec this sweep was started "
                    f"with; resume without SPEC, or start a new sweep"
                )
        plan.validate()
        return stored, plan, folder
    if spec is None:
        raise FuzzyMujocoError("a sweep needs SPEC.yaml (or --resume DIR)")
    checked = load_spec(spec, sets)
    plan = Plan(checked)
    plan.validate(iter(range(1)) if _defers(plan, defer) else None)
    _check_storable(checked)
    return checked, plan, None


POOL_CHECK_MIN = 64  # runs from which a new sweep on local worker processes has its workers check them


def _defers(plan: Plan, pooled: bool) -> bool:
    """Whether the driver checks only run 0 of a new sweep whose workers may check (:func:`_pooled_check`)."""
    return pooled and len(plan) >= POOL_CHECK_MIN


def _pooled_check(where: Execution, resume: Any, workers: int) -> bool:
    """Whether the workers check the runs (:func:`_check_in_pool`): a new sweep on several local processes."""
    mode = where.local_mode or backends.LOCAL_DEFAULT
    return where.backend == "local" and mode == "process" and resume is None and workers > 1


def _check_in_pool(plan: Plan, work: Work, pool: Pool, stop: threading.Event) -> bool:
    """Check every run but run 0 (the driver's) in the pool's workers, each its share, keeping the plans it
    will run. The first bad run raises its own error, checked again here (as :meth:`Plan.validate` would
    raise it); the workers' warnings are given here. If a worker dies, every run is checked here and
    False says the pool is not to be used (a fresh one runs the sweep)."""
    got = pool.check(work, KEEP_RESOLVED, stop)
    if got is None:
        plan.validate()
        return False
    bad, shapes, notes = got
    if bad is not None:
        plan.validate(iter([bad]))
        plan.validate()  # not reached unless that run passes here: then the serial check decides
    for kind, run in shapes.items():
        if len(plan.shapes) < MAX_SHAPES:
            plan.shapes.setdefault(kind, run)
    for category, text in notes:
        warnings.warn(text, category, stacklevel=5)  # run_sweep, then its caller: one frame more via _checking_pool
    return True


def _checking_pool(
    plan: Plan, work: Work, runner: type[Runner], workers: int, stop: threading.Event
) -> tuple[Pool | None, set[str]]:
    """Fork the workers once the probe has loaded the compiled kernels here (they start warm), and have them
    check the runs (:func:`_check_in_pool`): the pool and the probe's metric columns; no pool if a worker
    died while checking (every run was then checked here)."""
    known = _probe(plan, None)
    pool = Pool(work.context, runner, workers)
    if _check_in_pool(plan, work, pool, stop):
        return pool, known
    pool.close()
    return None, known


def _check_storable(checked: Spec) -> None:
    """Refuse, before anything starts, a spec whose ``sweep.yaml`` ``--resume`` could not read back."""
    from fuzzy_mujoco.config.bounded_yaml import parse_yaml

    text = _spec_text(checked)
    size = len(text.encode("utf-8"))
    try:
        if size > MAX_STORED_BYTES:
            raise ConfigError(f"{size} bytes")
        check_spec(parse_yaml(text, source=SPEC_NAME), source=SPEC_NAME)  # what --resume will do
    except ConfigError as exc:
        raise ConfigError(
            f"its sweep.yaml (the spec with its base configs inline) could not be read back by --resume "
            f"({exc.message}; at most {MAX_STORED_BYTES} bytes); split the sweep",
            source=checked.source,
        ) from None


def _create(spec: Any, out: Any, checked: Spec) -> Path:
    """The new sweep folder with its ``sweep.yaml``."""
    from fuzzy_mujoco.io.run_folder import new_run_dir

    name = Path(spec).stem if isinstance(spec, (str, Path)) else "sweep"
    folder = new_run_dir(out, name=name, root="sweeps")
    atomic_write_bytes(folder / SPEC_NAME, _spec_text(checked).encode("utf-8"))
    return folder


def _probe(plan: Plan, folder: Path | None) -> set[str]:
    """The metric columns runs of ``plan`` write, from 2-step probes (one per kind of run when resuming).

    The first probe also loads the compiled kernels here, so forked workers start warm. Probes use the
    package's own :class:`Runner`, not ``runner``: a custom runner sees only the sweep's runs.
    """
    resuming = folder is not None and (folder / CSV_NAME).is_file()
    firsts = sorted(set(plan.shapes.values()) if resuming else set(list(plan.shapes.values())[:1]))
    known: set[str] = set()
    for run in firsts or ([0] if len(plan) else []):
        known |= set(backends.probe(Context(plan, str(folder or "")), Runner, run) or ())
    return known


class Progress:
    """One line on stderr: runs done of all, how many did not complete, and the time left."""

    def __init__(self, total: int, done: int, enabled: bool):
        self.total, self.start_done, self.enabled = total, done, enabled
        self.t0 = time.perf_counter()
        self.last = 0.0

    def update(self, done: int, bad: int, force: bool = False) -> None:
        now = time.perf_counter()
        if not self.enabled or (not force and now - self.last < 0.2):
            return
        self.last = now
        rate = (done - self.start_done) / max(now - self.t0, 1e-9)
        eta = (self.total - done) / rate if rate > 0 else math.inf
        n = int(30 * done / max(1, self.total))
        eta_text = f"{eta:.0f} s" if math.isfinite(eta) else "?"
        sys.stderr.write(
            f"\r[{'#' * n}{'.' * (30 - n)}] {done}/{self.total} runs, {bad} not completed, ETA {eta_text} "
        )
        sys.stderr.flush()

    def close(self) -> None:
        if self.enabled:
            sys.stderr.write("\n")
            sys.stderr.flush()


def _install_stop(stop: threading.Event) -> dict:
    if threading.current_thread() is not threading.main_thread():
        return {}
    return {s: signal.signal(s, lambda signum, frame: stop.set()) for s in (signal.SIGINT, signal.SIGTERM)}


def _rank(rows: list[dict[str, str]], metric: str, k: int = 3) -> tuple[list[dict], list[dict]]:
    """(best k, worst k) completed rows by ``metric`` (smaller is better).

    Runs that did not complete are left out: their metrics cover only the time they reached, so a run
    that diverged early would look best by an integral such as ``iae``.
    """
    scored = []
    for r in rows:
        if r.get("status") != "completed":
            continue
        try:
            v = float(r.get(metric) or "nan")
        except ValueError:
            continue
        if math.isfinite(v):
            scored.append((v, int(r["run"]), r))
    scored.sort(key=lambda s: (s[0], s[1]))
    return [s[2] for s in scored[:k]], [s[2] for s in scored[::-1][:k]]


def run_sweep(
    spec: str | Path | Mapping[str, Any] | None = None,
    *,
    sets: tuple[str, ...] | list[str] = (),
    out: str | Path | None = None,
    resume: str | Path | None = None,
    progress: bool = False,
    runner: type[Runner] = Runner,
    notice: Callable[[str], None] | None = None,
    **execution: Unpack[ExecutionOptions],
) -> Outcome:
    """Run a sweep (see the module docstring) and return its :class:`Outcome`.

    ``execution`` is where the runs go: ``workers``, ``backend`` (``local`` | ``ray``), ``ray_address``,
    ``local_mode`` (``process`` | ``thread``), checked as an :class:`~fuzzy_mujoco.study.execution.Execution`.

    Raises
    ------
    ConfigError, FuzzyMujocoError
        A bad spec, a bad run (naming it and the key), a bad option, an unreachable Ray address; raised
        before anything is written. A run whose worker dies is a ``failed`` row, never an exception.
    """
    where = Execution.of(execution, "run_sweep")
    backend, ray_address, local_mode = where.backend, where.ray_address, where.local_mode
    if backend == "ray" and ray_address:
        backends.check_reachable(ray_address)  # first: an address where nothing listens fails in a second
    workers = where.workers or backends.default_workers()
    pooled = _pooled_check(where, resume, workers)
    checked, plan, folder = _prepare(spec, sets, resume, defer=pooled)
    pooled = folder is None and _defers(plan, pooled)  # as _prepare decided
    stop = threading.Event()
    old = _install_stop(stop)
    started = False
    pool: Pool | None = None
    try:
        if backend == "ray":  # before the folder: a cluster that cannot be reached leaves nothing behind
            started = backends.start_ray(ray_address, workers, stop)
        context = Context(plan, str(folder or ""), checked.per_run_folders)
        todo = list(range(len(plan)))
        work = Work(todo, backends.batch_size(len(todo), workers), context)
        if pooled:
            pool, known = _checking_pool(plan, work, runner, workers, stop)
        if folder is None:
            folder = _create(spec, out, checked)
        if pool is not None:
            if not pool.start(str(folder), stop):
                pool.close()  # a worker died: fresh ones, forked now, know the folder
                pool = None
        else:
            known = _probe(plan, folder)
        context.out_dir = str(folder)
        table = ResultsTable(folder, checked.swept_keys, plan=plan, known=known, notice=notice)
        if table.done:
            todo = [i for i in range(len(plan)) if i not in table.done]
            work = Work(todo, backends.batch_size(len(todo), workers), context)
        bar = Progress(len(plan), len(table.done), progress)
        bad = ran = 0
        t0 = time.perf_counter()
        try:
            if backend == "ray":
                stream = backends.run_ray(context, runner, work, workers, stop, ray_address)
            else:
                mode = local_mode or backends.LOCAL_DEFAULT
                stream = backends.run_local(context, runner, work, workers, stop, mode, pool)
            for rows in stream:
                for row in rows:
                    table.append(row)
                    ran += 1
                    bad += row["status"] != "completed"
                bar.update(len(table.done), bad)
            bar.update(len(table.done), bad, force=True)
        finally:
            bar.close()
            table.finalise()
    finally:
        if pool is not None:
            pool.close()  # its workers, also where the sweep stopped before they got their batches
        for s, h in old.items():
            signal.signal(s, h)
        backends.stop_ray(started)
    rows = table.rows()
    counts: dict[str, int] = {}
    for r in rows:
        counts[r["status"]] = counts.get(r["status"], 0) + 1
    best, worst = _rank(rows, checked.rank_by)
    return Outcome(
        folder,
        len(plan),
        counts,
        stop.is_set(),
        ran,
        time.perf_counter() - t0,
        best,
        worst,
        checked.rank_by,
        checked.swept_keys,
    )


def sweep(spec: str | Path | Mapping[str, Any] | None = None, **kwargs: Any) -> Any:
    """Run a sweep and return its table: a pandas DataFrame when pandas is installed, else a list of dicts.

    Parameters
    ----------
    spec
        A spec YAML path or mapping (see :mod:`fuzzy_mujoco.study.spec`); None with ``resume=DIR``.
    **kwargs
        As :func:`run_sweep`: ``sets``, ``out``, ``workers``, ``backend`` (``local`` | ``ray``),
        ``ray_address``, ``local_mode``, ``resume``, ``progress``, ``runner``, ``notice`` (called with the one-line notice
        of a damaged ``results.csv`` met by ``resume``; default: a :class:`UserWarning`).
    """
    outcome = run_sweep(spec, **kwargs)
    try:
        return load_sweep(outcome.folder)
    except FuzzyMujocoError:
        return read_table(outcome.folder)


__all__ = ["BACKENDS", "ConfigError", "Outcome", "load_spec", "run_sweep", "sweep"]
