"""Controller 3 over long horizons, and θ(0) of the fuzzy controllers.

- The opt-in robust ζ̇ (``controllers.nussbaum.zeta_rate``) in closed form, compiled == interpreted with
  each modification on, and the two shipped examples beyond their measured divergence times (Example 1:
  t ≈ 69.9 s at 0.2 ms; Example 2: t ≈ 616 s at 0.5 ms; docs/controller3_long_horizon.md).
- ``controller.adaptation.theta0_mode: whole``: θ(0) = θ0 for the whole θ (issue 12).
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers.nussbaum import ZETA_MODIFICATIONS, zeta_rate
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.sim.experiment import Experiment

DZ = ["controller.nussbaum.modification=dead_zone", "controller.nussbaum.dead_zone_width=0.01"]

# ---------------------------------------------------------------- the law in closed form

_CP = namedtuple("_CP", "s_off rate_sign zeta_mod dz_width leak zeta0")
_rate = interpreted(zeta_rate)


def _cp(rate_sign, mod="none", width=0.0, leak=0.0, zeta0=0.0):
    return _CP(1, rate_sign, ZETA_MODIFICATIONS.index(mod), width, leak, zeta0)


def _sig(S):
    return np.array([9.0, *S, 9.0])  # S at offset 1, other signals around it


@pytest.mark.parametrize("rate_sign", [1.0, -1.0])
def test_zeta_rate_closed_forms(rate_sign):
    B = np.array([3.0, -7.0])
    S = np.array([0.004, -0.002])
    # none: eq. 69 exactly, whatever the other parameters hold
    assert _rate(_cp(rate_sign), _sig(S), B, 2.0) == rate_sign * (0.004 * 3.0 + 0.002 * 7.0)
    assert _rate(_cp(rate_sign, "none", 0.5, 0.5, 1.0), _sig(S), B, 2.0) == rate_sign * (0.004 * 3.0 + 0.002 * 7.0)
    # dead zone: every |S_i| ≤ δ gives ζ̇ = 0 exactly (the edge |S| = δ included)
    assert _rate(_cp(rate_sign, "dead_zone", 0.01), _sig(S), B, 1.9) == 0.0
    assert _rate(_cp(rate_sign, "dead_zone", 0.01), _sig([0.01, -0.01]), B, 1.9) == 0.0
    # one output outside: only its S_Δ = S − δ·sign(S) counts
    S = np.array([0.05, -0.002])
    assert _rate(_cp(rate_sign, "dead_zone", 0.01), _sig(S), B, 1.9) == pytest.approx(rate_sign * 0.04 * 3.0,
                                                                                      rel=1e-14)
    assert _rate(_cp(rate_sign, "dead_zone", 0.01), _sig(-S), B, 1.9) == pytest.approx(-rate_sign * 0.04 * 3.0,
                                                                                       rel=1e-14)
    # δ = 0 is the paper's law
    assert _rate(_cp(rate_sign, "dead_zone", 0.0), _sig(S), B, 1.9) == _rate(_cp(rate_sign), _sig(S), B, 1.9)
    # leakage: r·SᵀB − σ_ζ(ζ − ζ0)
    assert _rate(_cp(rate_sign, "leakage", 0.0, 0.1, 0.5), _sig(S), B, 1.9) == \
        pytest.approx(rate_sign * float(np.dot(S, B)) - 0.1 * 1.4, rel=1e-14)


def test_leakage_decays_zeta_toward_zeta0_at_its_rate():
    """With S = 0, ζ̇ = −σ_ζ(ζ − ζ0): explicit Euler gives (1 − σ_ζ dt)^k, i.e. e^{−σ_ζ t} to O(dt)."""
    sigma, zeta0, dt, n = 0.5, 0.25, 1e-3, 4000
    zeta, cp, B = 2.0, _cp(1.0, "leakage", 0.0, sigma, zeta0), np.array([5.0, -3.0])
    for _ in range(n):
        zeta += dt * _rate(cp, _sig([0.0, 0.0]), B, zeta)
    assert zeta - zeta0 == pytest.approx((2.0 - zeta0) * (1.0 - sigma * dt) ** n, rel=1e-12)
    assert zeta - zeta0 == pytest.approx((2.0 - zeta0) * math.exp(-sigma * n * dt), rel=1e-3)


def test_modification_keys_default_to_the_paper_and_are_validated():
    nb = load_config(overrides=["controller.type=nussbaum"])["controller"]["nussbaum"]
    assert (nb["modification"], nb["dead_zone_width"], nb["leakage_rate"]) == ("none", 0.01, 0.0)
    for bad, key in (("controller.nussbaum.modification=deadzone", "controller.nussbaum.modification"),
                     ("controller.nussbaum.dead_zone_width=-0.1", "controller.nussbaum.dead_zone_width"),
                     ("controller.nussbaum.leakage_rate=-1", "controller.nussbaum.leakage_rate")):
        with pytest.raises(ConfigError) as info:
            load_config(overrides=["controller.type=nussbaum", bad])
        assert info.value.key == key


@pytest.mark.parametrize("sets", [
    ["controller.nussbaum.modification=dead_zone", "controller.nussbaum.dead_zone_width=1.5"],
    ["controller.nussbaum.modification=leakage", "controller.nussbaum.leakage_rate=2.0",
     "controller.nussbaum.zeta0=0.5"],
])
def test_compiled_equals_interpreted_and_the_recorded_rate_is_the_law(sets):
    cfg = load_config(config_path("paper/ex1_controller3.yaml"), ["sim.duration=0.2", *sets])
    a, b = run(cfg, engine="compiled"), run(cfg, engine="interpreted")
    assert a.status == b.status == "completed"
    for key in ("zeta", "zeta_dot", "u", "x"):
        assert np.array_equal(a.series[key], b.series[key]), key
    s, dt = a.series, cfg["sim"]["timestep"]
    np.testing.assert_array_equal(s["zeta"][1:], s["zeta"][:-1] + dt * s["zeta_dot"][:-1])
    B = s["u"] / (-s["N"][:, None])  # choice 1: u = N·(−B)
    if "dead_zone" in sets[0]:  # ζ̇ = Σ S_Δ B, with steps inside the band (ζ̇ = 0) and outside
        S_dz = s["S"] - 1.5 * np.clip(s["S"] / 1.5, -1.0, 1.0)
        np.testing.assert_allclose(s["zeta_dot"], np.sum(S_dz * B, axis=1), rtol=1e-9, atol=1e-12)
        assert np.any(s["zeta_dot"] == 0.0) and np.any(s["zeta_dot"] != 0.0)
    else:
        np.testing.assert_allclose(s["zeta_dot"], np.sum(s["S"] * B, axis=1) - 2.0 * (s["zeta"] - 0.5),
                                   rtol=1e-9, atol=1e-12)


# ---------------------------------------------------------------- beyond the divergence time


@pytest.mark.parametrize("example, duration, t_div", [("ex1", 120.0, 69.9), ("ex2", 650.0, 616.0)])
def test_paper_law_drifts_and_diverges_dead_zone_holds(example, duration, t_div):
    """Paper law: ζ creeps up until the sampled loop breaks near t_div. Dead zone δ = 0.01: completes,
    ζ frozen in the tail, tail RMS e ≤ 0.005 rad on both outputs (measured ~7e-4 / ~2e-4)."""
    paper = run(load_config(config_path(f"paper/{example}_controller3.yaml"), [f"sim.duration={duration}"]))
    assert paper.status == "diverged"
    assert abs(paper.metrics["t_end"] - t_div) < 0.02 * t_div, paper.metrics["t_end"]
    z = paper.series["zeta"]
    assert z[-1] > z[len(z) // 10] + 0.5  # it crept before it broke
    del paper

    res = run(load_config(config_path(f"robust/{example}_controller3_long.yaml"), [f"sim.duration={duration}"]))
    assert res.status == "completed", res.message
    m, s = res.metrics, res.series
    assert max(m["rms_error_tail"]) <= 0.005
    tail = s["t"] >= 0.75 * duration
    assert np.ptp(s["zeta"][tail]) < 1e-3  # bounded and (nearly) still: no creep
    assert np.max(np.abs(s["zeta"])) < 3.0 and np.max(np.abs(s["N"])) < 100.0
    assert s["N"][-1] < 0.0  # still the right direction (choice 1 on D = I: N estimates -1)


# ---------------------------------------------------------------- θ(0) (issue 12)


@pytest.mark.parametrize("mode", ["integral", "whole"])
def test_theta0_mode_sets_theta_at_the_first_update(mode):
    """Controller 1 on Example 1 (S(0) = −0.5 ≠ 0), θ0 = 0.3: ``whole`` gives θ(0) = θ0 on every rule, so
    ‖θ_i(0)‖ = θ0·√n_rules and u_i(0) = θ0·Σψ_i + k1 S_i + k0 Sign(S_i); ``integral`` gives
    θ(0) = (θ0 + γ1 S ψ)/c (Remark 3 with I(0) = θ0)."""
    th0 = 0.3
    cfg = load_config(config_path("paper/ex1_controller1.yaml"),
                      ["sim.duration=0.01", f"controller.adaptation.theta0={th0}",
                       f"controller.adaptation.theta0_mode={mode}"])
    exp = Experiment.from_config(cfg)
    ctrl, c = exp.controller, cfg["controller"]
    res = run(cfg, experiment=exp)
    assert res.status == "completed"
    s = res.series
    S0 = s["S"][0]
    assert np.all(S0 != 0.0)
    for i, basis in enumerate(ctrl.bases):
        psi = basis.psi(np.array([s[src][0, j] for src, j in ctrl.sources[i]]))
        _, g1, sg = ctrl.gains[i]
        theta = np.full(basis.n_rules, th0) if mode == "whole" else (th0 + g1 * S0[i] * psi) / (1 + g1 * sg * abs(S0[i]))
        assert s["theta_norm"][0, i] == pytest.approx(np.linalg.norm(theta), rel=1e-12)
        u = float(theta @ psi) + c["k1"][i] * S0[i] + c["k0"][i] * np.sign(S0[i])
        assert s["u"][0, i] == pytest.approx(u, rel=1e-12)
        if mode == "whole":
            assert s["theta_norm"][0, i] == pytest.approx(th0 * math.sqrt(basis.n_rules), rel=1e-12)
            assert s["u"][0, i] == pytest.approx(th0 * psi.sum() + c["k1"][i] * S0[i] + c["k0"][i] * np.sign(S0[i]),
                                                 rel=1e-12)


def test_theta0_mode_whole_is_the_same_on_both_engines_and_only_touches_the_start():
    sets = ["sim.duration=0.05", "controller.adaptation.theta0=0.2", "controller.adaptation.theta0_mode=whole"]
    cfg = load_config(config_path("paper/ex1_controller3.yaml"), sets)
    a, b = run(cfg, engine="compiled"), run(cfg, engine="interpreted")
    for key in ("u", "theta_norm", "zeta", "x"):
        assert np.array_equal(a.series[key], b.series[key]), key
    integral = run(load_config(config_path("paper/ex1_controller3.yaml"), sets[:2]))
    assert not np.array_equal(a.series["u"][0], integral.series["u"][0])
    # Example 2 starts with S(0) = 0: both modes are the same run
    ex2 = [run(load_config(config_path("paper/ex2_controller1.yaml"),
                           ["sim.duration=0.05", "controller.adaptation.theta0=0.2",
                            f"controller.adaptation.theta0_mode={m}"])) for m in ("integral", "whole")]
    assert np.array_equal(ex2[0].series["u"], ex2[1].series["u"])
