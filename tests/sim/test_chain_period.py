"""The loop's controller period, the time it hands a controller, and the sensed-error columns (sim/chain.py).

A plugin controller with a clock: its torque records the time t the loop passed it and how many advances
it has seen, and its advance counts the calls and sums the lengths it is given. From the recorded series
and the final state, by hand:

- with ``controller.period`` = K steps, the torque runs at steps 0, K, 2K, ... only (the t it saw is held
  over the period and is the time of the update's first step), and the state advances once after the last
  step of each whole update, by K·dt: a run of n steps (n not a multiple of K) ends with n // K advances,
  the unfinished last update does not advance;
- K = 2 is tested on its own: the loop's short cut for K = 1 (``every == 1 or ...``) must not catch it;
- with a sensor effect, ``e_sensed`` is output i's sensed error in its own column after the controller's
  diagnostics, and the diagnostics are left as the controller wrote them.

Runs of a few hundred steps, interpreted (the compiled loop runs the same source; tests/sim/test_wiring.py
compares the two with every stage on).
"""

from __future__ import annotations

from collections import namedtuple
from typing import ClassVar

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import Controller, ControllerStages
from fuzzy_mujoco.controllers.fuzzy_terms import Vec
from fuzzy_mujoco.jit import stage
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.sim.experiment import Experiment

H = 1e-3  # s, the arm's default step for a plugin that recommends it
Clock = namedtuple("Clock", "n total")


@stage
def _clock_torque(cp, cs, t, sig, u, diag):
    for i in range(u.shape[0]):
        u[i] = 0.0
    diag[0] = t
    diag[1] = cs.n[0]


@stage
def _clock_advance(cp, cs, sig, dt):
    cs.n[0] += 1
    cs.total[0] += dt


class _ClockController(Controller):
    """u = 0; the diagnostics are the t it was given and the advances so far; the state counts advances."""

    name = "chain_period_clock"
    DEFAULTS: ClassVar[dict] = {"lambda": Vec(2.0)}
    CONSTRAINTS: ClassVar[dict] = {}
    RECOMMENDED_TIMESTEP: ClassVar[dict] = {"arm": H, "academic": H}

    def build(self):
        self.state = Clock(np.zeros(1), np.zeros(1))
        return ControllerStages(_clock_torque, _clock_advance, Clock(0, 0), self.state, (("clock", (2,)),))


@pytest.fixture
def clock(monkeypatch):
    from fuzzy_mujoco.controllers import controller

    monkeypatch.setitem(controller._REGISTRY, _ClockController.name, _ClockController)
    return _ClockController


def _run(n: int, *overrides: str):
    cfg = load_config(
        overrides=[f"controller.type={_ClockController.name}", f"sim.timestep={H}", f"sim.duration={n * H}", *overrides]
    )
    exp = Experiment.from_config(cfg)
    res = run(cfg, engine="interpreted", experiment=exp)
    assert res.status == "completed", res.message
    assert len(res.series["t"]) == n
    return res.series, exp.controller.state


@pytest.mark.parametrize("K", [2, 3])
def test_a_period_of_K_steps_updates_at_every_Kth_step_and_advances_once_per_whole_update(clock, K):
    n = 301  # not a multiple of 2 or 3: the last update is cut short
    s, st = _run(n, f"controller.period={K * H}")
    t, seen, count = s["t"], s["clock"][:, 0], s["clock"][:, 1]
    k = np.arange(n)
    first = k - k % K  # the step of the update each row belongs to
    np.testing.assert_array_equal(seen, t[first])  # t of the update's first step, held over the period
    assert np.all(seen[K::K] > seen[:-K:K])  # and it moves at each update
    np.testing.assert_array_equal(count, first // K)  # update j has seen j advances
    assert st.n[0] == n // K  # the unfinished last update (n % K steps) has not advanced
    assert st.total[0] == pytest.approx((n // K) * K * H, rel=1e-12)


def test_without_a_period_the_controller_gets_each_step_s_time_and_advances_each_step(clock):
    n = 50
    s, st = _run(n)
    np.testing.assert_array_equal(s["clock"][:, 0], s["t"])
    assert np.all(np.diff(s["t"]) > 0)
    np.testing.assert_array_equal(s["clock"][:, 1], np.arange(n))
    assert st.n[0] == n and st.total[0] == pytest.approx(n * H, rel=1e-12)


RES = (0.01, 0.02)  # rad per count: round(y/r)·r differs from y for both joints


@pytest.mark.parametrize("period", [None, 2])
def test_each_output_s_sensed_error_is_its_own_column_after_the_diagnostics(clock, period):
    n = 120
    extra = [f"controller.period={period * H}"] if period else []
    s, st = _run(n, f"sensor.quantization=[{RES[0]}, {RES[1]}]", *extra)
    K = period or 1
    k = np.arange(n)
    first = k - k % K
    y, yd, res = s["y"], s["yd"], np.asarray(RES)
    e_sensed = yd[first] - res * np.floor(y[first] / res + 0.5)  # sampled at each update's first step
    assert s["e_sensed"].shape == (n, 2)
    np.testing.assert_array_equal(s["e_sensed"], e_sensed)
    assert np.any(s["e_sensed"][:, 1] != s["e_sensed"][:, 0])  # two distinct columns
    # the controller's own diagnostics are untouched by the sensed error
    np.testing.assert_array_equal(s["clock"][:, 0], s["t"][first])
    np.testing.assert_array_equal(s["clock"][:, 1], first // K)
