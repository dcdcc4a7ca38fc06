"""ArmPlant.gain_matrix is control_direction · G of arm_F_G, bit for bit (it skips F, issue 19); its
gain_inverse gives the rows of gain_matrices bit for bit, and the sign report by it is the plain one."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.config.plan_builder import build_plan
from fuzzy_mujoco.io import sign_report as S
from fuzzy_mujoco.plants.arm import ArmParams, arm_F_G, rigid_params
from fuzzy_mujoco.plants.plant import build_plant


def _plant(direction, *sets):
    cfg = load_config(overrides=[f"plant.control_direction={direction}", *sets])
    return cfg, build_plant(build_plan(cfg))


@pytest.mark.parametrize("direction", [1, -1])
def test_the_gain_is_arm_F_G_s_exactly(direction):
    cfg, plant = _plant(direction, "plant.params.me=2.3", "plant.params.delta_e_deg=25")
    p = ArmParams(**rigid_params(cfg["plant"]["params"]))
    for x in np.random.default_rng(5).uniform(-4, 4, (200, 4)):
        np.testing.assert_array_equal(plant.gain_matrix(x), direction * arm_F_G(x, p)[1])
    x = [0.1, 0.2, 0.3, 0.4]
    np.testing.assert_array_equal(plant.gain_matrix(x), direction * arm_F_G(np.array(x), p)[1])


@pytest.mark.parametrize("direction", [1, -1])
def test_gain_inverse_gives_gain_matrices_rows_and_the_same_report(direction):
    _, plant = _plant(direction, "plant.params.me=1.7")
    xs = np.random.default_rng(6).uniform(-4, 4, (500, 4))
    M, c, gains = plant.gain_inverse(xs)
    G = plant.gain_matrices(xs)
    assert c == direction
    for rows in ([0], [3, 17, 400], np.arange(0, 500, 7), np.arange(500)):
        np.testing.assert_array_equal(gains(M[rows]), G[rows])
    want = S.report_from_samples(plant.gain_matrix, xs, plant.gain_matrices)
    assert S.report_from_samples(plant.gain_matrix, xs, None, plant.gain_inverse) == want
    assert want == S.gain_sign_report(plant.gain_matrix, xs)
