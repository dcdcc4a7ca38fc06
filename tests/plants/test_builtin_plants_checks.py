"""The built-in plants' checks, defaults and declarations, against what they promise.

- a step given as a boolean is refused (``True`` is an int in Python, not a step in seconds);
- a non-positive mass names the key and says what every physical parameter must be;
- a model MuJoCo cannot compile is an AssetError of one line that names the asset and keeps MuJoCo's words;
- ``build_arm_model()`` and ``build_arm_spec()`` without arguments are Section 5.1's arm: control direction
  +1, 1 ms, Euler;
- the arm's units are those of its joints, hinges: rad and N·m (the MJCF plants' rule);
- the arm's ``END_SITE`` (the 3D view's trail) is the tip of link 2: l1 from the shoulder to the elbow,
  then link 2's 1 m, at angles q1 and q1 + q2 (the asset's geometry);
- each plant's per-controller "largest step that held" (``TIMESTEPS``) is the timestep study's
  "largest converging dt" (docs/studies/timestep.md, made by scripts/study_tables.py from its sweep);
- the academic plant (eq. 78 is dimensionless) has the units and labels of a plant that declares none.
"""

from __future__ import annotations

import re
from pathlib import Path

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.errors import AssetError, ConfigError
from fuzzy_mujoco.plants import academic, arm
from fuzzy_mujoco.plants.academic import AcademicPlant, build_academic_model
from fuzzy_mujoco.plants.arm import ArmParams, ArmPlant, build_arm_model, build_arm_spec, check_sim
from fuzzy_mujoco.plants.mjcf import _JOINT_KINDS
from fuzzy_mujoco.plants.plant import Plant

STUDY = Path(__file__).resolve().parents[2] / "docs" / "studies" / "timestep.md"


@pytest.mark.parametrize("step", [True, False])
def test_a_boolean_step_is_refused_naming_sim_timestep(step):
    with pytest.raises(ConfigError, match="expected a finite positive step in seconds") as info:
        check_sim(step, "Euler")
    assert info.value.key == "sim.timestep"
    with pytest.raises(ConfigError, match="sim.timestep"):
        build_arm_model(timestep=step)
    with pytest.raises(ConfigError, match="sim.timestep"):
        build_academic_model(timestep=step)


def test_a_massless_link_is_refused_with_the_rule_for_every_physical_parameter():
    with pytest.raises(ConfigError) as info:
        ArmParams(m1=0.0).validate()
    assert str(info.value) == (
        "plant.params.m1: expected a positive number of at least 1e-09, got 0.0; "
        "masses, lengths and inertias must be > 0"
    )


def _uncompilable() -> mujoco.MjSpec:
    spec = mujoco.MjSpec()
    spec.worldbody.add_body(name="b")
    act = spec.add_actuator()
    act.trntype, act.target = mujoco.mjtTrn.mjTRN_JOINT, "nope"
    return spec


@pytest.mark.parametrize(
    "module, name, attr, build",
    [
        (arm, arm.ASSET_NAME, "build_arm_spec", lambda: build_arm_model()),
        (academic, academic.ASSET_NAME, "asset_spec", lambda: build_academic_model()),
    ],
)
def test_a_model_that_does_not_compile_is_one_line_with_mujoco_s_reason(monkeypatch, module, name, attr, build):
    monkeypatch.setattr(module, attr, lambda *a, **k: _uncompilable())
    with pytest.raises(AssetError) as info:
        build()
    msg = str(info.value)
    assert msg.startswith(f"{name}: does not compile: ")
    assert "unknown transmission target 'nope'" in msg and "\n" not in msg


def test_the_arm_model_s_defaults_are_section_5_1_s_arm():
    a, b = build_arm_model(), build_arm_model(ArmParams(), 1, 1e-3, "Euler")
    assert (a.opt.timestep, a.opt.integrator) == (1e-3, int(mujoco.mjtIntegrator.mjINT_EULER))
    for field in ("body_mass", "body_inertia", "body_ipos", "body_pos", "actuator_gear", "site_pos"):
        assert np.array_equal(getattr(a, field), getattr(b, field)), field
    flipped = build_arm_model(ArmParams(), -1)
    assert not np.array_equal(a.actuator_gear, flipped.actuator_gear)  # the direction is in the model
    s, t = build_arm_spec().compile(), build_arm_spec(ArmParams(), 1).compile()  # the spec's own defaults
    for field in ("body_mass", "body_inertia", "body_ipos", "body_pos", "actuator_gear", "site_pos"):
        assert np.array_equal(getattr(s, field), getattr(t, field)), field


def test_the_arm_s_units_are_those_of_its_hinge_joints():
    # the generic MJCF plant's rule (plants/mjcf.py): a hinge is an angle in rad driven in N·m
    m = build_arm_model()
    kinds = [_JOINT_KINDS[int(t)] for t in m.jnt_type]
    out, inp = ArmPlant.units()
    assert out == [k[0] for k in kinds] == ["rad", "rad"]
    assert inp == [k[1] for k in kinds] == ["N·m", "N·m"]


def test_the_arm_s_end_site_is_the_tip_of_link_2():
    plant = ArmPlant({}, 1, 1e-3, "Euler")
    m, d = plant.model, plant.data
    l1 = plant.params.l1
    for q1, q2 in [(0.0, 0.0), (0.4, -1.1), (-2.0, 2.5)]:
        d.qpos[:] = (q1, q2)
        mujoco.mj_forward(m, d)
        tip = (l1 * np.cos(q1) + np.cos(q1 + q2), l1 * np.sin(q1) + np.sin(q1 + q2), 0.0)
        np.testing.assert_allclose(d.site(ArmPlant.END_SITE).xpos, tip, rtol=0, atol=1e-12)


def _study() -> dict[str, float]:
    rows = re.findall(r"^\| (ex[12]_controller[123]) \| ([0-9.e-]+) \|", STUDY.read_text(), re.M)
    return {k: float(v) for k, v in rows}


@pytest.mark.parametrize("plant, ex", [(ArmPlant, "ex1"), (AcademicPlant, "ex2")])
def test_the_largest_step_that_held_is_the_timestep_study_s(plant, ex):
    study = _study()
    assert len(study) == 6
    for i, ctrl in enumerate(("direct", "indirect", "nussbaum"), start=1):
        assert plant.TIMESTEPS[ctrl][1] == study[f"{ex}_controller{i}"], ctrl


def test_the_academic_plant_is_presented_as_a_plant_that_declares_no_units_or_labels():
    # eq. 78 is dimensionless and names its outputs y1, y2 only: the package's unit and labels for none
    assert AcademicPlant.units() == ([Plant.OUTPUT_UNITS] * 2, [Plant.INPUT_UNITS] * 2)
    assert [AcademicPlant.label(i) for i in range(2)] == [Plant.label(i) for i in range(2)] == ["output 1", "output 2"]
