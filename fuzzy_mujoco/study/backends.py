"""Where a sweep's runs execute: worker processes or threads on this machine, or a Ray cluster.

Every backend takes batches of run indices from a :class:`~fuzzy_mujoco.study.pool.Work` and yields
rows as runs end, with the ``failed`` row of a run whose worker died
:data:`~fuzzy_mujoco.study.pool.MAX_TRIES` times. Only the indices travel; each worker holds the sweep's :class:`~fuzzy_mujoco.study.worker.Context` (sent once)
and recomputes a run's values and config from its index, so results never depend on which worker ran
what. A stop request (SIGINT/SIGTERM in the driver) reaches every run in flight through its ``stop``
flag, which the engine checks every chunk of steps: in-flight runs end within milliseconds, their
rows are dropped (``--resume`` runs them again) and the batches return what they finished.

``local`` uses processes (:mod:`fuzzy_mujoco.study.pool`: forked after the driver's probe run loaded the
compiled kernels, so a worker starts warm, in milliseconds; a worker that dies costs one try of one run)
or threads. The numba kernel is ``nogil``, but building a run, its sign report and its metrics hold the
GIL: in a 20 s Example-1 run the kernel is about 38 ms of 58 ms, which caps threads at about 1.5× on 2
cores, and a 100-step run is almost all GIL-bound work. Processes have no such cap, so they are
:data:`LOCAL_DEFAULT`. ``scripts/bench_sweep.py`` measures both. ``ray`` runs generator tasks that
stream their rows, without Ray's own retries (:class:`~fuzzy_mujoco.study.pool.Work` retries instead).
"""

from __future__ import annotations

import concurrent.futures as cf
import logging
import os
import signal
import socket
import threading
import time
from collections.abc import Iterator
from typing import Any

from fuzzy_mujoco.errors import FuzzyMujocoError, one_line
from fuzzy_mujoco.study.pool import POLL_S, Pool, Work, run_processes
from fuzzy_mujoco.study.worker import Context, EventStop, Runner, metric_cells

LOCAL_MODES = ("process", "thread")
LOCAL_DEFAULT = "process"  # no GIL cap (see the module docstring; scripts/bench_sweep.py measures both)


def batch_size(n_runs: int, workers: int, cap: int = 64) -> int:
    """Runs per task: about 16 tasks per worker, at most ``cap`` (keeps progress and interrupts fine-grained)."""
    return max(1, min(cap, -(-n_runs // (16 * max(1, workers)))))


def probe(context: Context, runner_cls: type[Runner], first: int) -> dict[str, str] | None:
    """Run two steps of run ``first`` here and return its row (None if it failed).

    It loads the compiled kernels before workers fork (so they start warm), and its row names the
    metric columns a run of this kind writes (``--resume`` checks a table's header against them).
    """
    try:
        from fuzzy_mujoco.config.plan_builder import with_duration, with_output

        plan = context.plan.run_plan(first, keep=True)  # the worker that runs it reuses it
        result = runner_cls(context, None).execute(
            with_output(with_duration(plan, 2 * plan.sim.timestep), timeseries="off")
        )
        return metric_cells(result.metrics)
    except Exception:  # noqa: BLE001 - the run itself will report its problem in its row
        return None


warm_up = probe  # the name scripts and older callers use


# ---- threads ----------------------------------------------------------------------------------------------


def _thread_batch(local: threading.local, context: Context, runner_cls: type[Runner], stop: threading.Event, batch):
    if not hasattr(local, "runner"):
        local.runner = runner_cls(context, EventStop(stop))
    rows: list[dict[str, str]] = []
    try:
        for row in local.runner.iter_batch(batch):
            rows.append(row)
    except BaseException as exc:  # noqa: BLE001 - SystemExit & co. from a run: its worker "died"
        return rows, f"it raised {type(exc).__name__}: {one_line(str(exc))}"[:300]
    return rows, None


def run_threads(
    context: Context, runner_cls: type[Runner], work: Work, workers: int, stop: threading.Event
) -> Iterator[list[dict[str, str]]]:
    """Run ``work`` on ``workers`` threads (1: here, in order); yield rows and the failed rows of crashes."""
    local = threading.local()
    if workers == 1:  # no pool at all: the simplest and the reference order
        while not stop.is_set() and (batch := work.next()) is not None:
            rows, crash = _thread_batch(local, context, runner_cls, stop, batch)
            yield rows + (work.crashed(batch, len(rows), crash) if crash else [])
        return
    with cf.ThreadPoolExecutor(workers) as pool:
        pending: dict[cf.Future, list[int]] = {}
        while True:
            while not stop.is_set() and len(pending) < 2 * workers and (batch := work.next()) is not None:
                pending[pool.submit(_thread_batch, local, context, runner_cls, stop, batch)] = batch
            if not pending:
                return
            done, _ = cf.wait(pending, timeout=POLL_S, return_when=cf.FIRST_COMPLETED)
            for fut in done:
                batch = pending.pop(fut)
                rows, crash = fut.result()
                yield rows + (work.crashed(batch, len(rows), crash) if crash else [])


def run_local(
    context: Context,
    runner_cls: type[Runner],
    work: Work,
    workers: int,
    stop: threading.Event,
    mode: str = LOCAL_DEFAULT,
    pool: Pool | None = None,
) -> Iterator[list[dict[str, str]]]:
    """Run the batches of ``work`` on ``workers`` local processes (``pool``'s, if given) or threads; yield
    rows as they come."""
    if mode not in LOCAL_MODES:
        raise FuzzyMujocoError(f"local mode: expected one of {', '.join(LOCAL_MODES)}, got {mode!r}")
    if workers == 1 or mode == "thread":
        return run_threads(context, runner_cls, work, workers, stop)
    return run_processes(context, runner_cls, work, workers, stop, pool)


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


# ---- Ray --------------------------------------------------------------------------------------------------

_RAY_RUNNERS: dict[str, Runner] = {}
RAY_CONNECT_S = 15.0  # a Ray address that does not answer in this time is an error (exit 2)


def _ray_batch(context: Context, runner_cls: type[Runner], indices: list[int]) -> Iterator[dict[str, str]]:
    # One Runner per worker process and sweep, kept between tasks (a later Runner may keep models too).
    # A generator task: each row reaches the driver as its run ends, so a worker's death loses one run.
    runner = _RAY_RUNNERS.get(context.token)
    if runner is None:
        _RAY_RUNNERS.clear()
        runner = _RAY_RUNNERS[context.token] = runner_cls(context, None)
    yield from runner.iter_batch(indices)


def check_reachable(address: str) -> None:
    """One TCP connection (2 s) to ``HOST:PORT`` or ``ray://HOST:PORT``; a one-line error naming it if none."""
    text = address[len("ray://") :] if address.startswith("ray://") else address
    host, sep, port = text.rpartition(":")
    if not sep or not port.isdigit():
        if address.startswith("ray://"):
            raise FuzzyMujocoError(f"--ray-address {address}: expected ray://HOST:PORT")
        return  # "auto", "local": Ray looks the cluster up itself
    try:
        socket.create_connection((host.strip("[]") or "127.0.0.1", int(port)), timeout=2.0).close()
    except OSError as exc:
        reason = exc.strerror or type(exc).__name__
        raise FuzzyMujocoError(
            f"--ray-address {address}: no Ray cluster answers there ({reason}); start one with "
            f"'ray start --head', or leave out --ray-address for a private local instance"
        ) from None


class _ConnectTimeout(BaseException):
    """Raised by the connection timer (a BaseException, so Ray's own ``except Exception`` cannot eat it)."""


class ConnectInterrupted(KeyboardInterrupt):
    """SIGINT/SIGTERM while Ray connects to ``--ray-address``; its text names the address (the CLI prints it)."""


class _NoSigtermWarning(logging.Filter):
    """Drops Ray's "SIGTERM handler is not set because current thread is not the main thread" warning."""

    def filter(self, record: logging.LogRecord) -> bool:
        return "not the main thread" not in record.getMessage()


def _join_cluster(ray: Any, kwargs: dict[str, Any], limit: float, where: str) -> None:
    """``ray.init(address=...)`` on a helper thread, the calling thread waiting in short joins.

    Ray's connection to a silent address blocks in C++ (gRPC retries, ~40 s) where no Python signal
    handler or timer can run; waiting here instead keeps Ctrl-C and :data:`RAY_CONNECT_S` exact. A
    connection given up on keeps trying on its daemon thread (Ray's retries: 1-2.5 min for an address
    that accepts and never answers), which the process's exit ends; if it does connect after all, it
    disconnects at once, so a later sweep in the same session never finds itself on a cluster it was
    told had failed. (Joining a cluster starts no Ray server in this process, so the thread's end does
    not matter to Ray.)
    """
    box: dict[str, BaseException] = {}
    abandoned = threading.Event()

    def connect() -> None:
        try:
            ray.init(log_to_driver=False, configure_logging=False, **kwargs)
        except BaseException as exc:  # noqa: BLE001 - handed to the waiting thread
            box["exc"] = exc
            return
        if abandoned.is_set():  # connected after the caller gave up and reported the failure
            ray.shutdown()

    log = logging.getLogger("ray._private.worker")
    quiet = _NoSigtermWarning()
    log.addFilter(quiet)  # Ray's warning that it set no SIGTERM handler: ours stays, as intended
    thread = threading.Thread(target=connect, name="ray-connect", daemon=True)
    deadline = time.monotonic() + limit
    thread.start()
    try:
        while thread.is_alive():
            thread.join(POLL_S)
            if thread.is_alive() and time.monotonic() > deadline:
                raise _ConnectTimeout
    except KeyboardInterrupt:
        raise ConnectInterrupted(f"{where}: stopped while connecting to Ray; nothing was written") from None
    finally:
        abandoned.set()  # read by the thread only if it is still connecting (a give-up or a signal)
        log.removeFilter(quiet)
    if "exc" in box:
        raise box["exc"]


def start_ray(address: str | None, workers: int, stop: threading.Event | None = None) -> bool:
    """Connect to the cluster at ``address``, or start a local instance; True if this call started it.

    An address where nothing listens fails at once, and a connection that does not succeed within
    :data:`RAY_CONNECT_S` fails then: a one-line :class:`FuzzyMujocoError` naming ``address``. SIGINT or
    SIGTERM while it connects raise KeyboardInterrupt (and set ``stop``).
    """
    try:
        import ray
    except ImportError:
        raise FuzzyMujocoError('the ray backend needs Ray: pip install "fuzzy-mujoco[ray]"') from None
    if ray.is_initialized():
        return False
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if address:
        check_reachable(address)
        kwargs: dict[str, Any] = {"address": address}
    else:
        # A private instance for this sweep, without the dashboard. Ray's own gRPC servers still listen on
        # every interface (Ray 2.60 resolves 127.0.0.1 to the node's reachable address; seen with ss -ltnp),
        # behind its token authentication: --backend ray is the command line's opt-in to those sockets.
        kwargs = {"address": "local", "num_cpus": workers, "include_dashboard": False}  # never a running one
    # ray.init must run on this thread (a local instance's servers die with the thread that started
    # them). While it connects, SIGINT/SIGTERM raise KeyboardInterrupt and a timer bounds the wait; both
    # act as soon as Ray's Python code runs again between its connection attempts.
    main = threading.current_thread() is threading.main_thread()
    old: dict[int, Any] = {}
    limit = RAY_CONNECT_S if address else 10 * RAY_CONNECT_S

    def interrupt(signum: int, frame: Any) -> None:
        if stop is not None:
            stop.set()
        raise KeyboardInterrupt

    def too_long(signum: int, frame: Any) -> None:
        raise _ConnectTimeout

    joining = main and bool(address)  # a cluster's address: connect on a helper thread (_join_cluster)
    if main:
        old = {s: signal.signal(s, interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
        if not joining:
            old[signal.SIGALRM] = signal.signal(signal.SIGALRM, too_long)
            signal.setitimer(signal.ITIMER_REAL, limit)
    where = f"--ray-address {address}" if address else "--backend ray (a local instance)"
    try:
        if joining:
            _join_cluster(ray, kwargs, limit, where)
        else:
            ray.init(log_to_driver=False, configure_logging=False, **kwargs)
    except _ConnectTimeout:
        raise FuzzyMujocoError(f"{where}: Ray did not connect within {limit:.0f} s") from None
    except (KeyboardInterrupt, FuzzyMujocoError):
        raise
    except Exception as exc:  # noqa: BLE001 - Ray's many connection errors, as one line
        raise FuzzyMujocoError(f"{where}: Ray could not connect: {one_line(str(exc))[:200]}") from None
    finally:
        if main:
            if not joining:
                signal.setitimer(signal.ITIMER_REAL, 0)
            for sig, handler in old.items():
                signal.signal(sig, handler)
    return True


def stop_ray(started: bool) -> None:
    """Shut down the Ray instance :func:`start_ray` started (nothing if it joined one)."""
    if started:
        import ray

        ray.shutdown()


def _ray_reason(exc: BaseException) -> str:
    import ray.exceptions as rex

    if isinstance(exc, rex.OutOfMemoryError):
        return "out of memory (Ray's memory monitor killed its worker)"
    if isinstance(exc, rex.NodeDiedError):
        return "its Ray node died"
    if isinstance(exc, rex.WorkerCrashedError):
        return "its Ray worker process died (killed, out of memory, or a crash in native code)"
    return f"Ray: {type(exc).__name__}: {one_line(str(exc))[:200]}"


def run_ray(
    context: Context,
    runner_cls: type[Runner],
    work: Work,
    workers: int,
    stop: threading.Event,
    address: str | None = None,
) -> Iterator[list[dict[str, str]]]:
    """Run the batches of ``work`` as Ray generator tasks; a worker's death costs one try of one run."""
    import ray

    started = start_ray(address, workers, stop)
    try:
        remote = ray.remote(max_retries=0, num_cpus=1)(_ray_batch)
        ctx_ref = ray.put(context)
        slots = max(workers, int(ray.cluster_resources().get("CPU", workers)))
        pending: dict[Any, list[Any]] = {}  # generator → [batch, rows received]
        while True:
            while not stop.is_set() and len(pending) < 2 * slots and (batch := work.next()) is not None:
                pending[remote.remote(ctx_ref, runner_cls, batch)] = [batch, 0]
            if not pending:
                return
            if stop.is_set():
                for gen in pending:
                    ray.cancel(gen, force=False)
                return  # the rows in flight are dropped; --resume runs them
            ready, _ = ray.wait(list(pending), num_returns=1, timeout=POLL_S)
            for gen in ready:
                batch, got = pending[gen]
                stream: Any = gen  # an ObjectRefGenerator
                try:
                    row: dict[str, str] = ray.get(next(stream))
                except StopIteration:
                    del pending[gen]
                    continue
                except ray.exceptions.RayError as exc:
                    del pending[gen]
                    yield work.crashed(batch, got, _ray_reason(exc))
                    continue
                pending[gen][1] = got + 1
                yield [row]
    finally:
        stop_ray(started)
