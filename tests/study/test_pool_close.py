"""Closing a pool: every worker is told to exit before any is joined, so their exits overlap."""

from __future__ import annotations

import multiprocessing as mp

import pytest

from fuzzy_mujoco.study import pool as pool_mod
from fuzzy_mujoco.study.pool import close_slots


class _FakeSlot:
    def __init__(self, name: str, log: list[str]):
        self.name, self.log = name, log

    def quit(self) -> None:
        self.log.append(f"quit {self.name}")

    def close(self) -> None:
        self.log.append(f"close {self.name}")


def test_every_worker_is_told_to_quit_before_the_first_join():
    log: list[str] = []
    close_slots([_FakeSlot("a", log), _FakeSlot("b", log), _FakeSlot("c", log)])
    assert log[:3] == ["quit a", "quit b", "quit c"]
    assert sorted(log[3:]) == ["close a", "close b", "close c"]


def _idle_worker(conn) -> None:
    while conn.recv() is not None:
        pass


@pytest.mark.skipif("fork" not in mp.get_all_start_methods(), reason="forked workers (Linux)")
def test_close_slots_ends_real_workers_and_a_second_close_is_harmless():
    ctx = mp.get_context("fork")
    slots = []
    for _ in range(2):
        slot = pool_mod._Slot.__new__(pool_mod._Slot)
        ours, theirs = ctx.Pipe()
        slot.proc = ctx.Process(target=_idle_worker, args=(theirs,), daemon=True)
        slot.proc.start()
        theirs.close()
        slot.conn, slot.batch, slot.done = ours, None, 0
        slots.append(slot)
    close_slots(slots)
    assert [s.proc.exitcode for s in slots] == [0, 0]
    close_slots(slots)  # closed pipes: quit's OSError is swallowed, join returns at once
    assert [s.proc.is_alive() for s in slots] == [False, False]
