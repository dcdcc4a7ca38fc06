"""The run's loop from numba's cache without numba's compile set-up; a compile says what and how long."""

from __future__ import annotations

import os
import subprocess
import sys

import numba
import numpy as np

from fuzzy_mujoco.io.result import RunResult
from fuzzy_mujoco.sim import kernel_load
from fuzzy_mujoco.sim.timing import profile_summary
from tests.support.cli import child_env


def test_a_compile_is_announced_before_and_timed_after():
    @numba.njit
    def add_one(x):
        return x + 1.0

    said = []
    entry, timing = kernel_load.load(add_one, (np.float64(2.0),), said.append, "controller 'x' on plant 'y'")
    assert entry(2.0) == 3.0
    assert len(said) == 2 and "controller 'x' on plant 'y'" in said[0] and "warmup" in said[0]
    assert said[1].startswith("compiled in ") and timing["compile_s"] > 0
    again, timing = kernel_load.load(add_one, (np.float64(2.0),), said.append)
    assert len(said) == 2 and "compile_s" not in timing and again(1.0) == 2.0  # in memory now: no notice


CHILD = """
import sys
from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import run
res = run(load_config(None, ["sim.duration=0.05"]))
assert res.status == "completed"
print(res.extra["timing"]["compile_s"] > 0, "numba.np.arraymath" in sys.modules)
"""


def test_a_cached_run_does_not_load_numbas_compile_registries():
    env = child_env()
    subprocess.run([sys.executable, "-c", CHILD], check=True, env=env, capture_output=True)  # fills the cache
    out = subprocess.run([sys.executable, "-c", CHILD], check=True, env=env, capture_output=True, text=True)
    assert out.stdout.split() == ["False", "False"]  # loaded, not compiled, and numba's registries untouched


def test_the_profile_headline_is_the_stepping_alone():
    timing = {"steps": 1000, "kernel_s": 0.002, "kernel_cpu_s": 0.002, "cache_load_s": 0.4, "setup_s": 0.05}
    res = RunResult("completed", "", {}, {"n_steps": 1000}, 0.5, extra={"engine": "compiled", "timing": timing})
    head, fixed = profile_summary(res)
    assert "2.00 us/step stepping" in head
    assert "numba cache load 0.400 s" in fixed and "set-up 0.050 s" in fixed


def test_a_run_under_numba_disable_jit_completes():
    """scripts/mutation_score.py runs the suite with NUMBA_DISABLE_JIT=1: the loop is then a plain function
    (no overloads to load), and a run must still complete on the same source."""
    import subprocess
    import sys

    code = ("import fuzzy_mujoco as fm; r = fm.run(None, ['sim.duration=0.01']); "
            "print(r.status, r.extra['engine'], len(r.series['t']))")
    env = {**os.environ, "NUMBA_DISABLE_JIT": "1"}
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120, env=env)
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.split() == ["completed", "compiled", "10"]


def test_the_compile_notice_gives_the_measured_estimate_scaled_by_the_load(monkeypatch):
    further, first = kernel_load.COMPILE_SECONDS
    monkeypatch.setattr(kernel_load.os, "sched_getaffinity", lambda pid: {0, 1}, raising=False)
    monkeypatch.setattr(kernel_load.os, "getloadavg", lambda: (0.3, 0.3, 0.3))
    idle = kernel_load.compile_message("controller 'x'", first=True)
    assert f"about {first:.0f} s" in idle and "at this load" not in idle and "controller 'x'" in idle
    assert f"about {further:.0f} s" in kernel_load.compile_message(first=False)
    monkeypatch.setattr(kernel_load.os, "getloadavg", lambda: (5.0, 5.0, 5.0))
    busy = kernel_load.compile_message(first=True)
    assert f"~{first * 3:.0f} s at this load (5.0 on 2 cores)" in busy  # (5 + 1) / 2 cores
    assert kernel_load._shared_stages_missing((np.float64(1.0),))  # not a chain's arguments: the longer one
