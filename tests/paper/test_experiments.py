"""Section 5: each of the six experiments converges, and the sign assumptions matter."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.sim.engine import run

SIX = ["ex1_controller1", "ex1_controller2", "ex1_controller3", "ex2_controller1", "ex2_controller2", "ex2_controller3"]
# Tail RMS bounds (rad), over one whole period of y_d (13.72-20 s). Measured (scripts/reproduce_paper.py):
# e1 ≈ 0.035 / 0.056 for the arm's controllers 1 and 2 (k0 = 0.2 is below the ±1 N·m disturbance, so a
# residual error stays), e2 ≈ 0.0094 for Example 2's controllers 1 and 2, ≤ 0.001 for controller 3. The bounds leave ~1.5-10x room
# and fail for a controller that only keeps the error bounded (≈ 0.07-0.19 over the first 5 s).
TAIL_BOUND = {"ex1_controller1": 0.05, "ex1_controller2": 0.06, "ex1_controller3": 0.01,
              "ex2_controller1": 0.02, "ex2_controller2": 0.02, "ex2_controller3": 0.01}


def _cfg(name, *overrides):
    return load_config(config_path(f"paper/{name}.yaml"), list(overrides))


@pytest.fixture(scope="module")
def results():
    return {name: run(_cfg(name)) for name in SIX}


@pytest.mark.parametrize("name", SIX)
def test_each_experiment_converges_with_bounded_signals(results, name):
    res = results[name]
    m, s = res.metrics, res.series
    assert res.status == "completed", res.message
    assert max(m["rms_error_tail"]) < TAIL_BOUND[name]
    # the error shrinks: the tail is clearly better than the first quarter
    t = s["t"]
    early = np.sqrt(np.mean(s["e"][t < 5.0] ** 2, axis=0))
    assert np.all(np.asarray(m["rms_error_tail"]) < 0.8 * early)
    for key in ("x", "u", "theta_norm"):
        assert np.all(np.isfinite(s[key]))
    # bounded: no late growth of the torque or of ‖θ‖
    late, mid = t >= 15, (t >= 5) & (t < 15)
    assert np.all(np.max(np.abs(s["u"][late]), axis=0) <= 2 * np.max(np.abs(s["u"][mid]), axis=0) + 1.0)
    assert np.all(np.max(s["theta_norm"][late], axis=0) <= 1.5 * np.max(s["theta_norm"][mid], axis=0) + 1.0)
    assert m["true_D"] == [1.0, 1.0] and m["D_constant"]


def test_controller3_nussbaum_gain_finds_the_sign(results):
    """Table 1, choice 1: N(ζ) estimates Sign(-d_ii) = -1 on both plants (D = I)."""
    for name in ("ex1_controller3", "ex2_controller3"):
        s = results[name].series
        assert np.all(s["N"][s["t"] > 10] < 0)
        assert np.isfinite(results[name].metrics["zeta_final"])


def test_controllers_1_and_2_on_the_arm_are_alike_but_not_the_same(results):
    """Section 5.3 says "the performances of controllers 1 and 2 are perfectly the same". Measured here they
    are not: over a whole period of y_d, controller 2's tail RMS error of joint 1 is 58% above controller
    1's (0.0558 vs 0.0353 rad; over 15-20 s it read 38%); joint 2 is within 10% (0.0056 vs 0.0061 rad).
    This test records the measured ratios (a regression band around them, see docs/testing.md); it does
    not claim the paper's sentence holds."""
    a = np.asarray(results["ex1_controller1"].metrics["rms_error_tail"])
    b = np.asarray(results["ex1_controller2"].metrics["rms_error_tail"])
    ratio = b / a
    assert 1.5 < ratio[0] < 1.65, ratio  # measured 1.581: 58% apart, not "perfectly the same"
    assert 0.85 < ratio[1] < 1.0, ratio  # measured 0.923


@pytest.mark.parametrize("name", ["ex1_controller1", "ex1_controller2", "ex2_controller1", "ex2_controller2"])
def test_known_direction_controllers_fail_on_a_flipped_plant(name):
    """Controllers 1 and 2 assume the sign of G: on control_direction -1 they must not track."""
    res = run(_cfg(name, "plant.control_direction=-1", "sim.duration=10", "sim.divergence_bound=100"))
    m = res.metrics
    assert res.status == "diverged" or max(m["rms_error_tail"]) > 0.2
    assert m["true_D"] == [-1.0, -1.0]
    assert len(res.series["t"]) == m["n_steps"] > 0


def test_paper_nussbaum_cannot_reverse_but_N1_can():
    """The direction matrix in two rows: on the flipped arm, N3 with choice 1 diverges (cleanly, with its
    rows written), while N1 with the same choice finds the reversed direction."""
    flipped = ["plant.control_direction=-1"]
    n3 = run(_cfg("ex1_controller3", *flipped))
    assert n3.status == "diverged" and len(n3.series["t"]) == n3.metrics["n_steps"] > 0
    n1 = run(_cfg("ex1_controller3", *flipped, "controller.nussbaum.function=N1"))
    assert n1.status == "completed" and max(n1.metrics["rms_error_tail"]) < 0.01
    assert n1.series["N"][-1] > 0  # choice 1 estimates Sign(-d_ii) = +1 when D = -I


def test_five_of_the_six_paper_experiments_track_at_the_default_tolerance():
    """The golden metrics of Figs. 2-7 (tests/golden) against the documented verdict. Over a whole period of
    y_d = sin t (issue 16's tail window, 13.72-20 s), Example 1 with controller 2 reads tail RMS e1 =
    0.0558 rad > 0.05: it does not track (the 15-20 s window, 0.80 of a period, read 0.0448)."""
    from pathlib import Path

    from fuzzy_mujoco.io.metrics import TRACKING_TOLERANCE, tracking_verdict

    files = sorted((Path(__file__).parents[1] / "golden").glob("*.metrics.json"))
    assert len(files) == 6
    for f in files:
        m = json.loads(f.read_text())
        want = f.name != "ex1_controller2.metrics.json"
        assert tracking_verdict(m, TRACKING_TOLERANCE)["tracking"] is want, f.name
        assert m["tracking"] is want
        assert m["tail_window"][1] == 20.0 and abs(m["tail_window"][0] - (20.0 - 2 * math.pi)) < 1e-3, f.name
