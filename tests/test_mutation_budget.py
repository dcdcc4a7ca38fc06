"""``scripts/mutation_score.py`` shares its budget by mutants: one sample size for every module, capped by
each module's count, at least the floor, the time a small module leaves going to the others."""

from __future__ import annotations

import importlib.util
import os
import sys
from pathlib import Path

import pytest


@pytest.fixture(scope="module")
def share_mutants():
    env, bytecode = dict(os.environ), sys.dont_write_bytecode
    path = Path(__file__).resolve().parents[1] / "scripts" / "mutation_score.py"
    spec = importlib.util.spec_from_file_location("mutation_score_under_test", path)
    module = importlib.util.module_from_spec(spec)
    try:
        spec.loader.exec_module(module)  # sets NUMBA_DISABLE_JIT for its own children: undone below
    finally:
        os.environ.clear()
        os.environ.update(env)
        sys.dont_write_bytecode = bytecode
    return module.share_mutants


def test_every_module_runs_the_same_number_of_mutants_that_fits_the_budget(share_mutants):
    cost = {"slow": 10.0, "quick": 1.0}
    plan = share_mutants(cost, {"slow": 500, "quick": 500}, 110.0, 5)
    assert plan == {"slow": 10, "quick": 10}  # 10 * 10 s + 10 * 1 s = 110 s: a slow subset is sampled as much
    assert sum(plan[m] * cost[m] for m in cost) <= 110.0


def test_a_module_with_few_mutants_leaves_its_time_to_the_others(share_mutants):
    plan = share_mutants({"a": 1.0, "b": 10.0}, {"a": 100, "b": 3}, 50.0, 5)
    assert plan == {"a": 20, "b": 3}  # b has only 3; 20 * 1 s + 3 * 10 s = 50 s


def test_the_floor_holds_whatever_the_budget_but_never_above_a_modules_count(share_mutants):
    assert share_mutants({"a": 1.0, "b": 30.0}, {"a": 100, "b": 2}, 0.0, 5) == {"a": 5, "b": 2}
