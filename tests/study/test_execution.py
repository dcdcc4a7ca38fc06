"""``workers``, ``backend``, ``ray_address``, ``local_mode``: one keyword group, checked once
(:mod:`fuzzy_mujoco.study.execution`), taken by ``run_sweep`` and ``benchmark`` without widening them."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.study import driver
from fuzzy_mujoco.study.benchmark_suite import benchmark
from fuzzy_mujoco.study.execution import Execution

SPEC = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.01"], "grid": {"controller.k0": [0.1]}}


def test_an_execution_checks_its_backend_and_workers_in_the_flags_words():
    assert Execution(workers=2, backend="ray").options() == {
        "workers": 2, "backend": "ray", "ray_address": None, "local_mode": None,
    }  # fmt: skip
    with pytest.raises(FuzzyMujocoError, match=r"^--backend: expected one of local, ray, got 'slurm'$"):
        Execution(backend="slurm")
    for bad in (0, -1, 2.0, True):
        with pytest.raises(FuzzyMujocoError, match=r"^--workers: expected an integer >= 1"):
            Execution(workers=bad)


def test_run_sweep_refuses_a_bad_option_before_writing_anything(tmp_path):
    with pytest.raises(FuzzyMujocoError, match="--backend"):
        driver.run_sweep(SPEC, out=tmp_path / "s", backend="slurm")
    with pytest.raises(TypeError, match=r"run_sweep\(\) got an unexpected keyword argument 'wokers'"):
        driver.run_sweep(SPEC, out=tmp_path / "s", wokers=2)  # type: ignore[call-arg]
    assert not (tmp_path / "s").exists()


def test_benchmark_hands_its_execution_keywords_to_every_sweep(tmp_path, monkeypatch):
    seen = []

    class Stop(Exception):
        pass

    def fake_run_sweep(spec, **kwargs):
        seen.append(kwargs)
        raise Stop

    monkeypatch.setattr(driver, "run_sweep", fake_run_sweep)
    with pytest.raises(Stop):
        benchmark(out=tmp_path / "b", cache=None, workers=3, local_mode="thread", ray_address=None)
    assert seen == [
        {"out": tmp_path / "b" / "sweeps" / "suite", "progress": False, "workers": 3, "backend": "local",
         "ray_address": None, "local_mode": "thread"}
    ]  # fmt: skip
    with pytest.raises(TypeError, match=r"benchmark\(\) got an unexpected keyword argument 'threads'"):
        benchmark(out=tmp_path / "c", cache=None, threads=2)  # type: ignore[call-arg]
    with pytest.raises(FuzzyMujocoError, match="--workers"):
        benchmark(out=tmp_path / "c", cache=None, workers=0)
    assert not (tmp_path / "c").exists()
