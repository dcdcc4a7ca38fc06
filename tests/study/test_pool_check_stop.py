"""A stop (Ctrl-C, SIGTERM) during the workers' shared check of a sweep's runs (study/pool.py, Pool.check)
is seen within a fraction of a second, not only once every worker has answered."""

from __future__ import annotations

import sys
import threading
import time

import pytest

from fuzzy_mujoco.study import pool
from fuzzy_mujoco.study.worker import Context
from tests.study.test_pool_workers import Stub

CHECK_S = 0.5  # seconds a worker spends checking one run


class SlowPlan:
    """A plan whose every run takes CHECK_S to check (in the forked workers)."""

    shapes: dict[str, int] = {}

    def validate(self, runs, keep):
        for _ in runs:
            time.sleep(CHECK_S)


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="the pool forks")
def test_a_stop_during_the_shared_check_is_seen_at_once():
    context = Context(plan=SlowPlan(), out_dir="unused")
    workers = pool.Pool(context, Stub, 2)
    stop = threading.Event()
    threading.Timer(0.3, stop.set).start()
    t0 = time.monotonic()
    try:
        with pytest.raises(KeyboardInterrupt):
            workers.check(pool.Work(list(range(8)), 1, context), keep=0, stop=stop)
        waited = time.monotonic() - t0
    finally:
        workers.close()
    # each worker's share takes 4 x CHECK_S = 2 s; the driver looks at the stop every POLL_S
    assert waited < 0.3 + 1.0, f"the stop was seen after {waited:.2f} s"
