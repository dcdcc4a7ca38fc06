"""The arm is built with the integrator the config names (``sim.integrator``), not MuJoCo's default."""

from __future__ import annotations

import mujoco
import pytest

from fuzzy_mujoco.plants.arm import ArmPlant


@pytest.mark.parametrize(
    "name, code",
    [
        ("Euler", mujoco.mjtIntegrator.mjINT_EULER),
        ("RK4", mujoco.mjtIntegrator.mjINT_RK4),
        ("implicitfast", mujoco.mjtIntegrator.mjINT_IMPLICITFAST),
    ],
)
def test_the_arm_model_uses_the_named_integrator_and_step(name, code):
    plant = ArmPlant({}, 1, 5e-4, name)
    assert (plant.model.opt.integrator, plant.model.opt.timestep) == (int(code), 5e-4)
