"""The closed loop: the paper's claims on Example 1 and the runner's contract."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import StopFlag
from fuzzy_mujoco.sim.engine import run as simulate
from fuzzy_mujoco.sim.experiment import Experiment


def test_default_run_tracks_as_in_fig2(default_run):
    """Section 5.1(a): good tracking, every signal bounded (tail = last 25 % of 20 s)."""
    cfg, res = default_run
    m = res.metrics
    assert res.status == "completed" and m["t_end"] == pytest.approx(20.0)
    assert len(res.series["t"]) == 20000
    assert max(m["rms_error_tail"]) < 0.05
    # tracking improves: the tail is better than the whole run
    assert all(tail < full for tail, full in zip(m["rms_error_tail"], m["rms_error"]))
    for key in ("x", "e", "e_dot", "S", "u", "theta_norm"):
        assert np.all(np.isfinite(res.series[key])), key
    assert max(m["max_abs_torque"]) < 200.0
    # ‖θ_i‖ ≤ c1/σ (Lemma 1's bound, c1 = sup‖ψ‖ ≤ 1 for a partition of unity)
    sigma = cfg["controller"]["adaptation"]["sigma"][0]
    assert max(m["theta_norm_max"]) < 1.0 / sigma


def test_without_adaptation_tracking_is_worse(default_run):
    """The fuzzy term does the work: with γ0 = γ1 = 0 the same gains track far worse."""
    _, res = default_run
    cfg = load_config(overrides=["controller.adaptation.gamma0=0", "controller.adaptation.gamma1=0"])
    off = simulate(cfg)
    assert min(off.metrics["rms_error_tail"]) > 3 * max(res.metrics["rms_error_tail"])


def test_same_config_gives_bit_identical_series(default_run):
    cfg, res = default_run
    again = simulate(cfg)
    assert res.series.keys() == again.series.keys()
    for k in res.series:
        assert np.array_equal(res.series[k], again.series[k]), k


def test_series_rows_are_states_at_step_starts():
    cfg = load_config(overrides=["sim.duration=0.05"])
    res = simulate(cfg)
    dt = cfg["sim"]["timestep"]
    np.testing.assert_allclose(res.series["t"], np.arange(50) * dt, atol=1e-12)
    np.testing.assert_array_equal(res.series["x"][0], cfg["plant"]["x0"])
    # e = y_d - y with y_d = sin t
    np.testing.assert_allclose(res.series["e"][:, 0], np.sin(res.series["t"]) - res.series["x"][:, 0])


class _Counting:
    """Wraps a controller and counts calls, to prove one update per physics step."""

    def __init__(self, inner, model):
        self.inner, self.model = inner, model
        self.torques = self.advances = 0

    def torque(self, obs):
        self.torques += 1
        return self.inner.torque(obs)

    def advance(self, dt):
        self.advances += 1
        assert dt == self.model.opt.timestep
        self.inner.advance(dt)

    def diagnostics(self):
        return self.inner.diagnostics()


@pytest.mark.parametrize("integrator", ["Euler", "RK4", "implicitfast"])
def test_one_torque_and_one_update_per_physics_step(integrator):
    cfg = load_config(overrides=[f"sim.integrator={integrator}", "sim.duration=0.2"])
    exp = Experiment.from_config(cfg)
    counting = _Counting(exp.controller, exp.plant.model)
    exp.controller = counting
    assert mujoco.get_mjcb_control() is None  # no callback that RK4 would call 4 times a step
    res = simulate(cfg, experiment=exp)
    assert res.status == "completed"
    assert counting.torques == counting.advances == 200 == len(res.series["t"])


def test_rk4_holds_u_over_the_step_and_matches_euler_closely():
    a = simulate(load_config(overrides=["sim.duration=2"]))
    b = simulate(load_config(overrides=["sim.duration=2", "sim.integrator=RK4"]))
    assert b.status == "completed"
    assert not np.array_equal(a.series["x"], b.series["x"])  # a different integrator really ran
    np.testing.assert_allclose(a.series["e"], b.series["e"], atol=5e-3)


def test_lemma1_theta_bounded_over_a_long_run_with_the_disturbance():
    """Lemma 1: θ_i ∈ L∞ under the persistent square-wave disturbance (80 s = 12 periods)."""
    cfg = load_config(overrides=["sim.duration=80", "sim.timestep=0.002"])
    res = simulate(cfg)
    assert res.status == "completed"
    th = res.series["theta_norm"]
    t = res.series["t"]
    sigma = cfg["controller"]["adaptation"]["sigma"][0]
    assert np.max(th) < 1.0 / sigma
    # no drift: the last 20 s reach no higher than the 20 s before them (+5 %)
    late, before = th[t >= 60].max(axis=0), th[(t >= 40) & (t < 60)].max(axis=0)
    assert np.all(late <= 1.05 * before), (late, before)


def test_divergence_ends_the_run_and_keeps_rows():
    cfg = load_config(overrides=["sim.duration=5", "plant.control_direction=-1", "sim.divergence_bound=50"])
    res = simulate(cfg)
    assert res.status == "diverged"
    assert "left the bound" in res.message and " at t = " in res.message
    n = len(res.series["t"])
    assert 0 < n < 5000
    assert res.metrics["status"] == "diverged" and res.metrics["t_end"] == pytest.approx(n * 1e-3)
    assert all(len(v) == n for v in res.series.values())


def test_stop_flag_interrupts():
    cfg = load_config(overrides=["sim.duration=5"])
    stop = StopFlag()
    calls = []

    def progress(frac):
        calls.append(frac)
        stop("SIGINT")

    res = simulate(cfg, stop=stop, progress=progress, chunk=500)
    assert res.status == "interrupted" and res.message.startswith("SIGINT at t = ")
    assert len(res.series["t"]) == 501


def test_torque_limit_saturates_and_is_reported():
    cfg = load_config(overrides=["sim.duration=3", "sim.torque_limit=[10, 5]"])
    res = simulate(cfg)
    u, cmd = res.series["u"], res.series["u_cmd"]
    assert np.all(np.abs(u[:, 0]) <= 10) and np.all(np.abs(u[:, 1]) <= 5)
    np.testing.assert_array_equal(u, np.clip(cmd, [-10, -5], [10, 5]))
    frac = res.metrics["saturated_fraction"]
    np.testing.assert_allclose(frac, np.mean(np.abs(cmd) > [10, 5], axis=0))
    assert frac[0] > 0  # the paper's start (peak ≈ 68 N·m) does saturate
    free = simulate(load_config(overrides=["sim.duration=3"]))
    assert "saturated_fraction" not in free.metrics and "u_cmd" not in free.series
    from fuzzy_mujoco.errors import ConfigError

    with pytest.raises(ConfigError, match="sim.torque_limit"):
        load_config(overrides=["sim.torque_limit=-1"])


def test_huge_finite_torque_is_divergence_not_a_silent_reset():
    """MuJoCo resets mjData on a huge ctrl; the runner ends the run before (|u| > U_MAX) instead of
    going on from t = 0, and catches MuJoCo's own reset if a torque limit lets a huge q̈ through."""
    cfg = load_config(overrides=["controller.type=pd", "controller.kp=1e13", "sim.duration=1"])
    res = simulate(cfg)
    assert res.status == "diverged" and res.message.startswith("u exceeded 1e+09 at t = ")
    assert np.all(np.diff(res.series["t"]) > 0)
    assert len(res.series["t"]) < 1000
    cfg = load_config(overrides=["controller.type=pd", "controller.kp=1e13", "sim.duration=1",
                                 "sim.torque_limit=1e12"])
    res = simulate(cfg)
    assert res.status == "diverged" and "MuJoCo rejected" in res.message
    assert np.all(np.diff(res.series["t"]) > 0)


def test_compiled_engine_is_bit_identical_run_to_run():
    """Determinism of the default engine (the CLI's): the same config gives the same bits."""
    from fuzzy_mujoco.sim.engine import run

    cfg = load_config(overrides=["controller.type=nussbaum", "sim.timestep=0.0002", "sim.duration=5"])
    a, b = run(cfg), run(cfg)
    assert a.extra.get("engine") == b.extra.get("engine") == "compiled"
    assert a.series.keys() == b.series.keys()
    for k in a.series:
        assert np.array_equal(a.series[k], b.series[k]), k
