"""The local worker pool's helpers (study/pool.py), with stub runners that cost nothing: workers are forked
(they inherit the driver's memory), ask the kernel for SIGKILL when the driver dies, see the sweep's stop
event, exit with status 0 when told to, are killed when they do not leave in time, and a clean sweep counts
no crash; the cgroup's OOM count is read again while runs go on (at most every POLL_S) unless unreadable.
"""

from __future__ import annotations

import ctypes
import multiprocessing as mp
import os
import signal
import sys
import threading
import time
from pathlib import Path

import pytest

from fuzzy_mujoco.study import pool
from fuzzy_mujoco.study.worker import Context
from tests.study.test_crash_reason import _fake_cgroup

linux = pytest.mark.skipif(not sys.platform.startswith("linux"), reason="prctl and fork are Linux's")
PR_GET_PDEATHSIG = 2
INHERITED = {"mark": "spawned"}  # the driver sets it; only a forked worker sees the driver's value


class Stub:
    """A runner without runs: run i yields its row at once; run 1 of WaitForStop waits for the stop."""

    def __init__(self, context, stop=None):
        self.context = context
        self.stop = stop

    def iter_batch(self, batch):
        for i in batch:
            yield {"run": str(i), "mark": INHERITED["mark"], "pid": str(os.getpid()), "out": self.context.out_dir}


class WaitForStop(Stub):
    def iter_batch(self, batch):
        for i in batch:
            if i == 1:  # waits for the sweep's stop, 5 s at most
                t0 = time.monotonic()
                while not (self.stop is not None and self.stop.set) and time.monotonic() - t0 < 5.0:
                    time.sleep(0.01)
                yield {"run": "1", "stopped": str(self.stop is not None and self.stop.set)}
            else:
                yield {"run": str(i)}


class Slow(Stub):
    def iter_batch(self, batch):
        for i in batch:
            time.sleep(0.35)
            yield {"run": str(i)}


class DiesOnceThenWaits(WaitForStop):
    """Run 0 kills its worker the first time (a marker file in the sweep folder); run 1 waits for the stop."""

    def iter_batch(self, batch):
        marker = Path(self.context.out_dir) / "died"
        if batch == [0] and not marker.exists():
            marker.touch()
            os._exit(7)
        yield from super().iter_batch(batch)


class FirstIsSlow(Stub):
    def iter_batch(self, batch):
        for i in batch:
            if i == 0:
                time.sleep(1.0)
            yield {"run": str(i)}


class Stuck(Stub):
    def iter_batch(self, batch):
        time.sleep(30.0)  # ignores the stop and the end of the pipe
        yield {"run": str(batch[0])}


def _context(out_dir: str = "the sweep's folder") -> Context:
    return Context(plan=None, out_dir=out_dir)


def _sweep(runner, todo, size=1, workers=1, stop=None):
    work = pool.Work(todo, size, _context())
    rows = [r for chunk in pool.run_processes(_context(), runner, work, workers, stop or threading.Event())
            for r in chunk]
    return rows, work


def _exit_code_of_child(fn) -> int:
    pid = os.fork()
    if pid == 0:  # pragma: no cover - the child
        code = 99
        try:
            code = fn()
        finally:
            os._exit(code)
    _, status = os.waitpid(pid, 0)
    return os.waitstatus_to_exitcode(status)


@linux
def test_a_worker_asks_for_sigkill_when_its_parent_dies():
    def child():
        pool.die_with_parent(os.getppid())
        sig = ctypes.c_int(-1)
        ctypes.CDLL(None, use_errno=True).prctl(PR_GET_PDEATHSIG, ctypes.byref(sig), 0, 0, 0)
        return sig.value

    assert _exit_code_of_child(child) == signal.SIGKILL


@linux
def test_a_worker_whose_parent_is_already_gone_exits_at_once():
    def child():
        pool.die_with_parent(os.getppid() + 1_000_000)  # not its parent: it has died, the worker goes
        return 5

    assert _exit_code_of_child(child) == 0


@linux
def test_workers_are_forked_and_a_clean_sweep_counts_no_crash(monkeypatch):
    monkeypatch.setitem(INHERITED, "mark", "forked")
    rows, work = _sweep(Stub, list(range(6)), size=2, workers=2)
    assert sorted(int(r["run"]) for r in rows) == list(range(6))
    assert {r["mark"] for r in rows} == {"forked"}  # the driver's memory, not a fresh interpreter's
    assert {r["out"] for r in rows} == {"the sweep's folder"}  # each worker has the sweep's context
    assert len({r["pid"] for r in rows}) == 2 and str(os.getpid()) not in {r["pid"] for r in rows}
    assert work.tries == {} and not work.queue  # no worker died under a run


@linux
def test_the_sweeps_stop_reaches_a_worker_in_a_run():
    stop = threading.Event()
    work = pool.Work([0, 1], 2, _context())
    t0, rows = time.monotonic(), []
    for chunk in pool.run_processes(_context(), WaitForStop, work, 1, stop):
        rows += chunk
        stop.set()  # after run 0's row: run 1 is waiting in the worker
    assert rows == [{"run": "0"}, {"run": "1", "stopped": "True"}]
    assert time.monotonic() - t0 < 4.0


@linux
def test_the_stop_reaches_a_worker_that_replaced_a_dead_one(tmp_path):
    stop = threading.Event()
    context = _context(str(tmp_path))
    work = pool.Work([0, 1], 1, context)
    timer = threading.Timer(1.5, stop.set)  # run 0's worker has died; run 1 waits in its replacement
    timer.start()
    try:
        rows = [r for chunk in pool.run_processes(context, DiesOnceThenWaits, work, 1, stop) for r in chunk]
    finally:
        timer.cancel()
    assert rows == [{"run": "1", "stopped": "True"}]
    assert work.tries == {0: 1} and list(work.queue) == [[0]]  # run 0 is left for --resume


@linux
def test_after_the_stop_no_new_batch_starts():
    stop = threading.Event()
    work = pool.Work([0, 1, 2, 3], 1, _context())
    rows = []
    for chunk in pool.run_processes(_context(), Stub, work, 1, stop):
        rows += chunk
        stop.set()
    assert [r["run"] for r in rows] == ["0"] and list(work.queue) == [[1], [2], [3]]  # left for --resume


@linux
def test_rows_come_as_runs_end_whichever_worker_ran_them():
    work = pool.Work([0, 1], 1, _context())
    chunks = [[r["run"] for r in chunk] for chunk in pool.run_processes(_context(), FirstIsSlow, work, 2,
                                                                       threading.Event())]
    assert chunks == [["1"], ["0"]]  # worker 2's row is not held back behind worker 1's slow run


@linux
def test_a_worker_that_died_while_idle_refuses_a_batch():
    ctx = mp.get_context("fork")
    slot = pool._Slot(ctx, _context(), Stub, ctx.Event())
    slot.proc.kill()
    slot.proc.join(5)
    assert slot.give([0]) is False and slot.batch is None
    slot.close()


@linux
def test_a_worker_told_to_stop_exits_with_status_0():
    ctx = mp.get_context("fork")
    slot = pool._Slot(ctx, _context(), Stub, ctx.Event())
    try:
        assert slot.give([3])
        rows, t0 = [], time.monotonic()
        while slot.batch is not None and time.monotonic() - t0 < 10:
            slot.conn.poll(0.1)
            rows += slot.drain()
        assert [r["run"] for r in rows] == ["3"] and slot.done == 1 and slot.batch is None
        slot.close()
        assert slot.proc.exitcode == 0
    finally:
        slot.proc.kill()


@linux
def test_a_worker_that_does_not_leave_in_time_is_killed():
    ctx = mp.get_context("fork")
    slot = pool._Slot(ctx, _context(), Stuck, ctx.Event())
    try:
        assert slot.give([0])
        time.sleep(0.1)
        t0 = time.monotonic()
        slot.close(timeout=0.3)
        assert time.monotonic() - t0 < 5.0
        assert slot.proc.exitcode == -signal.SIGKILL
    finally:
        slot.proc.kill()


@linux
def test_the_oom_count_is_read_again_while_runs_go_on_unless_it_is_unreadable(monkeypatch):
    calls = []
    monkeypatch.setattr(pool, "_cgroup_oom_kills", lambda: calls.append(1) or 0)
    rows, _ = _sweep(Slow, [0, 1], size=2)
    assert len(rows) == 2 and len(calls) >= 3  # ~0.7 s of runs, a read every 0.1 s at most
    calls.clear()
    monkeypatch.setattr(pool, "_cgroup_oom_kills", lambda: calls.append(1) or None)
    rows, _ = _sweep(Slow, [0, 1], size=2)
    assert len(rows) == 2 and len(calls) == 1  # unreadable once: never again


@pytest.mark.parametrize("path", ["/Xsweeps/job.scope", "/sweeps/job:1.scope"])
def test_a_cgroup_path_is_read_whole_whatever_its_characters(monkeypatch, tmp_path, path):
    _fake_cgroup(monkeypatch, tmp_path, f"0::{path}\n", "low 0\noom 3\noom_kill 2\n")
    assert pool._cgroup_oom_kills() == 2
