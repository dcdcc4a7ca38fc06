"""A new sweep on local worker processes has its workers check their share of the runs (driver._check_in_pool):
the same table, the same first error, the same warnings as when the driver checks every run itself."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.study import expand
from fuzzy_mujoco.study.driver import POOL_CHECK_MIN, run_sweep
from fuzzy_mujoco.study.results import read_table

N = POOL_CHECK_MIN


def _spec(me: list[float] | None = None, engine: list[str] | None = None) -> dict:
    spec: dict = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.01"]}
    if me is not None:
        spec["grid"] = {"plant.params.me": me}
    elif engine is not None:
        spec["grid"] = {"sim.engine": engine}
    else:
        spec["samples"] = {"n": N, "seed": 2, "plant.params.me": {"uniform": [1.5, 2.5]}}
    return spec


def _rows(folder) -> list[dict]:
    return [{k: v for k, v in r.items() if k != "wall_time_s"} for r in read_table(folder)]


def test_the_workers_check_the_runs_and_the_table_is_one_workers(tmp_path, monkeypatch):
    calls: list[int] = []
    real = expand.resolve_plan

    def counted(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(expand, "resolve_plan", counted)  # the forked workers count in their own memory
    pooled = run_sweep(_spec(), out=tmp_path / "two", workers=2)
    assert len(calls) == 1  # run 0, for the probe; the workers resolved the other N - 1
    alone = run_sweep(_spec(), out=tmp_path / "one", workers=1)
    assert len(calls) == 1 + N
    assert pooled.counts == alone.counts == {"completed": N}
    assert _rows(pooled.folder) == _rows(alone.folder)


def test_the_first_bad_run_raises_its_own_error_and_nothing_is_written(tmp_path):
    me = [2.0] * (N + 8)
    me[N + 2] = me[N] = -1.0  # two bad runs, in two workers' shares (batches of 3, every other to a worker)
    with pytest.raises(ConfigError) as alone:
        run_sweep(_spec(me), out=tmp_path / "one", workers=1)
    with pytest.raises(ConfigError) as pooled:
        run_sweep(_spec(me), out=tmp_path / "two", workers=2)
    assert f"run {N}" in str(alone.value)
    assert str(pooled.value) == str(alone.value)
    assert not (tmp_path / "two").exists() and not (tmp_path / "one").exists()


def test_a_warning_of_a_run_a_worker_checked_reaches_the_caller(tmp_path):
    from fuzzy_mujoco.config.loader import ConfigWarning

    engines = ["auto"] * (N - 1) + ["reference"]  # the last run: the deprecated name of interpreted
    with pytest.warns(ConfigWarning, match="deprecated"):
        out = run_sweep(_spec(engine=engines), out=tmp_path / "s", workers=2)
    assert out.counts == {"completed": N}


def test_run_folders_and_a_killed_worker_use_the_folder_made_after_the_check(tmp_path, monkeypatch):
    from fuzzy_mujoco.study.worker import CRASH_ENV, run_folder_name

    monkeypatch.setenv(CRASH_ENV, "5:kill:once")  # its marker file goes in the sweep's folder
    spec = {**_spec(), "per_run_folders": True}
    out = run_sweep(spec, out=tmp_path / "s", workers=2)
    assert out.counts == {"completed": N}  # run 5 ran again on a new fork
    assert (out.folder / ".test-crash-5").is_file()
    assert all((out.folder / run_folder_name(i) / "metrics.json").is_file() for i in range(N))


def test_a_worker_that_dies_while_checking_leaves_the_check_to_the_driver(tmp_path, monkeypatch):
    import os

    from fuzzy_mujoco.study import pool

    real = pool.check_share

    def dies_in_worker_1(context, runs, keep):
        if 0 not in runs:  # worker 0's share starts with run 0
            os._exit(3)
        return real(context, runs, keep)

    monkeypatch.setattr(pool, "check_share", dies_in_worker_1)  # the forks inherit it
    calls: list[int] = []
    resolve = expand.resolve_plan
    monkeypatch.setattr(expand, "resolve_plan", lambda *a, **k: calls.append(1) or resolve(*a, **k))
    out = run_sweep(_spec(), out=tmp_path / "s", workers=2)
    assert len(calls) == N  # run 0, then the other runs, here
    assert out.counts == {"completed": N}
    assert sorted(int(r["run"]) for r in read_table(out.folder)) == list(range(N))
