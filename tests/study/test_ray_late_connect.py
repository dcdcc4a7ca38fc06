"""A Ray connection given up on (the time bound passed) that succeeds later is shut down at once.

Ray's connect blocks in C++ where it cannot be cancelled, so after ``RAY_CONNECT_S`` the sweep reports
the failure and leaves the attempt on its daemon thread. If that attempt then connects, this process
would silently be on the cluster the user was told had failed (a later ``fm.sweep`` in the same session
would find ``ray.is_initialized()`` true and run there). A stand-in for ``ray`` whose ``init`` returns
late shows the thread disconnecting.
"""

from __future__ import annotations

import threading
import time

import pytest

from fuzzy_mujoco.study import backends


class LateRay:
    """``init`` connects after ``delay`` seconds; ``shutdown`` disconnects."""

    def __init__(self, delay: float) -> None:
        self.delay = delay
        self.connected = False
        self.shutdowns = 0

    def init(self, **kwargs: object) -> None:
        time.sleep(self.delay)
        self.connected = True

    def shutdown(self) -> None:
        self.connected = False
        self.shutdowns += 1


def _wait_for_the_connect_thread(timeout: float) -> None:
    deadline = time.monotonic() + timeout
    while any(t.name == "ray-connect" for t in threading.enumerate()) and time.monotonic() < deadline:
        time.sleep(0.01)


def test_a_connection_that_succeeds_after_the_give_up_is_shut_down() -> None:
    ray = LateRay(delay=0.5)
    with pytest.raises(backends._ConnectTimeout):
        backends._join_cluster(ray, {"address": "10.0.0.1:6379"}, limit=0.1, where="--ray-address x")
    assert ray.connected is False  # not yet: still connecting on its thread
    _wait_for_the_connect_thread(5.0)
    assert (ray.connected, ray.shutdowns) == (False, 1)


def test_a_connection_within_the_bound_stays_connected() -> None:
    ray = LateRay(delay=0.05)
    backends._join_cluster(ray, {"address": "10.0.0.1:6379"}, limit=5.0, where="--ray-address x")
    _wait_for_the_connect_thread(5.0)
    assert (ray.connected, ray.shutdowns) == (True, 0)
