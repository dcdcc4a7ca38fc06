"""Where a sweep's runs execute: worker processes or threads on this machine, or a Ray cluster.

Every backend takes batches of run indices and yields, as each batch finishes, its rows. Only the
indices travel; each worker holds the sweep's :class:`~fuzzy_mujoco.study.worker.Context` (sent once)
and recomputes a run's values and config from its index, so results never depend on which worker ran
what. A stop request (SIGINT/SIGTERM in the driver) reaches every run in flight through its ``stop``
flag, which the engine checks every chunk of steps: in-flight runs end within milliseconds, their
rows are dropped (``--resume`` runs them again) and the batches return what they finished.

``local`` uses processes (forked after the driver loaded the compiled kernels, so a worker starts in
milliseconds) or threads. The numba kernel is ``nogil``, but building a run, its sign report and its
metrics hold the GIL: in a 20 s Example-1 run the kernel is about 38 ms of 58 ms, which caps threads at
about 1.5× on 2 cores, and a 100-step run is almost all GIL-bound work. Processes have no such cap, so
they are :data:`LOCAL_DEFAULT`. ``scripts/bench_sweep.py`` measures both: the CPU per run is the same
within 5 % (the backend's own cost). On a loaded machine, where neither can scale, threads came out
faster in wall time because they start nothing.
"""

from __future__ import annotations

import concurrent.futures as cf
import copy
import multiprocessing as mp
import os
import signal
import threading
from collections.abc import Iterator
from typing import Any

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.study.worker import Context, EventStop, Runner

LOCAL_MODES = ("process", "thread")
LOCAL_DEFAULT = "process"  # no GIL cap (see the module docstring; scripts/bench_sweep.py measures both)
POLL_S = 0.1  # how often the driver looks at its stop flag while waiting for batches


def batch_size(n_runs: int, workers: int, cap: int = 64) -> int:
    """Runs per task: about 16 tasks per worker, at most ``cap`` (keeps progress and interrupts fine-grained)."""
    return max(1, min(cap, -(-n_runs // (16 * max(1, workers)))))


def batches(indices: list[int], size: int) -> Iterator[list[int]]:
    """``indices`` in consecutive slices of ``size``."""
    for i in range(0, len(indices), size):
        yield indices[i : i + size]


def warm_up(context: Context, runner_cls: type[Runner], first: int) -> None:
    """Run two steps of run ``first`` here, so the compiled kernels are loaded before workers fork."""
    try:
        cfg = copy.deepcopy(context.plan.config(first))
        cfg["sim"]["duration"] = 2 * cfg["sim"]["timestep"]
        runner_cls(context, None).execute(cfg)
    except Exception:  # noqa: BLE001, S110 - the run itself will report its problem in its row  # nosec B110  # the warm-up run; the real run reports its error in its row
        pass


# ---- processes ------------------------------------------------------------------------------------------

_WORKER: dict[str, Runner] = {}


def _process_init(context: Context, runner_cls: type[Runner], event: Any) -> None:
    # The driver owns SIGINT/SIGTERM (a terminal's Ctrl-C reaches the whole process group): workers
    # ignore them and stop through the shared event instead, returning what they finished.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    _WORKER["runner"] = runner_cls(context, EventStop(event))


def _process_batch(indices: list[int]) -> list[dict[str, str]]:
    return _WORKER["runner"].run_batch(indices)


def _drain(
    pool: cf.Executor, submit: Any, work: Iterator[list[int]], workers: int, stop: threading.Event, remote_stop: Any
) -> Iterator[list[dict[str, str]]]:
    """Keep ``2·workers`` batches in flight; yield rows as batches finish; stop submitting on ``stop``."""
    pending: set[cf.Future] = set()
    exhausted = False
    while True:
        while not exhausted and not stop.is_set() and len(pending) < 2 * workers:
            nxt = next(work, None)
            if nxt is None:
                exhausted = True
                break
            pending.add(submit(nxt))
        if not pending:
            return
        done, pending = cf.wait(pending, timeout=POLL_S, return_when=cf.FIRST_COMPLETED)
        if stop.is_set() and remote_stop is not None:
            remote_stop.set()
        for fut in done:
            try:
                rows = fut.result()
            except cf.process.BrokenProcessPool:
                # a worker died (killed, out of memory, a crash in native code): stop cleanly; the rows
                # finished so far are on disk and --resume runs the rest
                raise FuzzyMujocoError(
                    "a worker process died while running its batch; the finished rows are kept, "
                    "resume with: fuzzy-mujoco sweep --resume DIR"
                ) from None
            yield rows


def run_local(
    context: Context,
    runner_cls: type[Runner],
    work: Iterator[list[int]],
    workers: int,
    stop: threading.Event,
    mode: str = LOCAL_DEFAULT,
) -> Iterator[list[dict[str, str]]]:
    """Run the batches of ``work`` on ``workers`` local processes or threads; yield each batch's rows."""
    if mode not in LOCAL_MODES:
        raise FuzzyMujocoError(f"local mode: expected one of {', '.join(LOCAL_MODES)}, got {mode!r}")
    if workers == 1 or mode == "thread":
        local = threading.local()

        def one(indices: list[int]) -> list[dict[str, str]]:
            if not hasattr(local, "runner"):
                local.runner = runner_cls(context, EventStop(stop))
            return local.runner.run_batch(indices)

        if workers == 1:  # no pool at all: the simplest and the reference order
            for indices in work:
                if stop.is_set():
                    return
                yield one(indices)
            return
        with cf.ThreadPoolExecutor(workers) as pool:
            yield from _drain(pool, lambda b: pool.submit(one, b), work, workers, stop, None)
        return
    method = "fork" if "fork" in mp.get_all_start_methods() else "spawn"
    ctx = mp.get_context(method)
    event = ctx.Event()
    with cf.ProcessPoolExecutor(
        workers, mp_context=ctx, initializer=_process_init, initargs=(context, runner_cls, event)
    ) as procs:
        yield from _drain(procs, lambda b: procs.submit(_process_batch, b), work, workers, stop, event)


def default_workers() -> int:
    """All cores this process may use."""
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # pragma: no cover - not Linux
        return os.cpu_count() or 1


# ---- Ray --------------------------------------------------------------------------------------------------

_RAY_RUNNERS: dict[str, Runner] = {}


def _ray_batch(context: Context, runner_cls: type[Runner], indices: list[int]) -> list[dict[str, str]]:
    # One Runner per worker process and sweep, kept between tasks (a later Runner may keep models too).
    runner = _RAY_RUNNERS.get(context.token)
    if runner is None:
        _RAY_RUNNERS.clear()
        runner = _RAY_RUNNERS[context.token] = runner_cls(context, None)
    return runner.run_batch(indices)


def start_ray(address: str | None, workers: int) -> bool:
    """Connect to the cluster at ``address``, or start a local instance; True if this call started it."""
    try:
        import ray
    except ImportError:
        raise FuzzyMujocoError('the ray backend needs Ray: pip install "fuzzy-mujoco[ray]"') from None
    if ray.is_initialized():
        return False
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if address:
        ray.init(address=address, log_to_driver=False, configure_logging=False)
    else:
        # A private instance for this sweep, without the dashboard. Ray's own gRPC servers still listen on
        # every interface (Ray 2.60 resolves 127.0.0.1 to the node's reachable address; seen with ss -ltnp),
        # behind its token authentication: --backend ray is the command line's opt-in to those sockets.
        ray.init(num_cpus=workers, include_dashboard=False, log_to_driver=False, configure_logging=False)
    return True


def run_ray(
    context: Context,
    runner_cls: type[Runner],
    work: Iterator[list[int]],
    workers: int,
    stop: threading.Event,
    address: str | None = None,
) -> Iterator[list[dict[str, str]]]:
    """Run the batches of ``work`` as Ray tasks (retried up to 3 times if a worker dies)."""
    import ray

    started = start_ray(address, workers)
    try:
        remote = ray.remote(max_retries=3, retry_exceptions=False, num_cpus=1)(_ray_batch)
        ctx_ref = ray.put(context)
        slots = max(workers, int(ray.cluster_resources().get("CPU", workers)))
        pending: list[Any] = []
        exhausted = False
        while True:
            while not exhausted and not stop.is_set() and len(pending) < 2 * slots:
                nxt = next(work, None)
                if nxt is None:
                    exhausted = True
                    break
                pending.append(remote.remote(ctx_ref, runner_cls, nxt))
            if not pending:
                return
            if stop.is_set():
                for ref in pending:
                    ray.cancel(ref, force=False)
                for ref in pending:
                    try:
                        yield ray.get(ref)
                    except Exception:  # noqa: BLE001, S110 - a cancelled batch: its runs stay missing  # nosec B110  # a cancelled Ray batch; its runs stay missing and are reported
                        pass
                return
            done, pending = ray.wait(pending, num_returns=1, timeout=POLL_S)
            for ref in done:
                yield ray.get(ref)
    finally:
        if started:
            ray.shutdown()
