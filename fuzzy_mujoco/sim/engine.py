"""One entry point for running a resolved config: :func:`run`, over the single signal chain.

``sim.engine``: ``compiled`` runs the chain compiled by numba; ``interpreted`` runs the same source in
CPython (for debugging, and for plain-Python controller plugins); ``auto`` (the default) is compiled
unless the controller is plain Python. ``reference`` is a deprecated alias of ``interpreted``.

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

import time
from typing import Any, Callable, Mapping, MutableMapping

import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.io.chunk_rows import chunk_window
from fuzzy_mujoco.io.metrics import TAIL_FRACTION, OnlineMetrics, tracking_verdict
from fuzzy_mujoco.io.result import RunResult
from fuzzy_mujoco.io.series_store import SeriesSpool, parse_stride
from fuzzy_mujoco.io.sign_report import SignSampler, report_from_samples
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim import kernel_load
from fuzzy_mujoco.sim.assemble import Assembled, assemble
from fuzzy_mujoco.sim.experiment import Experiment

ENGINES = ("auto", "compiled", "interpreted", "reference")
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


def chunk_views(chunk: C.Buffers, n: int, asm: Assembled) -> dict[str, np.ndarray]:
    """The first ``n`` rows of a chunk as named series (views): t, x, e, ..., u_cmd, the diagnostics."""
    out = {k: getattr(chunk, k)[:n] for k in chunk._fields if k not in ("u_cmd", "diag")}
    if asm.params.actuator.use_limit:
        out["u_cmd"] = chunk.u_cmd[:n]
    j = 0
    for name, shape in asm.diagnostics:
        w = int(np.prod(shape, dtype=int))
        out[name] = chunk.diag[:n, j : j + w].reshape((n,) + tuple(shape))
        j += w
    return out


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


class Online:
    """Figures taken as the run goes: the metrics (every step) and the plant's sign report (sampled)."""

    def __init__(self, cfg: Mapping[str, Any], exp: Experiment, n_steps: int):
        dt = float(cfg["sim"]["timestep"])
        limit = cfg["sim"].get("torque_limit")
        self.exp = exp
        self.metrics = OnlineMetrics(
            dt, (1.0 - TAIL_FRACTION) * n_steps * dt, None if limit is None else np.asarray(limit, float)
        )
        self.signs = SignSampler(n_steps, len(exp.info.state_names))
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
        rep = report_from_samples(plant.gain_matrix, xs, getattr(plant, "gain_matrices", None))
        return {
            "true_D": rep["true_D"],
            "D_constant": rep["D_constant"],
            "min_abs_leading_minor": rep["min_abs_leading_minor"],
            "G_definite": rep["definite"],
        }


def output_options(cfg: Mapping[str, Any]) -> tuple[int, bool]:
    """(stride, compress) of ``output.timeseries`` / ``output.compress`` (full / uncompressed if unset)."""
    out = cfg.get("output") or {}
    try:
        stride = parse_stride(out.get("timeseries", "full"))
    except ValueError as exc:
        raise ConfigError(str(exc), key="output.timeseries") from None
    return stride, bool(out.get("compress", False))


def _choose(cfg: Mapping[str, Any], exp: Experiment, engine: str | None, notice: Callable[[str], None] | None) -> bool:
    """Whether to run compiled."""
    from fuzzy_mujoco.controllers.controller import is_plain_python

    if engine is None:
        engine = cfg.get("sim", {}).get("engine", "auto")
    if engine not in ENGINES:
        raise ConfigError(f"expected one of {', '.join(ENGINES)}, got {engine!r}", key="sim.engine")
    plain = is_plain_python(exp.controller)
    name = cfg["controller"]["type"]
    if engine == "compiled" and plain:
        raise ConfigError(
            f"the compiled engine does not support this run: controller {name!r} is plain Python "
            "(no build()); use sim.engine: auto or interpreted",
            key="sim.engine",
        )
    if engine == "reference" and notice is not None:
        notice("sim.engine: reference is deprecated; it is now called interpreted")
    if plain and notice is not None:
        notice(
            f"controller {name!r} is plain Python (no build()): running the interpreted chain, "
            "about 100x slower than a compiled controller"
        )
    return engine in ("auto", "compiled") and not plain


def _entry_point(disp: Any, args: tuple) -> Callable[..., Any]:
    """The compiled function behind ``disp`` for these arguments: calling it skips numba's typing of the
    ~70 arrays in the named tuples (about 100 µs a call, i.e. 0.05 µs a step at 2000-step chunks)."""
    try:
        if len(disp.overloads) == 1:
            return next(iter(disp.overloads.values())).entry_point
        sig = tuple(disp.typeof_pyval(a) for a in args)
        return disp.overloads[sig].entry_point
    except Exception:  # noqa: BLE001 - numba internals: the dispatcher itself works the same, only slower
        return disp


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


def run(
    cfg: Mapping[str, Any],
    *,
    experiment: Experiment | None = None,
    sinks: tuple[Any, ...] = (),
    stop: StopFlag | None = None,
    progress: Callable[[float], None] | None = None,
    chunk: int | None = None,
    notice: Callable[[str], None] | None = None,
    engine: str | None = None,
) -> RunResult:
    """Run one experiment from a resolved config through the signal chain.

    Parameters
    ----------
    cfg
        A resolved config (:func:`fuzzy_mujoco.config.loader.load_config`).
    experiment
        Prebuilt objects (plant, controller); built from ``cfg`` if omitted.
    sinks
        Objects with ``write(buf, lo, hi)`` and ``close()``, fed every ``chunk`` steps with that chunk's
        rows (``buf[key][lo:hi]``, valid during the call: a sink copies what it keeps; e.g. rerun).
    stop
        Looked at between chunks; when set the run ends as ``interrupted``.
    progress
        Called with the completed fraction every ``chunk`` steps.
    notice
        Called with one line before a cold numba compile, for a plain-Python controller, and for the
        deprecated engine name.
    engine
        Overrides ``sim.engine``.

    Returns
    -------
    RunResult
        ``extra["engine"]`` is ``compiled`` or ``interpreted``; ``extra["timing"]`` the phases (s).
    """
    clock = time.perf_counter
    t_start = clock()
    exp = experiment or Experiment.from_config(cfg)
    compiled = _choose(cfg, exp, engine, notice)
    dt = float(cfg["sim"]["timestep"])
    n_steps = int(round(cfg["sim"]["duration"] / dt))
    if chunk is None:
        chunk = CHUNK_WATCHED if (progress is not None or sinks) else CHUNK
    chunk = max(1, int(chunk))
    asm = assemble(exp, compiled=compiled, chunk=min(chunk, max(1, n_steps)))
    chunk = len(asm.buffers.t)
    loop = disp = C.compiled_loop(asm.chain) if compiled else C.interpreted_loop()
    args = (asm.chain, asm.params, asm.state, asm.scratch, asm.buffers)
    t_load: dict[str, float] = {}
    if compiled and not disp.overloads:  # first time in this process: from the disk cache, or compiled now
        # (with a notice), so the steps below are only steps; later runs (a sweep worker's) skip the typing
        what = f"controller {cfg['controller']['type']!r} on plant {cfg['plant']['type']!r}"
        loop, t_load = kernel_load.load(disp, args + (0, 0), notice, what)
    stride, compress = output_options(cfg)
    rec = Recorder(n_steps, asm, stride, compress=compress)  # the sinks read each chunk as it passes
    online = Online(cfg, exp, n_steps)
    bound = float(cfg["sim"]["divergence_bound"])
    status, message = "completed", ""
    k = 0
    t_kernel = t_sinks = cpu_kernel = t_first = 0.0
    t0 = clock()
    t_setup = t0 - t_start - sum(t_load.values())
    try:
        with np.errstate(all="ignore"):  # the interpreted path: non-finite values are detected and reported
            while k < n_steps:
                hi = min(n_steps, k + chunk)
                if stop is not None and stop.set:
                    hi = k + 1
                tk, ck = clock(), time.thread_time()
                rows, rc, info = loop(*args, k, hi)
                if compiled and loop is disp:  # the first call loads (or compiles) the machine code
                    loop = _entry_point(disp, args + (k, hi))
                    t_first = clock() - tk
                t_kernel += clock() - tk
                cpu_kernel += time.thread_time() - ck
                lo, k = k, int(rows)
                ts = clock()
                if k > lo:
                    views = rec.write(asm.buffers, lo, k)
                    online.update(views, lo)
                    if sinks:
                        window = chunk_window(views, lo)
                        for s in sinks:
                            s.write(window, lo, k)
                t_sinks += clock() - ts
                if rc != C.RC_OK:
                    status, message = "diverged", _message(int(rc), int(info), asm, exp, dt, bound, online.last_t)
                    break
                if stop is not None and stop.set:
                    status, message = "interrupted", f"{stop.reason} at t = {exp.plant.data.time:.6g} s"
                    break
                if progress is not None:
                    progress(k / n_steps)
    except BaseException:
        rec.discard()
        raise
    wall = clock() - t0
    timing = {
        "setup_s": t_setup,
        "cache_load_s": t_load.get("cache_load_s", 0.0),
        "compile_s": t_load.get("compile_s", 0.0),
        "first_call_s": t_first,
        "kernel_s": t_kernel,
        "kernel_cpu_s": cpu_kernel,
        "sinks_and_progress_s": t_sinks,
    }
    return _result(cfg, exp, asm, rec, online, status, message, wall, timing, compiled)


def _result(
    cfg: Mapping[str, Any],
    exp: Experiment,
    asm: Assembled,
    rec: Recorder,
    online: Online,
    status: str,
    message: str,
    wall: float,
    timing: dict[str, Any],
    compiled: bool,
) -> RunResult:
    """The RunResult: the recorded series, the metrics (and the plant's sign report), the timing."""
    tm = time.perf_counter()
    dt = float(cfg["sim"]["timestep"])
    series = rec.series()
    metrics = online.metrics.result(status, rec.rows * dt, message)
    metrics.update(tracking_verdict(metrics))
    metrics.update(online.plant_metrics())
    metrics["n_steps"] = rec.rows
    metrics["wall_time_s"] = wall
    timing.update(series_and_metrics_s=time.perf_counter() - tm, steps=rec.rows)
    return RunResult(
        status,
        message,
        series,
        metrics,
        wall,
        extra={"engine": "compiled" if compiled else "interpreted", "timing": timing},
    )
