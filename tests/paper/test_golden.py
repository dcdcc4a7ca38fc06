"""The six Section 5 experiments hold to the golden series recorded before the single-chain refactor.

``tests/golden/`` was written by ``scripts/record_golden.py`` on main at commit 5dba8a1 (the last commit
with two engines), so these are regression fixtures: they say "nothing moved", not "this is right". What
makes them right is checked elsewhere against closed forms (eq. 42, 68, 76, 78) and the paper's claims
(tests/test_paper_experiments.py). A change that moves them on purpose re-records them and says why.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.sim.engine import run

GOLDEN = Path(__file__).parents[1] / "golden"
DECIMATE = 50
EXPERIMENTS = [f"ex{i}_controller{j}" for i in (1, 2) for j in (1, 2, 3)]
RTOL = 1e-9


def _close(a, b, rtol=RTOL):
    a, b = np.asarray(a, float), np.asarray(b, float)
    scale = np.maximum(np.abs(b), 1e-12 * max(1.0, float(np.max(np.abs(b), initial=0.0))))
    return np.max(np.abs(a - b) / scale, initial=0.0) <= rtol


@pytest.fixture(scope="module", params=EXPERIMENTS)
def golden_run(request):
    name = request.param
    res = run(load_config(config_path(f"paper/{name}.yaml")))
    return name, res, np.load(GOLDEN / f"{name}.npz"), json.loads((GOLDEN / f"{name}.metrics.json").read_text())


def test_series_match_the_golden_fixtures(golden_run):
    name, res, gold, _ = golden_run
    for key in gold.files:
        got = np.asarray(res.series[key])[::DECIMATE]
        assert got.shape == gold[key].shape, (name, key)
        assert _close(got, gold[key]), (name, key, np.max(np.abs(got - gold[key])))


def test_metrics_match_the_golden_fixtures(golden_run):
    name, res, _, metrics = golden_run
    for key, want in metrics.items():
        got = res.metrics[key]
        if isinstance(want, (int, float)) and not isinstance(want, bool) or isinstance(want, list) and want and isinstance(want[0], (int, float)):
            assert _close(got, want), (name, key, got, want)
        else:
            assert got == want, (name, key, got, want)


@pytest.mark.parametrize("name", EXPERIMENTS)
def test_interpreted_prefix_is_the_compiled_series(name, request):
    """The interpreted chain (the same source run by CPython) gives the compiled series bit for bit, over
    the first 0.3 s of each experiment (and so the golden prefix too)."""
    cfg = load_config(config_path(f"paper/{name}.yaml"), ["sim.duration=0.3"])
    a, b = run(cfg, engine="compiled"), run(cfg, engine="interpreted")
    assert (a.extra["engine"], b.extra["engine"]) == ("compiled", "interpreted")
    gold = np.load(GOLDEN / f"{name}.npz")
    for key in gold.files:
        assert np.array_equal(a.series[key], b.series[key]), (name, key)
        n = len(a.series[key][::DECIMATE])
        assert _close(b.series[key][::DECIMATE], gold[key][:n]), (name, key)
