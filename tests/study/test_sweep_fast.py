"""The sweep's per-run shortcuts give what the long way gives: kept values, kept parses, memoised sections."""

from __future__ import annotations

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
