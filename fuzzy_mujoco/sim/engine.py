"""One entry point for running a resolved config: :func:`run`, over the single signal chain.

``sim.engine``: ``compiled`` runs the chain compiled by numba; ``interpreted`` runs the same source in
CPython (for debugging, and for plain-Python controller plugins); ``auto`` (the default) is compiled
unless the controller is plain Python. The run is described by its
:class:`~fuzzy_mujoco.sim.run_plan.RunPlan` (the loader's; a resolved config is turned into one).

The loop returns to Python after every ``chunk`` steps and hands the rows on: the :class:`Recorder`
appends them to disk (``output.timeseries``: every step, every K-th or none), :class:`Online` takes the
metrics and the sampled sign report from them, so a run's memory does not grow with its length (issue
10). Each sink's ``write(buf, lo, hi)`` (rerun) gets the chunk's rows indexed by step
(:class:`~fuzzy_mujoco.io.chunk_rows.ChunkRows`: ``buf[key][lo:hi]`` are the new rows, valid during the
call), so memory stays flat with sinks too. The stop flag (SIGINT/SIGTERM) is looked at
between chunks (a signal handler cannot run inside compiled code); a flag already set when a chunk starts
stops the run after one step.
"""

from __future__ import annotations

import dataclasses
import time
from dataclasses import dataclass
from typing import Any, Callable, Mapping, MutableMapping

import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.io.chunk_rows import chunk_window
from fuzzy_mujoco.io.mujoco_warnings import capture_mujoco_warnings
from fuzzy_mujoco.io.result import RunResult
from fuzzy_mujoco.io.series_store import SeriesSpool
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim import kernel_load
from fuzzy_mujoco.sim.assemble import Assembled, assemble, chunk_views
from fuzzy_mujoco.sim.experiment import Experiment, plan_of
from fuzzy_mujoco.sim.mj_stages import timers_off
from fuzzy_mujoco.sim.plugin_check import fault_of
from fuzzy_mujoco.sim.run_finish import Online, Outcome, finish_run, metrics_plan
from fuzzy_mujoco.sim.run_plan import RunPlan

ENGINES = ("auto", "compiled", "interpreted")
CHUNK = 8192
"""Steps per call of the loop when nothing watches the run (no progress callback, no sinks): the
recorder and the online metrics cost a few numpy calls per chunk (~0.2 ms), so a chunk of ~30 ms of
simulation keeps them near 1 % of a run; its buffers are ~2 MB whatever the run's length."""
CHUNK_WATCHED = 2000
"""Steps per call with a progress callback or sinks: the bar and a live viewer update this often."""
COMPILE_SECONDS = kernel_load.COMPILE_SECONDS[1]
"""The most one controller's chain takes to compile into an empty cache on this project's 2-core
machines (:data:`fuzzy_mujoco.sim.kernel_load.COMPILE_SECONDS`; ``scripts/bench.py`` measures it)."""


class StopFlag:
    """Set by a signal handler (SIGINT/SIGTERM) to end a run as interrupted."""

    def __init__(self) -> None:
        self.set = False
        self.reason = ""

    def __call__(self, reason: str = "interrupted") -> None:
        self.set = True
        self.reason = reason


def huge_u_message(t: float) -> str:
    return f"u exceeded {C.U_MAX:g} at t = {t:.6g} s"


class Recorder:
    """Where the rows go, chunk by chunk: to disk (:class:`~fuzzy_mujoco.io.series_store.SeriesSpool`, laid
    out as the final ``timeseries.npz``), or, with ``in_memory``, into full-length arrays (sinks no longer
    need it: they get each chunk's rows as it passes).

    Parameters
    ----------
    n_steps
        Planned steps.
    asm
        The assembled chain (its buffers give the series' names and shapes).
    stride
        ``output.timeseries``: 1 every step, K every K-th, 0 none (the metrics see every step anyway).
    in_memory
        Keep every step in :attr:`buf` (the sinks' contract: ``buf[key][lo:hi]`` stay valid until close).
    compress
        ``output.compress`` for the ``.npz``.
    """

    def __init__(self, n_steps: int, asm: Assembled, stride: int = 1, in_memory: bool = False, compress: bool = False):
        self.rows = 0
        self.asm, self.stride, self.compress = asm, stride, compress
        shapes = {k: v.shape[1:] for k, v in chunk_views(asm.buffers, 0, asm).items()}
        self.buf: dict[str, np.ndarray] = {}
        self.spool: SeriesSpool | None = None
        if in_memory:
            self.buf = {k: np.empty((n_steps,) + s) for k, s in shapes.items()}
        elif stride > 0:
            self.spool = SeriesSpool(shapes, stride, compress, capacity=-(-n_steps // stride))  # laid out as the .npz

    def write(self, chunk: C.Buffers, lo: int, hi: int) -> dict[str, np.ndarray]:
        """Take rows lo..hi-1 (the chunk's first hi-lo rows); returns them as named views."""
        views = chunk_views(chunk, hi - lo, self.asm)
        if self.buf:
            for key, v in views.items():
                self.buf[key][lo:hi] = v
        elif self.spool is not None:
            self.spool.append(views, lo)
        self.rows = hi
        return views

    def series(self) -> MutableMapping[str, np.ndarray]:
        """The recorded series (every ``stride``-th step): a dict, or a DiskSeries read on demand."""
        out: MutableMapping[str, np.ndarray]
        if self.buf:
            k = max(1, self.stride)
            out = (
                {}
                if self.stride == 0
                else {
                    key: v[: self.rows : k].copy() if (k > 1 or len(v) != self.rows) else v
                    for key, v in self.buf.items()
                }
            )
        elif self.spool is not None:
            out = self.spool.finish()
        else:
            out = {}
        if self.rows == 0:  # diagnostics exist from the first recorded row on
            for name, _ in self.asm.diagnostics:
                out.pop(name, None)
        return out

    def discard(self) -> None:
        if self.spool is not None:
            self.spool.discard()


def _choose(plan: RunPlan, exp: Experiment, engine: str | None, notice: Callable[[str], None] | None) -> bool:
    """Whether to run compiled."""
    from fuzzy_mujoco.controllers.controller import is_plain_python

    engine = plan.sim.engine if engine is None else engine
    if engine not in ENGINES:
        raise ConfigError(f"expected one of {', '.join(ENGINES)}, got {engine!r}", key="sim.engine")
    plain = is_plain_python(exp.controller)
    name = plan.controller_type
    if engine == "compiled" and plain:
        raise ConfigError(
            f"the compiled engine does not support this run: controller {name!r} is plain Python "
            "(no build()); use sim.engine: auto or interpreted",
            key="sim.engine",
        )
    if plain and notice is not None:
        notice(
            f"controller {name!r} is plain Python (no build()): running the interpreted chain, "
            "about 100x slower than a compiled controller"
        )
    return engine in ("auto", "compiled") and not plain


def _entry_point(disp: Any, args: tuple) -> Callable[..., Any]:
    """The compiled function behind ``disp`` for these arguments: calling it skips numba's typing of the
    ~70 arrays in the named tuples (about 100 µs a call, i.e. 0.05 µs a step at 2000-step chunks)."""
    return kernel_load.entry_point(disp, args)


def _message(rc: int, info: int, asm: Assembled, exp: Experiment, dt: float, bound: float, last_t: float) -> str:
    t_now = float(exp.plant.data.time)
    if rc == C.RC_HUGE_U:
        return huge_u_message(t_now)
    if rc == C.RC_BAD_OUTPUT:
        bad = "u"
        if info >= 0:
            j = 0
            for name, shape in asm.diagnostics:
                j += int(np.prod(shape, dtype=int))
                if info < j:
                    bad = name
                    break
        return f"{bad} became non-finite at t = {t_now:.6g} s"
    if rc == C.RC_MJ_WARNING:
        return f"MuJoCo rejected u or q̈ as too large at t = {last_t + dt:.6g} s"
    if rc == C.RC_BAD_STATE:
        return f"state x became non-finite at t = {t_now:.6g} s"
    xn = exp.plant.state()
    return f"state {exp.info.state_names[info]} = {xn[info]:.6g} left the bound {bound:g} at t = {t_now:.6g} s"


@dataclass
class _Loop:
    """One run's stepping machinery, built by :func:`_setup`."""

    exp: Experiment
    asm: Assembled
    compiled: bool
    loop: Callable[..., Any]
    disp: Callable[..., Any]
    args: tuple
    rec: Recorder
    online: Online
    bound: float
    t_load: dict[str, float]
    """``cache_load_s`` / ``compile_s`` of the loop's machine code (:mod:`fuzzy_mujoco.sim.kernel_load`)."""

    @property
    def n_steps(self) -> int:
        """Planned steps."""
        return self.online.metrics.plan.n_steps

    @property
    def chunk(self) -> int:
        """Steps per call of the loop (the buffers' rows)."""
        return len(self.asm.buffers.t)


def run(
    cfg: Mapping[str, Any] | RunPlan,
    *,
    experiment: Experiment | None = None,
    sinks: tuple[Any, ...] = (),
    stop: StopFlag | None = None,
    progress: Callable[[float], None] | None = None,
    chunk: int | None = None,
    notice: Callable[[str], None] | None = None,
    engine: str | None = None,
) -> RunResult:
    """Run one experiment from its plan through the signal chain, and finish it
    (:func:`fuzzy_mujoco.sim.run_finish.finish_run`: metrics and verdict from the plan).

    Parameters
    ----------
    cfg
        The run's :class:`~fuzzy_mujoco.sim.run_plan.RunPlan`, or a resolved config
        (:func:`fuzzy_mujoco.config.loader.load_config`) to make one of.
    experiment
        Prebuilt objects (plant, controller); built from the plan if omitted. Given with its own plan
        (or that plan's config), nothing is built again.
    sinks
        Objects with ``write(buf, lo, hi)`` and ``close()``, fed every ``chunk`` steps with that chunk's
        rows (``buf[key][lo:hi]``, valid during the call: a sink copies what it keeps; e.g. rerun).
    stop
        Looked at between chunks; when set the run ends as ``interrupted``.
    progress
        Called with the completed fraction every ``chunk`` steps.
    notice
        Called with one line before a cold numba compile, for a plain-Python controller and for each
        MuJoCo warning (``MuJoCo: ...``).
    engine
        Overrides ``sim.engine``.

    Returns
    -------
    RunResult
        With ``config`` the resolved config; ``extra["engine"]`` is ``compiled`` or ``interpreted``;
        ``extra["timing"]`` the phases (s); MuJoCo's warnings in ``metrics["mujoco_warnings"]``.
    """
    t_start = time.perf_counter()
    exp = experiment or Experiment.from_config(plan_of(cfg))
    if cfg is not exp.plan and cfg is not exp.plan.cfg:  # another config for these objects: its stages, its steps
        exp = dataclasses.replace(exp, plan=plan_of(cfg))
    lp = _setup(exp, bool(sinks), progress is not None, chunk, notice, engine)
    with capture_mujoco_warnings() as mjlog, timers_off():  # MuJoCo's profiling timers: 30-45 % of a step
        outcome = _drive(lp, sinks, stop, progress, time.perf_counter() - t_start - sum(lp.t_load.values()))
    outcome.timing.update(cache_load_s=lp.t_load.get("cache_load_s", 0.0), compile_s=lp.t_load.get("compile_s", 0.0))
    tm = time.perf_counter()
    series = lp.rec.series()
    name = "compiled" if lp.compiled else "interpreted"
    result = finish_run(exp.plan, lp.online, series, lp.rec.rows, outcome, name, mjlog.messages)
    outcome.timing.update(series_and_metrics_s=time.perf_counter() - tm, steps=lp.rec.rows)
    if notice is not None:
        for m in mjlog.messages:
            notice(f"MuJoCo: {m}")
    return result


def _setup(
    exp: Experiment,
    in_memory: bool,
    progress: bool,
    chunk: int | None,
    notice: Callable[[str], None] | None,
    engine: str | None,
) -> _Loop:
    """Assemble the chain of the experiment, pick the loop, open the recorder (in memory for sinks) and
    the online figures."""
    plan = exp.plan
    compiled = _choose(plan, exp, engine, notice)
    n_steps = plan.sim.n_steps
    if chunk is None:
        chunk = CHUNK_WATCHED if (progress or in_memory) else CHUNK
    chunk = min(max(1, int(chunk)), max(1, n_steps))
    auto = (engine or plan.sim.engine) == "auto"
    # zeroed=False: the loop reports the rows it wrote and only those are read (assemble says how)
    asm = assemble(exp, compiled=compiled, chunk=chunk, fallback=auto, notice=notice, zeroed=False)
    compiled = asm.compiled  # a plugin stage that cannot compile falls back under `auto`
    loop = disp = C.compiled_loop(asm.chain) if compiled else C.interpreted_loop()
    args = (asm.chain, asm.params, asm.state, asm.scratch, asm.buffers)
    t_load: dict[str, float] = {}
    if compiled and getattr(disp, "overloads", None) == {}:  # first use here (NUMBA_DISABLE_JIT: a plain function):
        # from the disk cache, or compiled now (with a notice); later runs (a sweep worker's) skip the typing
        what = f"controller {plan.controller_type!r} on plant {plan.plant_type!r}"
        loop, t_load = kernel_load.load(disp, args + (0, 0), notice, what)
    elif compiled:  # its machine code found by an earlier run of this process: called directly from the start
        loop = kernel_load.known_entry(disp, args + (0, 0)) or disp
    rec = Recorder(n_steps, asm, plan.output.stride, compress=plan.output.compress)  # sinks read each chunk
    online = Online(metrics_plan(plan, asm.params.reference), exp)
    return _Loop(exp, asm, compiled, loop, disp, args, rec, online, plan.sim.divergence_bound, t_load)


def _drive(
    lp: _Loop,
    sinks: tuple[Any, ...],
    stop: StopFlag | None,
    progress: Callable[[float], None] | None,
    t_setup: float,
) -> Outcome:
    """Step the loop chunk by chunk to the end, a divergence or a stop; the rows go to the recorder, the
    online figures and the sinks. The recorder's spool is discarded if anything raises."""
    clock = time.perf_counter
    out = Outcome(timing={"setup_s": t_setup, "first_call_s": 0.0, "kernel_s": 0.0, "kernel_cpu_s": 0.0})
    out.timing["sinks_and_progress_s"] = 0.0
    k = 0
    t0 = clock()
    try:
        with np.errstate(all="ignore"):  # the interpreted path: non-finite values are detected and reported
            while k < lp.n_steps:
                hi = k + 1 if (stop is not None and stop.set) else min(lp.n_steps, k + lp.chunk)
                lo, (k, rc, info, fault) = k, _call(lp, k, hi, out.timing)
                ts = clock()
                if k > lo:
                    views = lp.rec.write(lp.asm.buffers, lo, k)
                    lp.online.update(views, lo)
                    if sinks:
                        window = chunk_window(views, lo)
                        for s in sinks:
                            s.write(window, lo, k)
                out.timing["sinks_and_progress_s"] += clock() - ts
                if fault is not None:  # a plugin's stage raised: a failed run that keeps its rows
                    out.status, out.message = "failed", fault.message
                    break
                if _ended(lp, out, rc, info, stop):
                    break
                if progress is not None:
                    progress(k / lp.n_steps)
    except BaseException:
        lp.rec.discard()
        raise
    out.wall = clock() - t0
    return out


def _call(lp: _Loop, lo: int, hi: int, timing: dict[str, Any]) -> tuple[int, int, int, Any]:
    """One call of the loop over steps lo..hi-1, timed; the first compiled call swaps the dispatcher for
    its machine code (:func:`_entry_point`). An exception from a plugin's stage becomes its
    :class:`~fuzzy_mujoco.sim.plugin_check.Fault` (the rows done before it are kept); any other re-raises."""
    tk, ck = time.perf_counter(), time.thread_time()
    t_lo, fault = float(lp.exp.plant.data.time), None
    try:
        rows, rc, info = lp.loop(*lp.args, lo, hi)
    except Exception as exc:  # noqa: BLE001  # fault_of re-raises what is not a plugin's
        fault = fault_of(exc, lp.exp, lo, hi, t_lo, lp.online.metrics.dt, lp.compiled)
        rows, rc, info = fault.rows, C.RC_OK, 0
    if lp.compiled and lp.loop is lp.disp:  # the first call loads (or compiles) the machine code
        lp.loop = _entry_point(lp.disp, lp.args + (lo, hi))
        timing["first_call_s"] = time.perf_counter() - tk
    timing["kernel_s"] += time.perf_counter() - tk
    timing["kernel_cpu_s"] += time.thread_time() - ck
    return int(rows), int(rc), int(info), fault


def _ended(lp: _Loop, out: Outcome, rc: int, info: int, stop: StopFlag | None) -> bool:
    """Whether the run ends after this chunk: diverged (``rc``) or interrupted (``stop``); sets ``out``."""
    if rc != C.RC_OK:
        dt = lp.online.metrics.dt
        out.status = "diverged"
        out.message = _message(rc, info, lp.asm, lp.exp, dt, lp.bound, lp.online.last_t)
        return True
    if stop is not None and stop.set:
        out.status, out.message = "interrupted", f"{stop.reason} at t = {lp.exp.plant.data.time:.6g} s"
        return True
    return False
