"""MuJoCo stages a plant declares unused are switched off only where that cannot change the physics."""

from __future__ import annotations

from types import SimpleNamespace

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.sim.experiment import Experiment
from fuzzy_mujoco.sim.mj_stages import STAGE_FLAGS, disable_unused, unused_stages

OFF = STAGE_FLAGS["contact"] | STAGE_FLAGS["constraint"]


@pytest.mark.parametrize("plant", ["arm", "academic"])
def test_builtin_plants_run_without_collision_and_constraint_stages(plant):
    exp = Experiment.from_config(load_config(None, [f"plant.type={plant}"]))
    assert exp.plant.model.opt.disableflags & OFF == OFF


@pytest.mark.parametrize("plant", ["arm", "academic"])
def test_switching_the_stages_off_leaves_the_series_bit_identical(plant):
    cfg = load_config(None, [f"plant.type={plant}", "sim.duration=0.3"])
    fast = run(cfg)
    exp = Experiment.from_config(cfg)
    exp.plant.model.opt.disableflags = 0  # MuJoCo's full pipeline
    full = run(cfg, experiment=exp)
    for key in ("x", "u", "e"):
        assert np.array_equal(np.asarray(fast.series[key]), np.asarray(full.series[key])), key


def test_friction_loss_keeps_the_constraint_stage():
    exp = Experiment.from_config(load_config(None, ["plant.params.frictionloss=0.5"]))
    flags = exp.plant.model.opt.disableflags
    assert flags & STAGE_FLAGS["contact"] and not flags & STAGE_FLAGS["constraint"]


def test_an_event_writing_friction_loss_keeps_the_constraint_stage():
    cfg = load_config(None, ["events=[{t: 0.1, set: {plant.params.frictionloss: 0.5}}]"])
    exp = Experiment.from_config(cfg)
    assert not exp.plant.model.opt.disableflags & STAGE_FLAGS["constraint"]


def _plant(xml: str, declared=("contact", "constraint")):
    return SimpleNamespace(model=mujoco.MjModel.from_xml_string(xml), UNUSED_MJ_STAGES=declared)


BOXES = """<mujoco><worldbody><geom type="plane" size="1 1 .1"/>
<body pos="0 0 .5"><freejoint/><geom type="box" size=".1 .1 .1"/></body></worldbody></mujoco>"""
HINGE = """<mujoco><worldbody><body><joint type="hinge" {attr}/>
<geom type="capsule" size=".05 .2" contype="0" conaffinity="0"/></body></worldbody></mujoco>"""


def test_a_declaration_is_ignored_where_the_model_has_work_for_the_stage():
    assert unused_stages(_plant(BOXES)) == ()  # geoms that collide: contacts and their constraint rows
    assert unused_stages(_plant(HINGE.format(attr='range="-1 1" limited="true"'))) == ("contact",)
    assert unused_stages(_plant(HINGE.format(attr=""))) == ("contact", "constraint")
    assert unused_stages(_plant(HINGE.format(attr=""), declared=())) == ()


def test_disable_unused_sets_exactly_the_safe_bits():
    p = _plant(HINGE.format(attr='frictionloss="0.1"'))
    assert disable_unused(p) == ("contact",)
    assert p.model.opt.disableflags == STAGE_FLAGS["contact"]


def _timer_callback() -> int | None:
    from fuzzy_mujoco.sim.mj_stages import _timer_slot

    slot = _timer_slot()
    assert slot is not None  # this MuJoCo exports mjcb_time
    return slot.value


def test_a_run_steps_without_mujocos_profiling_timers_and_restores_them(monkeypatch):
    monkeypatch.delenv("FUZZY_MUJOCO_MJ_TIMERS", raising=False)
    before = _timer_callback()
    assert before  # the mujoco bindings install one: what a run saves is real
    cfg = load_config(None, ["sim.duration=0.05"])
    exp = Experiment.from_config(cfg)
    seen = []

    class Sink:
        def write(self, buf, lo, hi):
            seen.append(_timer_callback())

        def close(self):
            pass

    res = run(cfg, experiment=exp, sinks=(Sink(),))
    assert res.metrics["status"] == "completed"
    step = exp.plant.data.timer[int(mujoco.mjtTimer.mjTIMER_STEP)]
    assert step.number == 50 and step.duration == 0.0  # stepped, never timed
    assert _timer_callback() == before  # put back after the run
    mujoco.mj_step(exp.plant.model, exp.plant.data)
    assert step.duration > 0.0  # MuJoCo times its steps again outside a run
    assert seen and seen == [None] * len(seen)  # cleared while the run goes (a sink sees it between chunks)


def test_timers_off_nests_and_can_be_kept_on(monkeypatch):
    from fuzzy_mujoco.sim.mj_stages import timers_off

    before = _timer_callback()
    with timers_off():
        with timers_off():
            assert _timer_callback() is None
        assert _timer_callback() is None
    assert _timer_callback() == before
    monkeypatch.setenv("FUZZY_MUJOCO_MJ_TIMERS", "1")
    with timers_off():
        assert _timer_callback() == before
