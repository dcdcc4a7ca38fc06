"""How a crashed sweep run's ``failed`` row names the death of its worker, "out of memory" included.

The OOM wording comes from the kernel's count of OOM kills in the driver's cgroup (cgroup v2's
``memory.events``, line ``oom_kill N``), read before the driver waits on its workers and again when one
has died of SIGKILL. Nothing here exhausts memory: the tests fake that source, either as a fake cgroup
tree under ``tmp_path`` (the parser) or as a counter that the kernel would have raised (the whole sweep).
"""

from __future__ import annotations

import itertools
import signal
from pathlib import Path

import pytest

from fuzzy_mujoco.study import pool
from fuzzy_mujoco.study.driver import run_sweep
from fuzzy_mujoco.study.worker import CRASH_ENV
from tests.support.sweep import rows

SPEC = {
    "base": "paper/ex1_controller1",
    "overrides": ["sim.duration=0.05"],
    "samples": {"n": 6, "seed": 3, "plant.params.me": {"uniform": [1.0, 3.0]}},
}
CRASH = 4
OOM = " (out of memory: the kernel's OOM killer)"


def _fake_cgroup(monkeypatch, root: Path, cgroup_line: str, events: str | None) -> None:
    """Point the module's ``/proc`` and ``/sys`` paths into ``root`` and write the two files there."""
    (root / "proc" / "self").mkdir(parents=True)
    (root / "proc" / "self" / "cgroup").write_text(cgroup_line)
    rel = cgroup_line.strip().splitlines()[-1].split(":", 2)[2].lstrip("/")
    group = root / "sys" / "fs" / "cgroup" / rel
    group.mkdir(parents=True)
    if events is not None:
        (group / "memory.events").write_text(events)
    monkeypatch.setattr(pool, "Path", lambda p: root / str(p).lstrip("/"))


@pytest.mark.parametrize(
    "events, count",
    [
        ("low 0\nhigh 0\nmax 12\noom 3\noom_kill 3\noom_group_kill 0\n", 3),
        ("oom_kill 0\n", 0),
        ("low 0\noom 1\n", None),  # no oom_kill line: unknown, never "no OOM"
        ("oom_kill many\n", None),
        (None, None),  # no memory.events (cgroup v1, or no memory controller)
    ],
    ids=["v2", "zero", "no-line", "garbage", "no-file"],
)
def test_the_oom_kill_count_is_read_from_the_cgroups_memory_events(tmp_path, monkeypatch, events, count):
    _fake_cgroup(monkeypatch, tmp_path, "0::/user.slice/session-7.scope\n", events)
    assert pool._cgroup_oom_kills() == count


def test_the_last_line_of_proc_self_cgroup_names_the_group(tmp_path, monkeypatch):
    # a hybrid host lists v1 controllers first; the unified (v2) group is the last line, "0::PATH"
    _fake_cgroup(monkeypatch, tmp_path, "12:cpuset:/\n0::/system.slice/ci.service\n", "oom_kill 4\n")
    assert pool._cgroup_oom_kills() == 4


@pytest.mark.parametrize(
    "exitcode, before, after, text",
    [
        (-signal.SIGKILL, 3, 4, "it was killed by SIGKILL" + OOM),
        (-signal.SIGKILL, 3, 3, "it was killed by SIGKILL"),  # killed by someone else: no OOM kill counted
        (-signal.SIGKILL, None, 4, "it was killed by SIGKILL"),  # no count before: nothing to compare
        (-signal.SIGKILL, 3, None, "it was killed by SIGKILL"),  # the count became unreadable
        (-signal.SIGSEGV, 3, 4, "it was killed by SIGSEGV"),  # the OOM killer only sends SIGKILL
        (7, 3, 4, "it exited with status 7"),
        (0, 3, 4, "it exited with status 0"),
        (None, 3, 4, "it vanished"),
        (-77, None, None, "it was killed by signal 77"),  # not a signal Python names
    ],
)
def test_crash_reason_names_the_signal_or_status_and_oom_only_for_a_counted_sigkill(
    monkeypatch, exitcode, before, after, text
):
    monkeypatch.setattr(pool, "_cgroup_oom_kills", lambda: after)
    assert pool.crash_reason(exitcode, before) == text


@pytest.mark.parametrize(
    "how, reason",
    [
        ("kill", "it was killed by SIGKILL" + OOM),
        ("exit", "it exited with status 7"),  # a count that grew does not make an exit an OOM kill
    ],
)
def test_a_run_whose_worker_the_oom_killer_ends_is_a_failed_row_saying_out_of_memory(
    tmp_path, monkeypatch, how, reason
):
    # the fake kernel: the cgroup's OOM-kill count has grown at every read (as if each death were one)
    counter = itertools.count(10)
    monkeypatch.setattr(pool, "_cgroup_oom_kills", lambda: next(counter))
    monkeypatch.setenv(CRASH_ENV, f"{CRASH}:{how}")
    out = tmp_path / "s"
    outcome = run_sweep(SPEC, out=out, workers=2, local_mode="process")  # 1 worker runs in the driver
    assert outcome.counts == {"completed": 5, "failed": 1} and outcome.exit_code == 3
    failed = [r for r in rows(out) if r["status"] == "failed"]
    assert [r["run"] for r in failed] == [str(CRASH)]
    assert failed[0]["message"] == f"the worker running it died {pool.MAX_TRIES} times: {reason}"
