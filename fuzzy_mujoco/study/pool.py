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
"""

from __future__ import annotations

import ctypes
import math
import multiprocessing as mp
import os
import signal
import threading
import time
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

    def next(self) -> list[int] | None:
        """The next batch, or None when none is left."""
        return self.queue.popleft() if self.queue else None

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
            for row in runner.iter_batch(batch):
                conn.send(("row", row))
            conn.send(("done", None))
    except (EOFError, OSError):  # the driver is gone
        pass
    finally:
        os._exit(0)  # no atexit handlers, no flushing of the driver's inherited buffers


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

    def close(self, timeout: float = 2.0) -> None:
        try:
            self.conn.send(None)
        except OSError:
            pass
        self.proc.join(timeout)
        if self.proc.is_alive():
            self.proc.kill()
            self.proc.join(1.0)
        self.conn.close()


def run_processes(
    context: Context, runner_cls: type[Runner], work: Work, workers: int, stop: threading.Event
) -> Iterator[list[dict[str, str]]]:
    """Run ``work`` on ``workers`` forked processes; yield rows as runs end (and failed rows of crashes)."""
    ctx = mp.get_context("fork" if "fork" in mp.get_all_start_methods() else "spawn")
    event = ctx.Event()
    slots = [_Slot(ctx, context, runner_cls, event) for _ in range(workers)]
    # the cgroup's OOM-kill count from before a death (crash_reason): read at most every POLL_S
    oom, oom_at, readable = None, -math.inf, True
    try:
        while True:
            for i, slot in enumerate(slots):
                if slot.batch is None and not stop.is_set():
                    batch = work.next()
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
        for slot in slots:
            slot.close()
