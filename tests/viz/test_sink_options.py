"""A run owns its rerun sink through a small options object (issue 18): :class:`SinkOptions` from the plan."""

from __future__ import annotations

import inspect

from fuzzy_mujoco.config.loader import load_plan
from fuzzy_mujoco.sim.experiment import Experiment
from fuzzy_mujoco.viz.rerun_log import FRAME_RATE, PLANT_RATE, RerunSink, SinkOptions


def test_the_options_come_from_the_plan():
    plan = load_plan(overrides=["sim.timestep=0.0002", "sim.duration=0.01"])
    opts = SinkOptions.of(plan, recording_id="r")
    assert (opts.every, opts.timestep, opts.recording_id) == (5, 0.0002, "r")  # auto: k·dt ≥ 1 ms
    assert SinkOptions.of(load_plan(overrides=["output.rerun_every=3"])).every == 3


def test_a_sink_takes_the_step_of_its_experiment_s_plan(tmp_path):
    plan = load_plan(overrides=["sim.timestep=0.0005", "sim.duration=0.01"])
    exp = Experiment.from_config(plan)
    sink = RerunSink("save", path=tmp_path / "r.rrd", experiment=exp, options=SinkOptions(every=2))
    try:
        assert sink.every == 2
        assert sink.frame_every == round(1.0 / (FRAME_RATE * 0.0005))
        assert sink.plant_every == round(1.0 / (PLANT_RATE * 0.0005))
    finally:
        sink.close()
    assert (tmp_path / "r.rrd").stat().st_size > 0


def test_the_sink_has_at_most_six_parameters():
    assert len(inspect.signature(RerunSink.__init__).parameters) - 1 <= 6  # self aside
