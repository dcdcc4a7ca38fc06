"""plant.type mjcf: a user's MJCF arm as a plant (fuzzy_mujoco.plants.mjcf), and the joint fuzzy form.

The 6-joint example arm (examples/mjcf_arm) is held to MuJoCo's own equations: its state layout, the
motors added through MjSpec, G(x) = M(q)⁻¹, gravity as the model says; the file rules refuse what a
config may not reach; computed torque on it obeys its closed-form error dynamics.
"""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.config.plan_builder import build_plan
from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError
from fuzzy_mujoco.plants.plant import build_plant, plant_class
from fuzzy_mujoco.sim.engine import run

ARM6 = Path(__file__).resolve().parents[2] / "examples" / "mjcf_arm" / "six_joint_arm.xml"
JOINTS = ["shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"]


def _cfg(*extra, model=ARM6):
    return load_config(overrides=["plant.type=mjcf", f"plant.model={model}", *extra])


def test_the_shape_comes_from_the_model_and_its_joints():
    cfg = _cfg("controller.type=pd")
    cls = plant_class(cfg["plant"])
    assert cls.P == 6 and cls.DEGREES == (2,) * 6 and list(cls.OUTPUT_NAMES) == JOINTS
    assert cfg["plant"]["joints"] == JOINTS and cfg["plant"]["model"] == str(ARM6)  # recorded, absolute
    assert len(cfg["reference"]["amplitude"]) == 6 and len(cfg["plant"]["x0"]) == 12  # per joint
    m = mujoco.MjModel.from_xml_path(str(ARM6))
    assert tuple(
        e for j in range(6) for e in (("qpos", int(m.jnt_qposadr[j])), ("qvel", int(m.jnt_dofadr[j])))
    ) == cls.STATE_LAYOUT
    sub = plant_class({"type": "mjcf", "model": str(ARM6), "joints": ["elbow", "shoulder_pan"]})
    assert sub.P == 2 and sub.STATE_NAMES == ("q_elbow", "qd_elbow", "q_shoulder_pan", "qd_shoulder_pan")
    assert sub.KNOWN_MODEL is None and cls.KNOWN_MODEL == "mj_inverse"  # mj_inverse needs every dof


def test_motors_are_added_and_a_command_is_the_joint_force():
    cfg = _cfg("controller.type=pd", "plant.control_direction=-1", "sim.integrator=Euler")
    plant = build_plant(build_plan(cfg))
    m, d = plant.model, plant.data
    assert m.nu == 6 and [m.actuator(i).name for i in range(6)] == [f"fm_motor_{j}" for j in JOINTS]
    assert np.allclose(m.opt.gravity, [0, 0, -9.81])  # gravity as the model says
    x = np.array([0.3, 0.1, -0.4, 0.2, 0.7, -0.1, 0.2, 0.0, -0.5, 0.3, 0.1, 0.05])
    plant.reset(x)
    u = np.array([1.0, -2.0, 3.0, 0.5, -0.25, 0.1])
    plant.apply(u, np.zeros(6))
    mujoco.mj_forward(m, d)
    M = np.zeros((6, 6))
    mujoco.mj_fullM(m, d, M)
    # M q̈ = -u (direction -1) - bias + passive (joint damping): MuJoCo's unconstrained dynamics
    qacc = np.linalg.solve(M, -u - d.qfrc_bias + d.qfrc_passive)
    np.testing.assert_allclose(d.qacc, qacc, rtol=1e-9, atol=1e-9)
    np.testing.assert_allclose(plant.gain_matrix(x), -np.linalg.inv(M), rtol=1e-9, atol=1e-12)


def test_a_model_motor_is_kept_with_its_gear_and_a_servo_is_refused(tmp_path):
    base = ARM6.read_text()
    geared = tmp_path / "geared.xml"
    geared.write_text(base.replace("</mujoco>", '<actuator><motor joint="elbow" gear="50"/></actuator></mujoco>'))
    plant = build_plant(build_plan(_cfg("controller.type=pd", model=geared)))
    assert plant.model.nu == 6 and plant.model.actuator_gear[0, 0] == 50.0
    plant.apply(np.array([0, 0, 10.0, 0, 0, 0]), np.zeros(6))
    assert plant.data.ctrl[0] == pytest.approx(10.0 / 50.0)  # the force is u whatever the gear
    servo = tmp_path / "servo.xml"
    servo.write_text(base.replace("</mujoco>", '<actuator><position joint="elbow" kp="10"/></actuator></mujoco>'))
    with pytest.raises(ConfigError) as err:
        _cfg("controller.type=pd", model=servo)
    assert err.value.key == "plant.joints" and "elbow" in str(err.value) and "\n" not in str(err.value)


@pytest.mark.parametrize("model, words", [
    ("missing.xml", "not a readable file"),
    ("arm.txt", "expected an .xml file"),
    ("big.xml", "expected at most"),
    ("escape.xml", "points outside the model's folder"),
])
def test_the_model_file_rules(tmp_path, model, words):
    (tmp_path / "arm.txt").write_text("<mujoco/>")
    (tmp_path / "big.xml").write_bytes(b" " * (4 * 1024 * 1024 + 1))
    (tmp_path / "escape.xml").write_text('<mujoco><include file="../../etc/other.xml"/></mujoco>')
    cfg_file = tmp_path / "c.yaml"
    cfg_file.write_text(f"plant: {{type: mjcf, model: {model}}}\ncontroller: {{type: pd}}\n")
    with pytest.raises(ConfigError) as err:
        load_config(cfg_file)  # relative to the config's folder
    assert err.value.key == "plant.model" and words in str(err.value) and "\n" not in str(err.value)


def test_joint_lists_are_checked():
    for joints, words in (("[nope]", "no joint 'nope'"), ("[elbow,elbow]", "listed twice"), ("3", "list of joint")):
        with pytest.raises(ConfigError) as err:
            _cfg("controller.type=pd", f"plant.joints={joints}")
        assert err.value.key == "plant.joints" and words in str(err.value)


def test_the_joint_form_reads_each_joints_own_states_and_scales():
    cfg = _cfg("controller.type=direct", "controller.fuzzy.inputs=joint")
    assert cfg["controller"]["fuzzy"]["inputs"] == [[f"q_{j}", f"qd_{j}"] for j in JOINTS]
    from fuzzy_mujoco.sim.experiment import Experiment

    ctrl = Experiment.from_config(cfg).controller
    assert [b.n_rules for b in ctrl.bases] == [9] * 6  # n_sets^2 per output, not 3^12
    full = load_config(overrides=["controller.fuzzy.inputs=full"])  # the arm: the paper's default inputs
    assert full["controller"]["fuzzy"]["inputs"] == [["q1", "qd1", "q2", "qd2"]] * 2
    with pytest.raises(ConfigError) as err:
        load_config(overrides=["controller.fuzzy.inputs=jiont"])
    assert err.value.key == "controller.fuzzy.inputs"


def test_computed_torque_on_the_mjcf_arm_follows_its_error_dynamics():
    """No disturbance, y_d(0) = x(0): e stays at the discretisation floor (ë + K_d ė + K_p e = 0 from 0)."""
    cfg = _cfg("controller.type=computed_torque", "disturbance.type=none", "sim.duration=0.3",
               "reference.amplitude=0.3", "reference.offset=0.0")
    x0 = np.zeros(12)
    x0[1::2] = 0.3  # ẏ_d(0) = A ω cos 0 = 0.3
    cfg["plant"]["x0"] = x0.tolist()
    res = run(cfg, engine="interpreted")
    assert res.status == "completed"
    assert np.abs(res.series["e"]).max() < 1e-3  # gravity, Coriolis, damping: all cancelled by mj_inverse
    free = run(dict(cfg, controller=dict(cfg["controller"], type="pd", kp=[0.0] * 6, kd=[0.0] * 6)),
               engine="interpreted")
    assert np.abs(free.series["e"]).max() > 1e-2  # u = 0: the arm falls under gravity; the test can fail


def test_mjcf_keys_on_another_plant_name_their_owner():
    with pytest.raises(ConfigError) as err:
        load_config(overrides=["plant.model=arm.xml"])
    assert err.value.key == "plant.model" and "belongs to plant.type mjcf" in str(err.value)
    with pytest.raises(ConfigError) as err:
        load_config(overrides=["plant.type=mjcf"])  # mjcf without a model
    assert err.value.key == "plant.model" and "MJCF file" in str(err.value)


def test_broken_mjcf_is_a_one_line_error(tmp_path, monkeypatch):
    import fuzzy_mujoco.plants.arm as plant_mod

    broken = tmp_path / "two_link_arm.xml"
    broken.write_text("<mujoco><worldbody><body name='link1'></worldbody></mujoco>")
    monkeypatch.setattr(plant_mod, "asset_path", lambda name: broken)
    from fuzzy_mujoco.sim.experiment import Experiment

    with pytest.raises(FuzzyMujocoError) as info:
        Experiment.from_config(load_config())
    assert "\n" not in str(info.value)
