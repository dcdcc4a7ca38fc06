"""What the two built-in plants declare, checked against the paper and the rest of the package.

- The batched gain of each plant (used by the sign report over a whole run) against eq. 76's M(q)⁻¹ and
  eq. 79's G(x), written out here from the paper, at random states and both control directions.
- Declarations other modules look up by name: the per-controller step advice (``TIMESTEPS``) is keyed
  by registered controller names, ``UNUSED_MJ_STAGES`` by stages MuJoCo can switch off, and the state
  and output names are those the paper (and the packaged configs) use.
- The academic plant passes its own registration check in a run, whose first step is MuJoCo's
  semi-implicit Euler step of eq. 79.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
import yaml

import fuzzy_mujoco as fm
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.plants.academic import AcademicPlant
from fuzzy_mujoco.plants.arm import ArmParams, ArmPlant, build_arm_model
from fuzzy_mujoco.sim.mj_stages import STAGE_FLAGS, unused_stages

PARAMS = {
    "paper": {},
    "other": {"m1": 1.7, "me": 0.8, "l1": 0.7, "lc1": 0.3, "lce": 0.45, "I1": 0.05, "Ie": 0.09, "delta_e_deg": -20.0},
}


def _eq76_M(q2: float, prm: dict[str, float]) -> np.ndarray:
    """M(q) of eq. 76 with a1..a4 of Section 5.1, written out from the paper."""
    p = {"m1": 1.0, "me": 2.0, "l1": 1.0, "lc1": 0.5, "lce": 0.6, "I1": 0.12, "Ie": 0.25, "delta_e_deg": 30.0, **prm}
    de = math.radians(p["delta_e_deg"])
    a1 = p["I1"] + p["m1"] * p["lc1"] ** 2 + p["Ie"] + p["me"] * p["lce"] ** 2 + p["me"] * p["l1"] ** 2
    a2 = p["Ie"] + p["me"] * p["lce"] ** 2
    a3 = p["me"] * p["l1"] * p["lce"] * math.cos(de)
    a4 = p["me"] * p["l1"] * p["lce"] * math.sin(de)
    c, s = math.cos(q2), math.sin(q2)
    m12 = a2 + a3 * c + a4 * s
    return np.array([[a1 + 2 * a3 * c + 2 * a4 * s, m12], [m12, a2]])


def _eq79_G(x: np.ndarray) -> np.ndarray:
    b = 1.0 + x[2] ** 2
    return np.array([[3.0 + math.cos(x[0]), b], [-1.0, b]])


def _controller_names() -> set[str]:
    """The registered controllers' names, through the public API (``fm.list_controllers`` where it exists)."""
    lister = getattr(fm, "list_controllers", None)
    if lister is not None:
        return {getattr(c, "name", c) for c in lister()}
    return set(fm.controllers())


def _states(seed: int, n: int = 64) -> np.ndarray:
    return np.random.default_rng(seed).uniform(-3.0, 3.0, size=(n, 4))


@pytest.mark.parametrize("direction", [1, -1])
@pytest.mark.parametrize("name", list(PARAMS))
def test_the_arms_batched_gain_is_the_inverse_of_eq76s_mass_matrix(name, direction):
    plant = ArmPlant(PARAMS[name], direction, 1e-3, "Euler")
    xs = _states(1)
    expected = np.array([direction * np.linalg.inv(_eq76_M(x[2], PARAMS[name])) for x in xs])
    np.testing.assert_allclose(plant.gain_matrices(xs), expected, rtol=1e-10, atol=1e-13)
    for x, G in zip(xs[:8], expected[:8]):
        np.testing.assert_allclose(plant.gain_matrix(x), G, rtol=1e-10, atol=1e-13)


@pytest.mark.parametrize("direction", [1, -1])
def test_the_academic_batched_gain_is_eq79s_G(direction):
    plant = AcademicPlant({}, direction, 1e-3, "Euler")
    xs = _states(2)  # x11 ≠ x12 ≠ x21: a gain that read the wrong entry would differ
    expected = np.array([direction * _eq79_G(x) for x in xs])
    np.testing.assert_allclose(plant.gain_matrices(xs), expected, rtol=1e-13, atol=1e-14)
    for x, G in zip(xs[:8], expected[:8]):
        np.testing.assert_allclose(plant.gain_matrix(x), G, rtol=1e-13, atol=1e-14)


@pytest.mark.parametrize("cls", [ArmPlant, AcademicPlant], ids=["arm", "academic"])
def test_step_advice_is_keyed_by_the_built_in_controllers_names(cls):
    names = _controller_names()
    assert set(cls.TIMESTEPS) <= names, set(cls.TIMESTEPS) - names
    # every built-in controller of the paper and every baseline has advice on both paper plants
    assert {"direct", "indirect", "nussbaum", "pd", "smc", "computed_torque"} <= set(cls.TIMESTEPS)
    for rec, held in cls.TIMESTEPS.values():
        assert 0 < rec <= held


@pytest.mark.parametrize("cls", [ArmPlant, AcademicPlant], ids=["arm", "academic"])
def test_the_declared_idle_stages_are_ones_mujoco_switches_off_and_really_idle(cls):
    assert set(cls.UNUSED_MJ_STAGES) <= set(STAGE_FLAGS)
    plant = cls({}, 1, 1e-3, "Euler")
    assert unused_stages(plant) == cls.UNUSED_MJ_STAGES == ("contact", "constraint")


def test_the_paper_examples_name_the_plants_in_titles_and_names():
    assert ArmPlant.EXPERIMENT.startswith("Example 1 ") and AcademicPlant.EXPERIMENT.startswith("Example 2 ")
    # eq. 78: states x11, x12 (= y1, ẏ1), x21, x22 (= y2, ẏ2); the arm's joints q1, q2 (eq. 76)
    assert AcademicPlant.STATE_NAMES == ("x11", "x12", "x21", "x22")
    assert AcademicPlant.OUTPUT_NAMES == ("y1", "y2")
    assert ArmPlant.OUTPUT_NAMES == tuple(ArmPlant.STATE_NAMES[i] for i in (0, 2)) == ("q1", "q2")
    # the fuzzy inputs of the packaged Example 1 configs (Section 5.1: q1, q̇1, q2, q̇2) are the arm's states
    for n in (1, 2, 3):
        raw = yaml.safe_load(config_path(f"paper/ex1_controller{n}.yaml").read_text())
        inputs = (raw.get("controller", {}).get("fuzzy", {}) or {}).get("inputs")
        if inputs:
            assert {name for row in inputs for name in row if not name.startswith("u")} <= set(ArmPlant.STATE_NAMES)


def test_build_arm_model_defaults_to_the_examples_step_and_euler():
    m = build_arm_model(ArmParams())
    assert m.opt.timestep == 1e-3  # Example 1's sim.timestep (configs/paper/ex1_*.yaml)
    assert m.opt.integrator == 0  # mjINT_EULER


def test_an_academic_run_passes_the_plant_check_and_its_first_step_is_euler_of_eq79():
    r = fm.run("paper/ex2_controller1", {"sim.duration": 0.003, "sim.engine": "interpreted"})
    assert r.status == "completed"
    s, h = r.series, r.config["sim"]["timestep"]
    x0, x1 = s["x"][0], s["x"][1]
    F = np.array([x0[2] - 0.3 * math.sin(x0[0] * x0[1]) + x0[1] ** 2, x0[3] ** 2 + x0[0] + x0[1] ** 2])  # eq. 79
    acc = F + _eq79_G(x0) @ s["u"][0] + s["d"][0]
    qd = x0[[1, 3]] + h * acc  # semi-implicit Euler: the velocity first, then the position with it
    np.testing.assert_allclose(x1[[1, 3]], qd, rtol=1e-9, atol=1e-12)
    np.testing.assert_allclose(x1[[0, 2]], x0[[0, 2]] + h * qd, rtol=1e-9, atol=1e-12)
