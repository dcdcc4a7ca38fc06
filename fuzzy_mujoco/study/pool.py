"""Local worker processes that outlive a crash, and the book of runs left to do.

:class:`Work` hands out batches of run indices and takes back crashes: when a worker dies under run
``i`` of a batch (killed, out of memory, a crash in native code, a plugin calling ``os._exit``), the
rows it sent before are kept, the rest of its batch goes back in the queue without ``i``, and ``i`` is
tried again alone, at the end; after :data:`MAX_TRIES` deaths it becomes a ``failed`` row naming how its
worker died (:func:`crash_reason`). Every backend uses it, so a sweep always finishes.

:func:`run_processes` runs the batches on forked workers, one pipe each. A worker sends each row as its
run ends, so a death loses only the run in flight. Workers are forked from the driver after it has
loaded the compiled kernels (the probe run), so they start warm, in milliseconds; a dead one is replaced
by a new fork. On Linux each worker asks the kernel for SIGKILL when the driver dies
(``prctl(PR_SET_PDEATHSIG)``), and a worker whose pipe closes exits too: killing the driver, even with
SIGKILL, takes its workers with it.

A :class:`Pool` of such workers can first check a new sweep's runs, each worker its share
(:meth:`Pool.check`, every ``workers``-th batch), keeping the plans it built for the runs it then takes
first (:meth:`Work.next`): the driver no longer checks every run alone (docs/speed.md, "Sweeps").
"""

from __future__ import annotations

import ctypes
import math
import multiprocessing as mp
import os
import signal
import threading
import time
import warnings
from collections import deque
from collections.abc import Iterator
from multiprocessing.connection import Connection, wait
from pathlib import Path
from typing import Any

from fuzzy_mujoco.study.worker import Context, EventStop, Runner, crash_row

MAX_TRIES = 2  # deaths of a worker under one run before the run is a failed row
POLL_S = 0.1  # how often the driver looks at its stop flag while waiting
PR_SET_PDEATHSIG = 1


class Work:
    """The batches left to run, and how many times a worker died under each run."""

    def __init__(self, todo: list[int], size: int, context: Context):
        self.queue: deque[list[int]] = deque(todo[i : i + size] for i in range(0, len(todo), size))
        self.tries: dict[int, int] = {}
        self.context = context
        self.owner: dict[int, int] = {}  # first run of a batch → the worker that checked it (Pool.check)

    def next(self, worker: int | None = None) -> list[int] | None:
        """The next batch (the first one ``worker`` checked itself, if any is left), or None when none is left."""
        if worker is not None and self.owner:
            for i, batch in enumerate(self.queue):
                if self.owner.get(batch[0]) == worker:
                    del self.queue[i]
                    return batch
        return self.queue.popleft() if self.queue else None

    def shares(self, workers: int) -> list[list[int]]:
        """The runs each of ``workers`` checks: every ``workers``-th batch, so each later runs what it checked."""
        out: list[list[int]] = [[] for _ in range(workers)]
        for j, batch in enumerate(self.queue):
            self.owner[batch[0]] = j % workers
            out[j % workers].extend(batch)
        return out

    def crashed(self, batch: list[int], done: int, reason: str) -> list[dict[str, str]]:
        """A worker died after ``done`` rows of ``batch``: requeue the rest; the run's failed row, if final."""
        if done >= len(batch):
            return []
        run, rest = batch[done], batch[done + 1 :]
        if rest:
            self.queue.appendleft(rest)
        self.tries[run] = tries = self.tries.get(run, 0) + 1
        if tries >= MAX_TRIES:
            return [crash_row(self.context.plan, run, reason, tries)]
        self.queue.append([run])  # alone, and last: the healthy runs go first
        return []


def _cgroup_oom_kills() -> int | None:
    """The kernel's count of OOM kills in this process's cgroup (cgroup v2), or None where unreadable."""
    try:
        rel = Path("/proc/self/cgroup").read_text().strip().splitlines()[-1].split(":", 2)[2]
        for line in (Path("/sys/fs/cgroup") / rel.lstrip("/") / "memory.events").read_text().splitlines():
            name, _, value = line.partition(" ")
            if name == "oom_kill":
                return int(value)
    except (OSError, IndexError, ValueError):
        pass
    return None


def crash_reason(exitcode: int | None, oom_before: int | None = None) -> str:
    """How a worker died, from its exit code: ``killed by SIGKILL (out of memory ...)``, ``exited with status 7``."""
    if exitcode is None:
        return "it vanished"
    if exitcode >= 0:
        return f"it exited with status {exitcode}"
    try:
        name = signal.Signals(-exitcode).name
    except ValueError:
        name = f"signal {-exitcode}"
    text = f"it was killed by {name}"
    if -exitcode == signal.SIGKILL and oom_before is not None:
        after = _cgroup_oom_kills()
        if after is not None and after > oom_before:
            text += " (out of memory: the kernel's OOM killer)"
    return text


def die_with_parent(parent: int) -> None:
    """Ask Linux for SIGKILL when the driver dies; exit now if it already has (no-op elsewhere)."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        libc.prctl(PR_SET_PDEATHSIG, int(signal.SIGKILL), 0, 0, 0)
    except (OSError, AttributeError):  # pragma: no cover - not Linux
        pass
    if os.getppid() != parent:
        os._exit(0)


def _worker_main(conn: Connection, context: Context, runner_cls: type[Runner], event: Any, parent: int) -> None:
    die_with_parent(parent)
    # The driver owns SIGINT/SIGTERM (a terminal's Ctrl-C reaches the whole process group): workers
    # ignore them and stop through the shared event instead, sending what they finished.
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    runner = runner_cls(context, EventStop(event))
    try:
        while True:
            batch = conn.recv()
            if batch is None:
                break
            if isinstance(batch, tuple):  # ("check", runs, keep) or ("start", out_dir): see Pool
                conn.send(_control(context, batch))
                continue
            for row in runner.iter_batch(batch):
                conn.send(("row", row))
            conn.send(("done", None))
    except (EOFError, OSError):  # the driver is gone
        pass
    finally:
        os._exit(0)  # no atexit handlers, no flushing of the driver's inherited buffers


def check_share(context: Context, runs: list[int], keep: int) -> tuple[int | None, dict[str, int], list[Any]]:
    """Check ``runs`` in order as :meth:`~fuzzy_mujoco.study.expand.Plan.validate` does, keeping the first
    ``keep`` plans for this process's runs: (the first bad run or None, the kinds of run met, the distinct
    warnings given, as (category, text))."""
    plan, bad = context.plan, None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        for n, run in enumerate(runs):
            try:
                plan.validate(iter([run]), keep=int(n < keep))
            except Exception:  # noqa: BLE001 - the driver checks this run again itself, for its real error
                bad = run
                break
    notes = list(dict.fromkeys((w.category, str(w.message)) for w in caught))
    return bad, dict(plan.shapes), notes


def _control(context: Context, msg: tuple) -> tuple:
    if msg[0] == "check":
        return ("checked", *check_share(context, msg[1], msg[2]))
    context.out_dir = msg[1]  # "start": the sweep's folder, made once every run was checked
    return ("started", None)


class _Slot:
    """One worker process, its pipe, and the batch it is running (with the rows it has sent)."""

    def __init__(self, ctx: Any, context: Context, runner_cls: type[Runner], event: Any):
        ours, theirs = ctx.Pipe()
        self.proc = ctx.Process(target=_worker_main, args=(theirs, context, runner_cls, event, os.getpid()))
        self.proc.daemon = True
        self.proc.start()
        theirs.close()
        self.conn: Connection = ours
        self.batch: list[int] | None = None
        self.done = 0

    def give(self, batch: list[int]) -> bool:
        """Send ``batch``; False if the worker is already gone (it died while idle)."""
        try:
            self.conn.send(batch)
        except OSError:
            return False
        self.batch, self.done = batch, 0
        return True

    def drain(self) -> Iterator[dict[str, str]]:
        """The rows waiting in the pipe; clears the batch at its ``done``."""
        try:
            while self.conn.poll():
                kind, row = self.conn.recv()
                if kind == "row":
                    self.done += 1
                    yield row
                else:
                    self.batch = None
        except (EOFError, OSError):
            return

    def quit(self) -> None:
        """Tell the worker to exit (it does once its batch is over); a gone worker is already out."""
        try:
            self.conn.send(None)
        except OSError:
            pass

    def close(self, timeout: float = 2.0) -> None:
        self.quit()
        self.proc.join(timeout)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(1.0)
        self.conn.close()


class Pool:
    """``workers`` forked processes (:class:`_Slot`) that can check their share of a sweep's runs before
    they run them (:meth:`check`), so the driver does not check every run alone."""

    def __init__(self, context: Context, runner_cls: type[Runner], workers: int):
        self.ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
        self.event = self.ctx.Event()
        self.context = context
        self.slots = [_Slot(self.ctx, context, runner_cls, self.event) for _ in range(workers)]

    def _ask(self, msgs: list[tuple], stop: threading.Event) -> list[tuple] | None:
        """Send one control message to each worker and wait for every answer; None if a worker died."""
        for slot, msg in zip(self.slots, msgs):
            if not slot.give(msg):  # type: ignore[arg-type]
                return None
        answers: dict[int, tuple] = {}
        while len(answers) < len(self.slots):
            if stop.is_set():
                raise KeyboardInterrupt
            for i, slot in enumerate(self.slots):
                try:
                    if i not in answers and slot.conn.poll(POLL_S / len(self.slots)):
                        answers[i] = slot.conn.recv()
                except (EOFError, OSError):
                    return None
                if i not in answers and not slot.proc.is_alive():
                    return None
        for slot in self.slots:
            slot.batch = None
        return [answers[i] for i in range(len(self.slots))]

    def check(
        self, work: Work, keep: int, stop: threading.Event
    ) -> tuple[int | None, dict[str, int], list[Any]] | None:
        """Each worker checks its :meth:`Work.shares` (keeping up to ``keep`` plans in all): (the first bad
        run of the sweep or None, the kinds of run with their first run, the distinct warnings); None if a
        worker died (the driver then checks the runs itself)."""
        shares = work.shares(len(self.slots))
        each = -(-keep // len(self.slots))
        answers = self._ask([("check", share, each) for share in shares], stop)
        if answers is None:
            return None
        bads = [a[1] for a in answers if a[1] is not None]
        shapes: dict[str, int] = {}
        for a in answers:
            for kind, run in a[2].items():
                shapes[kind] = min(run, shapes.get(kind, run))
        notes = list(dict.fromkeys(n for a in answers for n in a[3]))
        return (min(bads) if bads else None), dict(sorted(shapes.items(), key=lambda kv: kv[1])), notes

    def start(self, out_dir: str, stop: threading.Event) -> bool:
        """Tell every worker the sweep's folder (and keep it in this process's context); False if one died."""
        self.context.out_dir = out_dir
        return self._ask([("start", out_dir)] * len(self.slots), stop) is not None

    def close(self) -> None:
        self.event.set()
        close_slots(self.slots)


def close_slots(slots: list[_Slot]) -> None:
    """Close every worker: each told to exit first, then each joined, so their exits overlap (one
    worker's exit and join is ~5 ms, mostly waiting to be scheduled)."""
    for slot in slots:
        slot.quit()
    for slot in slots:
        slot.close()


def run_processes(
    context: Context,
    runner_cls: type[Runner],
    work: Work,
    workers: int,
    stop: threading.Event,
    pool: Pool | None = None,
) -> Iterator[list[dict[str, str]]]:
    """Run ``work`` on ``workers`` forked processes (those of ``pool``, if given: each takes the batches
    it checked first); yield rows as runs end (and failed rows of crashes)."""
    pool = pool or Pool(context, runner_cls, workers)
    ctx, event, slots = pool.ctx, pool.event, pool.slots
    # the cgroup's OOM-kill count from before a death (crash_reason): read at most every POLL_S
    oom, oom_at, readable = None, -math.inf, True
    try:
        while True:
            for i, slot in enumerate(slots):
                if slot.batch is None and not stop.is_set():
                    batch = work.next(i)
                    if batch is not None:
                        if not slot.proc.is_alive():  # a worker that died: a new fork, as warm
                            slots[i] = slot = _Slot(ctx, context, runner_cls, event)
                        if not slot.give(batch):  # it died just now, idle: no run's fault
                            work.queue.appendleft(batch)
                            slot.close()
            busy = [s for s in slots if s.batch is not None]
            if not busy:
                if stop.is_set() or not work.queue:
                    return
                continue  # a batch went back to the queue: its worker is replaced on the next pass
            if readable and time.monotonic() - oom_at >= POLL_S:  # not each row: a read is ~0.15 ms
                oom, oom_at = _cgroup_oom_kills(), time.monotonic()
                readable = oom is not None  # where it cannot be read, it never will be
            ready = set(wait([s.conn for s in busy] + [s.proc.sentinel for s in busy], timeout=POLL_S))
            if stop.is_set():
                event.set()
            for slot in slots:
                if slot.batch is None or not ({slot.conn, slot.proc.sentinel} & ready):
                    continue
                rows = list(slot.drain())
                if rows:
                    yield rows
                if slot.batch is not None and not slot.proc.is_alive():
                    slot.proc.join()
                    failed = work.crashed(slot.batch, slot.done, crash_reason(slot.proc.exitcode, oom))
                    if failed:
                        yield failed
                    slot.batch = None
                    slot.close()
    finally:
        event.set()
        close_slots(slots)
