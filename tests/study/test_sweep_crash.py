"""A sweep always finishes: a run that kills its worker is a failed row, the rest of its batch runs, the
driver's death takes its workers with it, and an unreachable Ray address ends at once with exit 2.

Workers are crashed on purpose through FUZZY_MUJOCO_TEST_CRASH (read from the environment only, never
from a config or a spec; see fuzzy_mujoco.study.worker._test_crash).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest
import yaml

from fuzzy_mujoco.study import backends
from fuzzy_mujoco.study.driver import run_sweep
from fuzzy_mujoco.study.worker import CRASH_ENV
from tests.support.cli import cli
from tests.support.sweep import rows_without_wall_time

SPEC = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.05"],
        "samples": {"n": 10, "seed": 3, "plant.params.me": {"uniform": [1.0, 3.0]}}}
CRASH = 5


_rows = rows_without_wall_time


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "s"
    run_sweep(SPEC, out=out, workers=1)
    return _rows(out)


def _check_crash_table(out, reference, reason):
    rows = _rows(out)
    assert [int(r["run"]) for r in rows] == list(range(10))
    failed = [r for r in rows if r["status"] == "failed"]
    assert [r["run"] for r in failed] == [str(CRASH)]
    assert failed[0]["message"] == f"the worker running it died 2 times: {reason}"
    assert failed[0]["plant.params.me"] == reference[CRASH]["plant.params.me"]
    # every other row is the very row of an uninterrupted sweep: the rest of the batch ran
    assert [r for r in rows if r["run"] != str(CRASH)] == [r for r in reference if r["run"] != str(CRASH)]


@pytest.mark.parametrize("how, mode, reason", [
    ("kill", "process", "it was killed by SIGKILL"),
    ("exit", "process", "it exited with status 7"),
    ("raise", "thread", "it raised SystemExit: 7"),
], ids=["sigkill", "os._exit", "thread-SystemExit"])
def test_a_run_that_kills_its_worker_is_a_failed_row_and_the_sweep_finishes(
        reference, tmp_path, monkeypatch, how, mode, reason):
    monkeypatch.setattr(backends, "batch_size", lambda n, w, cap=64: 4)  # runs 4-7 share the crash's batch
    monkeypatch.setenv(CRASH_ENV, f"{CRASH}:{how}")
    out = tmp_path / "s"
    outcome = run_sweep(SPEC, out=out, workers=2, local_mode=mode)
    assert outcome.counts == {"completed": 9, "failed": 1} and outcome.exit_code == 3
    _check_crash_table(out, reference, reason)
    again = run_sweep(resume=out, workers=2, local_mode=mode)  # nothing left to do
    assert again.ran == 0 and again.exit_code == 3 and _rows(out) == _rows(out)


def test_a_worker_that_dies_once_is_replaced_and_the_run_completes(reference, tmp_path, monkeypatch):
    monkeypatch.setenv(CRASH_ENV, f"{CRASH}:kill:once")
    out = tmp_path / "s"
    outcome = run_sweep(SPEC, out=out, workers=2)
    assert outcome.counts == {"completed": 10} and outcome.exit_code == 0
    assert _rows(out) == reference


def test_the_cli_reports_a_crashed_run_with_exit_3_and_its_folder(reference, tmp_path):
    spec = tmp_path / "s.yaml"
    spec.write_text(yaml.safe_dump(SPEC))
    out = tmp_path / "o"
    proc = cli("sweep", str(spec), "--out", str(out), "--workers", "2", env={**os.environ, CRASH_ENV: f"{CRASH}:kill"},
               timeout=300)
    assert proc.returncode == 3, proc.stderr
    assert "internal error" not in proc.stderr and "DIR" not in proc.stdout + proc.stderr
    assert proc.stdout.startswith(f"sweep {out}: 10/10 runs (9 completed, 1 failed)")
    _check_crash_table(out, reference, "it was killed by SIGKILL")


def test_on_ray_a_crashed_worker_is_a_failed_row_and_the_rest_of_its_batch_runs(reference, tmp_path, monkeypatch):
    pytest.importorskip("ray")
    monkeypatch.setattr(backends, "batch_size", lambda n, w, cap=64: 4)
    monkeypatch.setenv(CRASH_ENV, f"{CRASH}:kill")  # the private instance's workers inherit it
    out = tmp_path / "s"
    outcome = run_sweep(SPEC, out=out, workers=2, backend="ray")
    assert outcome.counts == {"completed": 9, "failed": 1} and outcome.exit_code == 3
    _check_crash_table(out, reference, "its Ray worker process died (killed, out of memory, or a crash in native code)")


def _children(pid: int) -> list[int]:
    out = subprocess.run(["ps", "-o", "pid=", "--ppid", str(pid)], capture_output=True, text=True).stdout
    return [int(p) for p in out.split()]


def _alive(pid: int) -> bool:
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return False
    return state != "Z"


@pytest.mark.skipif(not sys.platform.startswith("linux"), reason="PR_SET_PDEATHSIG is Linux's")
def test_killing_the_driver_with_sigkill_takes_its_workers_with_it(tmp_path):
    spec = tmp_path / "long.yaml"
    spec.write_text(yaml.safe_dump({**SPEC, "overrides": ["sim.duration=20.0"], "samples": {**SPEC["samples"], "n": 40}}))
    out = tmp_path / "s"
    proc = subprocess.Popen([sys.executable, "-m", "fuzzy_mujoco", "sweep", str(spec), "--out", str(out),
                             "--workers", "2", "--quiet"], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    deadline = time.time() + 120
    workers: list[int] = []
    while time.time() < deadline and len(workers) < 2:
        workers = _children(proc.pid)
        time.sleep(0.1)
    assert len(workers) == 2
    os.kill(proc.pid, signal.SIGKILL)
    assert proc.wait(10) == -signal.SIGKILL  # it was still running: the workers were at work
    deadline = time.time() + 5
    while time.time() < deadline and any(_alive(w) for w in workers):
        time.sleep(0.05)
    assert not any(_alive(w) for w in workers)


def test_an_unreachable_ray_address_ends_at_once_with_one_line_and_no_folder(tmp_path):
    pytest.importorskip("ray")
    spec = tmp_path / "s.yaml"
    spec.write_text(yaml.safe_dump(SPEC))
    t0 = time.time()
    proc = cli("sweep", str(spec), "--backend", "ray", "--ray-address", "127.0.0.1:1", "--out",
               str(tmp_path / "o" / "s"), cwd=tmp_path, timeout=60)
    assert time.time() - t0 < 15
    assert proc.returncode == 2
    lines = proc.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("fuzzy-mujoco: error: --ray-address 127.0.0.1:1: ")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["s.yaml"]  # no folder, not even its parent


def test_every_exit_code_is_in_the_documented_table_and_a_sweep_gives_0_and_2(tmp_path):
    from fuzzy_mujoco.cli.main import EXIT_CODES, main

    text = (Path(__file__).parents[2] / "docs" / "cli.md").read_text()
    table = text[text.index("**Exit codes.**"):].split("\n\n")[1]
    documented = [int(line.split("|")[1]) for line in table.splitlines()[2:]]
    assert documented == list(EXIT_CODES)
    spec = tmp_path / "s.yaml"
    spec.write_text(yaml.safe_dump({**SPEC, "samples": {"n": 2, "seed": 1}}))
    assert main(["sweep", str(spec), "--out", str(tmp_path / "ok"), "--workers", "1", "--quiet"]) == 0
    bad = tmp_path / "bad.yaml"
    bad.write_text(yaml.safe_dump({**SPEC, "grid": {"controller.adaptation.sigma": [-1.0]}}))
    assert main(["sweep", str(bad), "--out", str(tmp_path / "no"), "--workers", "1"]) == 2
    assert not (tmp_path / "no").exists()
    # 3: test_the_cli_reports_a_crashed_run_with_exit_3_and_its_folder; 4: test_sweep_run's signal test;
    # 2 for Ray: test_an_unreachable_ray_address_ends_at_once_with_one_line_and_no_folder


def test_work_requeues_the_rest_of_a_batch_and_retries_the_crashed_run_alone_last():
    from fuzzy_mujoco.study.driver import load_spec
    from fuzzy_mujoco.study.expand import Plan
    from fuzzy_mujoco.study.pool import MAX_TRIES, Work, crash_reason
    from fuzzy_mujoco.study.worker import Context

    plan = Plan(load_spec(SPEC))
    work = Work(list(range(10)), 4, Context(plan, "unused"))
    assert work.next() == [0, 1, 2, 3]
    assert work.crashed([0, 1, 2, 3], 1, "it was killed by SIGKILL") == []  # run 1 died; 0 was sent
    assert list(work.queue) == [[2, 3], [4, 5, 6, 7], [8, 9], [1]]
    assert [work.next() for _ in range(4)] == [[2, 3], [4, 5, 6, 7], [8, 9], [1]]
    assert work.crashed([2, 3], 2, "x") == [] and work.next() is None  # it died after its last row: no run's fault
    failed = work.crashed([1], 0, "it was killed by SIGKILL")  # the second death under run 1: final
    assert failed[0]["message"] == f"the worker running it died {MAX_TRIES} times: it was killed by SIGKILL"
    assert failed[0]["run"] == "1" and failed[0]["status"] == "failed" and work.next() is None
    assert crash_reason(-signal.SIGSEGV) == "it was killed by SIGSEGV" and crash_reason(3) == "it exited with status 3"
