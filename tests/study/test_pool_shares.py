"""How the local pool shares a sweep's checks (study/pool.py, issue 19): every ``workers``-th batch to each
worker, each worker later taking first the batches it checked; a worker's check stops at its first bad run
and keeps only its first plans; the driver merges the answers (lowest bad run, each kind of run with its
first run in run order, each warning once). Pure Python: no process is started."""

from __future__ import annotations

import threading
import warnings
from types import SimpleNamespace

from fuzzy_mujoco.study.pool import Pool, Work, check_share


def _work(runs: int = 10, size: int = 2) -> Work:
    return Work(list(range(runs)), size, SimpleNamespace())


def test_each_worker_checks_every_workers_th_batch_and_owns_it():
    w = _work()
    assert w.shares(2) == [[0, 1, 4, 5, 8, 9], [2, 3, 6, 7]]
    assert w.owner == {0: 0, 2: 1, 4: 0, 6: 1, 8: 0}  # keyed by a batch's first run
    assert _work().shares(3) == [[0, 1, 6, 7], [2, 3, 8, 9], [4, 5]]


def test_a_worker_takes_the_batches_it_checked_first_then_any():
    w = _work()
    w.shares(2)
    assert [w.next(1), w.next(1)] == [[2, 3], [6, 7]]
    assert w.next(1) == [0, 1]  # none of its own left: the next in line
    assert w.next(None) == [4, 5] and w.next(0) == [8, 9] and w.next(0) is None


class _Plan:
    """A plan whose run 3 is bad and whose run 1 warns; it records what each validate call keeps."""

    def __init__(self):
        self.calls: list[tuple[int, int]] = []
        self.shapes = {"direct/arm": 0}

    def validate(self, runs, keep):
        (run,) = list(runs)
        self.calls.append((run, keep))
        if run == 1:
            warnings.warn("run 1 warns", UserWarning, stacklevel=1)
        if run == 3:
            raise ValueError("bad run")


def test_a_workers_check_stops_at_its_first_bad_run_and_keeps_only_its_first_plans():
    plan = _Plan()
    bad, shapes, notes = check_share(SimpleNamespace(plan=plan), [0, 1, 2, 3, 4], keep=2)
    assert (bad, shapes) == (3, {"direct/arm": 0})
    assert plan.calls == [(0, 1), (1, 1), (2, 0), (3, 0)]  # run 4 is never checked
    assert notes == [(UserWarning, "run 1 warns")]
    plan = _Plan()
    assert check_share(SimpleNamespace(plan=plan), [4, 2], keep=0)[0] is None and plan.calls == [(4, 0), (2, 0)]


def test_the_driver_merges_the_workers_answers():
    pool = Pool.__new__(Pool)  # no processes: the answers are given
    pool.slots = [object(), object()]
    sent: list[list[tuple]] = []
    answers = [
        ("checked", 7, {"pd/arm": 4, "direct/arm": 0}, [(UserWarning, "a"), (UserWarning, "b")]),
        ("checked", 5, {"direct/arm": 2, "smc/arm": 1}, [(UserWarning, "a")]),
    ]
    pool._ask = lambda msgs, stop: sent.append(msgs) or answers
    bad, shapes, notes = pool.check(_work(), keep=5, stop=threading.Event())
    assert sent == [[("check", [0, 1, 4, 5, 8, 9], 3), ("check", [2, 3, 6, 7], 3)]]  # 5 plans kept: 3 each
    assert bad == 5  # the lowest bad run of any worker
    assert list(shapes.items()) == [("direct/arm", 0), ("smc/arm", 1), ("pd/arm", 4)]  # in run order, not by name
    assert notes == [(UserWarning, "a"), (UserWarning, "b")]
    pool._ask = lambda msgs, stop: None  # a worker died: the driver checks itself
    assert pool.check(_work(), keep=5, stop=threading.Event()) is None
