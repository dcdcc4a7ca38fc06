"""The 3D view draws the trail of the site the plant names (``Plant.END_SITE``), not a fixed name."""

import mujoco

from fuzzy_mujoco.viz.rerun_scene import Scene3D

XML = """<mujoco><worldbody><body name="link"><joint name="j" type="hinge"/>
<geom type="capsule" fromto="0 0 0 1 0 0" size="0.05"/><site name="tip" pos="1 0 0"/></body></worldbody></mujoco>"""


def test_the_trail_follows_the_named_site_or_none():
    model = mujoco.MjModel.from_xml_string(XML)
    tip = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "tip")
    assert Scene3D(model, end_site="tip").site == tip
    assert Scene3D(model).site is None  # no `end_point` in this model
    assert Scene3D(model, end_site=None).site is None


def test_a_sink_asks_the_plant_for_its_site(tmp_path):
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.sim.experiment import Experiment
    from fuzzy_mujoco.viz.rerun_log import RerunSink, SinkOptions

    exp = Experiment.from_config(load_config(overrides=["sim.duration=0.01"]))
    sink = RerunSink(
        "save", path=tmp_path / "r.rrd", experiment=exp, options=SinkOptions(every=1, recording_id="r", timestep=1e-3)
    )
    want = mujoco.mj_name2id(exp.plant.model, mujoco.mjtObj.mjOBJ_SITE, type(exp.plant).END_SITE)
    assert want >= 0 and sink.scene is not None and sink.scene.site == want
    sink.close()
