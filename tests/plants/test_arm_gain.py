"""ArmPlant.gain_matrix is control_direction · G of arm_F_G, bit for bit (it skips F, issue 19)."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.config.plan_builder import build_plan
from fuzzy_mujoco.plants.arm import ArmParams, arm_F_G, rigid_params
from fuzzy_mujoco.plants.plant import build_plant


@pytest.mark.parametrize("direction", [1, -1])
def test_the_gain_is_arm_F_G_s_exactly(direction):
    cfg = load_config(overrides=["plant.params.me=2.3", "plant.params.delta_e_deg=25", f"plant.control_direction={direction}"])
    plant = build_plant(build_plan(cfg))
    p = ArmParams(**rigid_params(cfg["plant"]["params"]))
    for x in np.random.default_rng(5).uniform(-4, 4, (200, 4)):
        np.testing.assert_array_equal(plant.gain_matrix(x), direction * arm_F_G(x, p)[1])
    np.testing.assert_array_equal(plant.gain_matrix([0.1, 0.2, 0.3, 0.4]), direction * arm_F_G(np.array([0.1, 0.2, 0.3, 0.4]), p)[1])
