"""fm.make_env: the chain as a Gymnasium environment (the gym extra), driving run_chain itself.

Held to the runs: a residual of zero on any controller gives the run's own u and e rows bit for bit
(the same loop, one controller update per env step); a torque action is the applied u; the environment
passes Gymnasium's checker.
"""

from __future__ import annotations

import numpy as np
import pytest

import fuzzy_mujoco as fm

gym = pytest.importorskip("gymnasium")
from gymnasium.utils.env_checker import check_env  # noqa: E402


def _roll(env, actions):
    obs, _ = env.reset(seed=0)
    us, obs_list = [], [obs]
    for a in actions:
        obs, r, term, trunc, info = env.step(a)
        us.append(info["u"])
        obs_list.append(obs)
        if term or trunc:
            break
    return np.array(us), np.array(obs_list)


@pytest.mark.parametrize("ctrl, period", [("direct", None), ("pd", 0.004)])
def test_a_zero_residual_is_the_run_itself(ctrl, period):
    over = {"sim.duration": 0.2, "controller.type": ctrl}
    if period:
        over["controller.period"] = period
    cfg = fm.load_config(None, over)
    run = fm.run(cfg)
    env = fm.make_env(cfg, action="residual")
    n = round(0.2 / (period or cfg["sim"]["timestep"]))
    us, obs = _roll(env, [np.zeros(2)] * n)
    K = round((period or cfg["sim"]["timestep"]) / cfg["sim"]["timestep"])
    np.testing.assert_array_equal(us, run.series["u"][K - 1 :: K])  # bit for bit: the same loop
    p, nx = 2, 4
    e = obs[:-1, nx + p :]  # the observation's e at the start of each update = the run's recorded e
    np.testing.assert_allclose(e, run.series["e"][::K], rtol=0, atol=1e-15)
    us2, _ = _roll(env, [np.full(2, 0.5)] * n)
    assert np.abs(us2[0] - us[0] - 0.5).max() < 1e-12  # the residual adds to the controller's u


def test_a_torque_action_is_the_applied_u_and_the_checker_passes():
    env = fm.make_env(None, {"sim.duration": 0.05}, action="torque", action_limit=3.0)
    check_env(env, skip_render_check=True)
    us, obs = _roll(env, [np.array([5.0, -1.0])] * 10)
    np.testing.assert_array_equal(us, np.tile([3.0, -1.0], (10, 1)))  # clipped to the action Box
    assert env.observation_space.shape == (8,) and obs[0][:4].tolist() == [0.25, 0.0, 0.25, 0.0]


def test_the_env_runs_on_an_mjcf_arm_and_interpreted(tmp_path):
    from pathlib import Path

    arm6 = Path(__file__).resolve().parents[2] / "examples" / "mjcf_arm" / "arm6_computed_torque.yaml"
    env = fm.make_env(str(arm6), {"sim.duration": 0.01}, action="residual", engine="interpreted")
    assert env.action_space.shape == (6,) and env.observation_space.shape == (24,)
    us, obs = _roll(env, [np.zeros(6)] * 10)
    assert us.shape == (10, 6) and np.abs(obs[-1][18:]).max() < 1e-3  # computed torque tracks
    with pytest.raises(fm.ConfigError):
        fm.make_env(None, action="nope")
