"""Sweep specs: expansion of grid, zip and samples in closed form; per-run seeds; one-line spec errors."""

from __future__ import annotations

import itertools
import math

import numpy as np
import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.study.driver import load_spec, run_sweep
from fuzzy_mujoco.study.expand import Plan, draw, run_seed
from fuzzy_mujoco.study.spec import MAX_RUNS, check_spec
from tests.support.cli import cli

GRID = {"controller.adaptation.sigma": [0.005, 0.05, 0.5],
        "zip": {"controller.adaptation.gamma0": [100.0, 500.0], "controller.adaptation.gamma1": [200.0, 600.0]},
        "controller.k0": [0.1, 0.2]}
SAMPLES = {"n": 4, "seed": 11, "plant.params.me": {"uniform": [1.0, 4.0]}, "plant.x0[0]": {"normal": [0.25, 0.05]},
           "controller.k1": {"loguniform": [0.01, 1.0]}, "controller.lambda": {"choice": [1.0, 2.0, 3.0]}}


def test_grid_zip_samples_expand_in_closed_form():
    plan = Plan(check_spec({"base": "paper/ex1_controller1", "grid": GRID, "samples": SAMPLES}))
    assert len(plan) == 3 * 2 * 2 * 4  # zip is one axis; samples innermost
    points = list(itertools.product([0.005, 0.05, 0.5], [(100.0, 200.0), (500.0, 600.0)], [0.1, 0.2]))
    for run in range(len(plan)):
        v = plan.values(run)
        sigma, (g0, g1), k0 = points[run // 4]
        assert (v["controller.adaptation.sigma"], v["controller.adaptation.gamma0"],
                v["controller.adaptation.gamma1"], v["controller.k0"]) == (sigma, g0, g1, k0)
        assert 1.0 <= v["plant.params.me"] <= 4.0 and 0.01 <= v["controller.k1"] <= 1.0
        assert v["controller.lambda"] in (1.0, 2.0, 3.0)
        cfg = plan.config(run)  # the values land where their keys say, x0[0] inside the plant's default x0
        assert cfg["plant"]["params"]["me"] == v["plant.params.me"]
        assert cfg["plant"]["x0"] == [v["plant.x0[0]"], 0.0, 0.25, 0.0]
        assert cfg["controller"]["adaptation"]["gamma0"] == [g0, g0]
        assert cfg["controller"]["k0"] == [k0, k0]
    assert list(plan.spec.swept_keys) == ["controller.adaptation.sigma", "controller.adaptation.gamma0",
                                          "controller.adaptation.gamma1", "controller.k0", *list(SAMPLES)[2:]]


def test_draws_follow_the_seed_sequence_of_seed_sample_and_key():
    plan = Plan(check_spec({"grid": {"controller.k0": [0.1, 0.2]}, "samples": SAMPLES}))
    import zlib

    for run in range(len(plan)):
        s = run % 4
        rng = np.random.default_rng(np.random.SeedSequence([11, s, zlib.crc32(b"plant.params.me")]))
        assert plan.values(run)["plant.params.me"] == rng.uniform(1.0, 4.0)
        rng = np.random.default_rng(np.random.SeedSequence([11, s, zlib.crc32(b"controller.k1")]))
        assert plan.values(run)["controller.k1"] == math.exp(rng.uniform(math.log(0.01), math.log(1.0)))
    # every grid point sees the same samples (common random numbers)
    assert [plan.values(r)["plant.params.me"] for r in range(4)] == [plan.values(r)["plant.params.me"] for r in range(4, 8)]


def test_a_runs_draws_do_not_change_when_the_spec_grows_elsewhere():
    small = Plan(check_spec({"samples": {"n": 5, "seed": 3, "plant.params.me": {"uniform": [1, 4]}}}))
    big = Plan(check_spec({"grid": {"controller.k0": [0.1, 0.2, 0.3]},
                           "samples": {"n": 5, "seed": 3, "plant.params.me": {"uniform": [1, 4]},
                                       "plant.x0[2]": {"uniform": [0, 1]}}}))
    for run in range(5):
        assert big.values(10 + run)["plant.params.me"] == small.values(run)["plant.params.me"]
    assert draw("uniform", [1.0, 4.0], 3, 2, "plant.params.me") == small.values(2)["plant.params.me"]


def test_sim_seed_of_each_run_comes_from_seed_and_run_index():
    assert run_seed(5, 7) == int(np.random.SeedSequence([5, 7]).generate_state(1, dtype=np.uint32)[0])
    assert len({run_seed(5, i) for i in range(1000)}) == 1000
    plan = Plan(check_spec({"samples": {"n": 3, "seed": 5}}))
    assert [plan.config(i)["sim"]["seed"] for i in range(3)] == [run_seed(5, i) for i in range(3)]


@pytest.mark.parametrize("raw, needle", [
    ({"grid": {"controller.adaptation.sigma": [0.005, -1.0]}}, "run 1: controller.adaptation.sigma: expected a non-negative"),
    ({"samples": {"n": 2, "plant.params.me": {"uniform": [-3, -2]}}}, "run 0: plant.params.me"),
    ({"grid": {"plant.x0[7]": [0.1]}}, "run 0: plant.x0[7]: index 7 is out of range"),
    ({"grid": {"controller.nope": [1]}}, "run 0: controller.nope: unknown key"),
    ({"grid": {"zip": {"sim.duration": [1, 2], "sim.timestep": [0.001]}}}, "grid.zip: zipped lists must have the same length"),
    ({"samples": {"n": 2, "plant.params.me": {"uniform": [4, 1]}}}, "samples.plant.params.me: uniform: expected [lo, hi]"),
    ({"samples": {"n": 2, "plant.params.me": {"gauss": [4, 1]}}}, "samples.plant.params.me: expected one of"),
    ({"grid": {"sim.duration": []}}, "grid.sim.duration: expected a non-empty list"),
    ({"grid": {"a..b": [1]}}, "grid.a..b: expected a dotted key"),
    ({"grdi": {}}, "grdi: unknown key"),
    ({"base": "paper/no_such"}, "base: no config file or packaged config 'paper/no_such'"),
    ({"grid": {"sim.duration": [1]}, "samples": {"n": 2, "sim.duration": {"uniform": [1, 2]}}}, "sim.duration: swept twice"),
    ({"grid": {"sim.duration": list(range(1, 1001)), "sim.timestep": list(range(1, 1002))}}, f"at most {MAX_RUNS}"),
])
def test_a_bad_spec_fails_at_once_with_one_line_naming_the_key(raw, needle, tmp_path):
    with pytest.raises(ConfigError) as err:
        run_sweep(raw, out=tmp_path / "s", workers=1)
    msg = str(err.value)
    assert needle in msg and "\n" not in msg
    assert not (tmp_path / "s").exists()  # a failed start leaves nothing behind


def test_the_cli_reports_a_bad_run_in_one_line_with_exit_2(tmp_path):
    spec = tmp_path / "bad.yaml"
    spec.write_text("grid:\n  controller.adaptation.sigma: [0.005, 0.01, -2]\n")
    proc = cli("sweep", str(spec), "--out", str(tmp_path / "s"), timeout=120)
    assert proc.returncode == 2
    assert proc.stderr.strip() == (f"fuzzy-mujoco: error: {spec}: run 2: controller.adaptation.sigma: expected a "
                                   "non-negative number, got [-2.0, -2.0]")
    assert not (tmp_path / "s").exists()


def test_hostile_specs_are_bounded(tmp_path):
    big = tmp_path / "big.yaml"
    big.write_text("description: '" + "x" * 1_100_000 + "'\n")
    with pytest.raises(ConfigError, match="larger than"):
        load_spec(big)
    bomb = tmp_path / "bomb.yaml"  # "billion laughs": 9 levels of 10 aliases each
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    for i in range(1, 10):
        lines.append(f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]")
    bomb.write_text("description: ''\nbases:\n" + "\n".join("  " + ln for ln in lines) + "\n")
    with pytest.raises(ConfigError, match="more than"):
        load_spec(bomb)
    with pytest.raises(ConfigError, match="samples.n: expected an integer from 1"):
        check_spec({"samples": {"n": 10**9}})


def test_set_changes_the_spec_or_the_base():
    spec = load_spec({"grid": {"sim.duration": [1.0]}}, ["grid.controller.k0=[0.1, 0.3]", "samples.n=3",
                                                         "sim.timestep=0.002"])
    assert spec.n_runs == 6 and spec.overrides == ["sim.timestep=0.002"]
    assert Plan(spec).config(5)["sim"]["timestep"] == 0.002


def test_the_stored_spec_numbers_the_runs_as_the_original():
    # sweep.yaml is what --resume reads: its axes must come back in the same order (zip first here)
    spec = check_spec({"grid": {"zip": {"controller.k0": [0.1, 0.2], "controller.k1": [0.3, 0.4]},
                                "sim.duration": [1.0, 2.0, 3.0]}, "samples": {"n": 2, "seed": 1}})
    again = check_spec(spec.to_mapping())
    a, b = Plan(spec), Plan(again)
    assert [a.values(i) for i in range(len(a))] == [b.values(i) for i in range(len(b))]
    assert a.values(2) == {"controller.k0": 0.1, "controller.k1": 0.3, "sim.duration": 2.0}


def test_a_packaged_spec_is_found_by_name_from_any_folder(tmp_path, monkeypatch):
    from fuzzy_mujoco.api.catalog import CONFIGS_DIR
    from fuzzy_mujoco.study.spec import read_spec

    monkeypatch.chdir(tmp_path)
    by_file = read_spec(CONFIGS_DIR / "studies" / "gain_sensitivity.yaml")
    assert read_spec("studies/gain_sensitivity") == by_file == read_spec("studies/gain_sensitivity.yaml")
    (tmp_path / "studies").mkdir()  # a folder of that name in the working folder does not shadow it
    assert read_spec("studies/gain_sensitivity") == by_file
