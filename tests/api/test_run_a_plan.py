"""``fm.run`` takes a run's plan as it is: nothing is resolved or built again (issue 18)."""

from __future__ import annotations

import fuzzy_mujoco as fm
from fuzzy_mujoco.config.loader import load_plan


def test_a_loaded_plan_runs_as_it_is(monkeypatch):
    from fuzzy_mujoco.config import loader, plan_builder
    from fuzzy_mujoco.sim import actuators

    plan = load_plan(overrides=["sim.duration=0.02", "actuator.delay=0.002"])
    built: list[str] = []
    real_make, real_resolve = actuators.make_actuator, loader.resolve_plan
    monkeypatch.setattr(actuators, "make_actuator", lambda *a, **k: built.append("actuator") or real_make(*a, **k))
    monkeypatch.setattr(plan_builder, "make_actuator", actuators.make_actuator)  # its own name of it
    monkeypatch.setattr(loader, "resolve_plan", lambda *a, **k: built.append("resolve") or real_resolve(*a, **k))
    r = fm.run(plan)
    assert r.status == "completed" and r.metrics["n_steps"] == 20 and built == []
    assert r.config == plan.cfg


def test_overrides_apply_to_the_plan_s_config():
    plan = load_plan(overrides=["sim.duration=0.02"])
    r = fm.run(plan, overrides={"sim.duration": 0.01})
    assert r.metrics["n_steps"] == 10 and r.config["sim"]["duration"] == 0.01
    assert plan.sim.duration == 0.02  # the plan itself is left as it was
