"""The sweep's per-run shortcuts give what the long way gives: kept values, kept parses, memoised sections."""

from __future__ import annotations

from fuzzy_mujoco.config.loader import resolve_plan
from fuzzy_mujoco.study.driver import load_spec
from fuzzy_mujoco.study.expand import VALUES_KEPT, Plan

SPEC = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.01"],
        "grid": {"reference.amplitude": [[0.5, 0.5], [1.0, 1.0]]},
        "samples": {"n": 3, "seed": 5, "plant.params.me": {"uniform": [1.5, 2.5]},
                    "controller.k0": {"choice": [[0.1, 0.2], [0.3, 0.4]]}}}  # fmt: skip


def test_kept_values_are_the_drawn_values_and_each_caller_gets_its_own_copy():
    plan = Plan(load_spec(SPEC))
    for run in list(range(len(plan))) * 2:
        assert plan.values(run) == plan._values_of(run)
    v = plan.values(1)
    v["reference.amplitude"].append(9.0)
    v["controller.k0"][0] = -1.0
    assert plan.values(1) == plan._values_of(1) != v
    assert len(plan._values) <= VALUES_KEPT


def _studies():
    from pathlib import Path

    from fuzzy_mujoco.io.resources import config_path

    return sorted(Path(config_path("studies/robustness.yaml")).parent.glob("*.yaml"))


def test_raw_config_copies_only_the_way_to_the_swept_keys_and_equals_a_whole_copy():
    import copy

    for path in _studies():
        plan = Plan(load_spec(path))
        bases = copy.deepcopy(plan._bases)
        runs = range(0, len(plan), max(1, len(plan) // 40))
        cow = [plan.raw_config(i) for i in runs]
        for raw in cow:
            resolve_plan(raw)  # the loader copies before it changes anything
        assert plan._bases == bases, path.name  # the base trees untouched
        plan._shared = dict.fromkeys(plan._shared, True)  # the whole copy, as before
        assert [plan.raw_config(i) for i in runs] == cow, path.name


def test_a_base_that_shares_a_part_gets_the_swept_value_in_both_places():
    from fuzzy_mujoco.study.expand import shares_parts

    assert shares_parts({"a": (x := [1]), "b": x}) and not shares_parts({"a": [1], "b": [1]})
    plan = Plan(load_spec({"base": "paper/ex1_controller1", "grid": {"plant.params.me": [2.1]}}))
    tag = repr("paper/ex1_controller1")
    raw = plan._bases[tag][0]
    raw["alias_of_plant"] = raw["plant"]  # what yaml.safe_load gives for an anchor and its alias
    plan._shared[tag] = shares_parts(raw)
    got = plan.raw_config(0)
    assert got["plant"]["params"]["me"] == got["alias_of_plant"]["params"]["me"] == 2.1
    assert got["plant"] is got["alias_of_plant"] and got["plant"] is not raw["plant"]
    assert raw["plant"].get("params", {}).get("me") != 2.1


def test_the_oom_count_is_read_at_most_every_poll_not_every_row(tmp_path, monkeypatch):
    from fuzzy_mujoco.study import pool
    from fuzzy_mujoco.study.driver import run_sweep

    reads = []
    monkeypatch.setattr(pool, "_cgroup_oom_kills", lambda: reads.append(1))  # None: unreadable here
    spec = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.002"],
            "samples": {"n": 40, "seed": 1, "controller.k0": {"uniform": [0.1, 0.2]}}}  # fmt: skip
    out = run_sweep(spec, out=tmp_path / "s", workers=2)
    assert out.counts == {"completed": 40}
    assert len(reads) == 1  # unreadable once: never read again (it was read before every row's wait)
