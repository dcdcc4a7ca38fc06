"""Controllers 2 (eq. 63) and 3 (eq. 67-69, Table 1), and the sign report of the true G (Lemma 2)."""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import dump_config, load_config
from fuzzy_mujoco.config.plan_builder import build_plan
from fuzzy_mujoco.controllers import get_controller_class
from fuzzy_mujoco.controllers.fuzzy_terms import build_basis
from fuzzy_mujoco.controllers.indirect import default_zbar, sequential_synthesis
from fuzzy_mujoco.controllers.nussbaum import TABLE_1
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.io.sign_report import gain_sign_report, sample_rows
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.nussbaum_functions import N3
from fuzzy_mujoco.plants.plant import build_plant
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.sim.engine import run as simulate
from fuzzy_mujoco.sim.experiment import Experiment, plant_info

X_TEST = np.array([0.3, -0.4, 0.1, 0.7])


def _controller(overrides):
    cfg = load_config(overrides=overrides)
    exp = Experiment.from_config(cfg)
    return cfg, exp


def _randomise_integrals(ctrl, seed=0):
    """Non-zero I_i so that θ_iᵀψ_i is not trivially 0 (θ(0) = 0 in the paper)."""
    rng = np.random.default_rng(seed)
    ctrl.integrals = [rng.uniform(-3.0, 3.0, I.shape) for I in ctrl.integrals]


def _hand_eq63(cfg_c, obs, factor):
    """Eq. 63 / 67 by hand for p = 2: u_2 from z̄_2 = x, then u_1 from z̄_1 = [x, u_2].

    Returns (u, B) with u_i = factor_i·B_i; θ_i from Remark 3's closed form.
    """
    fz, a = cfg_c["fuzzy"], cfg_c["adaptation"]
    u, B = np.zeros(2), np.zeros(2)
    for i in (1, 0):
        z = np.concatenate([obs.x, u[1:]]) if i == 0 else obs.x.copy()
        psi = build_basis(fz["inputs"][i], fz["universes"]).psi(z)
        S = obs.S[i]
        theta = (cfg_c["_I"][i] + a["gamma1"][i] * S * psi) / (1.0 + a["gamma1"][i] * a["sigma"][i] * abs(S))
        B[i] = theta @ psi + cfg_c["k1"][i] * S + cfg_c["k0"][i] * np.sign(S)
        u[i] = factor[i] * B[i]
    return u, B


def _observation(exp, t=0.7, x=X_TEST):
    return exp.tracker.observe(t, x.copy())


# ---------------------------------------------------------------- controller 2 (eq. 63)


def test_default_inputs_are_section_5_1b():
    cfg = load_config(overrides=["controller.type=indirect"])
    c = cfg["controller"]
    assert c["fuzzy"]["inputs"] == [["q1", "qd1", "q2", "qd2", "u2"], ["q1", "qd1", "q2", "qd2"]]
    assert c["fuzzy"]["universes"]["u2"]["lo"] == -25.0 and c["fuzzy"]["universes"]["u2"]["hi"] == 25.0
    assert c["D"] == [1.0, 1.0]
    assert c["adaptation"]["gamma0"] == [500.0, 500.0] and c["adaptation"]["sigma"] == [0.005, 0.005]
    assert c["k1"] == [0.2, 0.2] and c["k0"] == [0.2, 0.2] and c["lambda"] == [2.0, 2.0]


def test_zbar_modes_for_p_3():
    class Info:
        p, degrees, state_names = 3, (2, 1, 2), ("a", "b", "c", "d", "e")

    assert default_zbar(Info, "paper") == [list("abcde") + ["u2", "u3"], list("abcde") + ["u3"], list("abcde")]
    assert default_zbar(Info, "x") == [list("abcde")] * 3
    assert default_zbar(Info, "x_E") == [list("abcde") + ["e1", "ed1", "e2", "e3", "ed3"]] * 3


def test_sequential_synthesis_order_for_p_4():
    """Eq. 61's order, by the chain's own helper run interpreted with a spying bracket."""


    seen, skipped = [], []
    P = namedtuple("P", "u_off")
    sig = np.full(4 + 4, np.nan)  # u slots at 4..7

    def term(i, cp, cs, sig):
        seen.append((i, sig[cp.u_off:].copy()))
        return float(i + 1)

    u, B = np.zeros(4), np.zeros(4)
    interpreted(sequential_synthesis)(term, lambda i, cp, cs: skipped.append(i), P(4), None, sig, u, B,
                                      np.array([2.0, -1.0, 3.0, 0.5]))
    assert [i for i, _ in seen] == [3, 2, 1, 0] and skipped == []
    for i, ui in seen:  # u_1..u_i not yet written (nan), u_{i+1}..u_p final
        assert np.all(np.isnan(ui[: i + 1]))
        np.testing.assert_array_equal(ui[i + 1:], u[i + 1:])
    np.testing.assert_array_equal(B, [1.0, 2.0, 3.0, 4.0])
    np.testing.assert_array_equal(u, [2.0, -2.0, 9.0, 2.0])
    np.testing.assert_array_equal(sig[4:], u)
    # a non-finite u_j stops the synthesis below j: those brackets are skipped, never evaluated
    seen.clear()
    interpreted(sequential_synthesis)(term, lambda i, cp, cs: skipped.append(i), P(4), None, sig, u, B,
                                      np.array([2.0, -1.0, np.inf, 0.5]))
    assert [i for i, _ in seen] == [3, 2] and skipped == [1, 0] and np.all(np.isnan(u[:2]))


@pytest.mark.parametrize("D", [[1, 1], [1, -1], [-1, -1]])
def test_controller2_torque_is_eq63_by_hand(D):
    cfg, exp = _controller(["controller.type=indirect", f"controller.D={D}"])
    ctrl = exp.controller
    _randomise_integrals(ctrl)
    obs = _observation(exp)
    u = ctrl.torque(obs)
    hand_cfg = dict(cfg["controller"], _I=ctrl.integrals)
    # the hand version feeds z̄_2 = x and z̄_1 = [x, final u_2] (eq. 61); the order is tested above
    u_hand, _ = _hand_eq63(hand_cfg, obs, np.asarray(D, float))
    np.testing.assert_allclose(u, u_hand, rtol=1e-13, atol=1e-13)
    assert [len(z) for z in cfg["controller"]["fuzzy"]["inputs"]] == [5, 4]
    # read-only: the same observation gives the same u
    np.testing.assert_array_equal(ctrl.torque(obs), u)


def test_controller2_psi1_depends_on_u2():
    _, exp = _controller(["controller.type=indirect"])
    ctrl = exp.controller
    t = 0.7  # near the reference, so that S is small and u_2 stays inside its universe [-25, 25]
    obs = _observation(exp, t, np.array([math.sin(t) - 0.02, math.cos(t) + 0.01, math.sin(t) + 0.03, math.cos(t)]))
    _randomise_integrals(ctrl)
    ctrl.integrals[1] = np.zeros_like(ctrl.integrals[1])
    u_a = ctrl.torque(obs)
    ctrl.integrals[1] = ctrl.integrals[1] + 5.0  # θ_2ᵀψ_2 moves by 5/(1 + γ1σ|S_2|) (Σψ = 1)
    u_b = ctrl.torque(obs)
    assert u_a[1] != u_b[1] and abs(u_a[1]) < 25.0 and abs(u_b[1]) < 25.0  # inside u2's universe
    # θ_1 and S are unchanged, so u_1 moves only because ψ_1 saw the new u_2
    psi = lambda v: ctrl.bases[0].psi(np.concatenate([obs.x, [v]]))  # noqa: E731
    assert not np.allclose(psi(u_a[1]), psi(u_b[1]))
    assert u_a[0] != u_b[0]


def test_controller2_with_zbar_x_is_controller1_exactly():
    """Section 5.3: with the same inputs (z̄_i = x) and gains, controllers 1 and 2 (D = I) coincide."""
    base = ["sim.duration=2.0"]
    r1 = simulate(load_config(overrides=base))
    r2 = simulate(load_config(overrides=base + ["controller.type=indirect", "controller.zbar=x"]))
    assert r1.status == r2.status == "completed"
    assert r1.series.keys() == r2.series.keys()
    for k in r1.series:
        assert np.array_equal(r1.series[k], r2.series[k]), k
    # while the paper's z̄_1 (with u_2) is a different controller
    r3 = simulate(load_config(overrides=base + ["controller.type=indirect"]))
    assert not np.array_equal(r1.series["u"], r3.series["u"])


@pytest.fixture(scope="module")
def academic_c2_run():
    cfg = load_config(overrides=["controller.type=indirect", "plant.type=academic", "sim.duration=3.0"])
    return cfg, simulate(cfg)


def test_controller2_on_the_academic_plant_stays_bounded(academic_c2_run):
    """Example 2 (Fig. 6) with the Example 1 gains, 3 s: measured max|x| ≈ 1.03, max|u| ≈ 3.1,
    tail RMS e ≈ (0.003, 0.013)."""
    cfg, res = academic_c2_run
    assert cfg["plant"]["x0"] == [0.5, 0.0, 0.5, 0.0]
    assert res.status == "completed", res.message
    for key in ("x", "u", "theta_norm"):
        assert np.all(np.isfinite(res.series[key])), key
    assert np.max(np.abs(res.series["x"])) < 2.0
    assert max(res.metrics["max_abs_torque"]) < 10.0
    assert max(res.metrics["rms_error_tail"]) < 0.05


# ---------------------------------------------------------------- controller 3 (eq. 67-69)


def test_controller3_defaults_are_section_5_1c():
    c = load_config(overrides=["controller.type=nussbaum"])["controller"]
    assert c["adaptation"]["gamma0"] == [200.0, 200.0] and c["adaptation"]["gamma1"] == [200.0, 200.0]
    assert c["adaptation"]["sigma"] == [0.1, 0.1] and c["lambda"] == [2.0, 2.0]
    assert c["k1"] == [0.1, 0.1] and c["k0"] == [0.1, 0.1]
    assert c["nussbaum"] == {"choice": 1, "function": "N3", "zeta0": 0.0,
                             "modification": "none", "dead_zone_width": 0.01, "leakage_rate": 0.0}
    assert c["fuzzy"]["inputs"] == [["q1", "qd1", "q2", "qd2", "u2"], ["q1", "qd1", "q2", "qd2"]]


@pytest.mark.parametrize("zeta0", [0.0, 1.5])
@pytest.mark.parametrize("choice", [1, 2, 3, 4])
def test_table1_signs_by_hand(choice, zeta0):
    cfg, exp = _controller(["controller.type=nussbaum", f"controller.nussbaum.choice={choice}",
                            f"controller.nussbaum.zeta0={zeta0}"])
    ctrl = exp.controller
    _randomise_integrals(ctrl, seed=choice)
    obs = _observation(exp)
    N = N3(zeta0)  # 1 at ζ = 0, cos(3π/4)e^2.25 ≈ -6.7 at ζ = 1.5
    u_sign, rate_sign = {1: (-1, 1), 2: (-1, -1), 3: (1, 1), 4: (1, -1)}[choice]
    assert TABLE_1[choice] == (u_sign, rate_sign)
    u = ctrl.torque(obs)
    d = ctrl.diagnostics()
    u_hand, B = _hand_eq63(dict(cfg["controller"], _I=ctrl.integrals), obs, [u_sign * N] * 2)
    np.testing.assert_allclose(u, u_hand, rtol=1e-12, atol=1e-12)
    assert np.all(B != 0.0)
    np.testing.assert_array_equal(np.sign(u), np.sign(u_sign * N * B))  # sign of u relative to B
    assert d["zeta_dot"] == pytest.approx(rate_sign * float(obs.S @ B), rel=1e-12)  # ζ̇ relative to SᵀB
    assert d["zeta"] == zeta0 and d["N"] == N
    # torque is read-only: ζ only moves in advance
    np.testing.assert_array_equal(ctrl.torque(obs), u)
    assert ctrl.zeta == zeta0
    ctrl.advance(1e-3)
    assert ctrl.zeta == zeta0 + 1e-3 * d["zeta_dot"]


@pytest.mark.parametrize("choice", [1, 2])
def test_zeta_advances_exactly_once_per_step(choice):
    cfg = load_config(overrides=["controller.type=nussbaum", "sim.duration=0.5",
                                 f"controller.nussbaum.choice={choice}"])
    exp = Experiment.from_config(cfg)
    res = simulate(cfg, experiment=exp)
    assert res.status == "completed"
    s, dt = res.series, cfg["sim"]["timestep"]
    n = len(s["t"])
    assert n == round(0.5 / dt) and s["zeta"][0] == 0.0
    # ζ_{k+1} = ζ_k + dt·ζ̇_k exactly, and the final state took exactly n Euler steps
    np.testing.assert_array_equal(s["zeta"][1:], s["zeta"][:-1] + dt * s["zeta_dot"][:-1])
    assert exp.controller.zeta == s["zeta"][-1] + dt * s["zeta_dot"][-1]
    # ζ̇_k recomputed from the record: ±S_kᵀB_k with B_k = u_k / (∓N(ζ_k))
    u_sign, rate_sign = TABLE_1[choice]
    B = s["u"] / (u_sign * s["N"][:, None])
    np.testing.assert_allclose(s["zeta_dot"], rate_sign * np.sum(s["S"] * B, axis=1), rtol=1e-9, atol=1e-12)
    np.testing.assert_array_equal(s["N"], [N3(z) for z in s["zeta"]])


def test_n3_overflow_ends_the_run_as_diverged_naming_u():
    cfg = load_config(overrides=["controller.type=nussbaum", "controller.nussbaum.zeta0=27", "sim.duration=0.1"])
    # torque itself returns a non-finite u and does not raise
    exp = Experiment.from_config(cfg)
    u = exp.controller.torque(_observation(exp, t=0.0, x=np.asarray(cfg["plant"]["x0"])))
    assert not np.all(np.isfinite(u))
    assert math.isinf(exp.controller.diagnostics()["N"])
    res = simulate(cfg)
    assert res.status == "diverged" and res.metrics["status"] == "diverged"
    assert res.message.startswith("u became non-finite"), res.message
    # ζ0 = 27 > ZETA_MAX_N3 ≈ 26.64: N3(ζ0) is already ±inf at t = 0, so the run ends before its first step
    # and records nothing (the record holds the completed steps only)
    assert res.message == "u became non-finite at t = 0 s", res.message
    assert len(res.series["t"]) == res.metrics["n_steps"] == 0


def test_controller3_converges_on_example1():
    """Fig. 4: controller 3 on the arm with the Section 5.1(c) defaults, 10 s at dt = 2e-4.

    Measured: tail RMS e ≈ (1.3e-3, 8.4e-4), max|N(ζ)| ≈ 34, ζ settles near 1.88 (N < 0: N(ζ) estimates
    Sign(-d_ii) = -1 for the arm's D = I, as Table 1 says for choice 1). The bounds leave ≥ 7× margin.
    At the project default dt = 1e-3 this run diverges (t ≈ 2.3 s): N(ζ)·γ1 makes the loop gain so high
    that the explicit sampling oscillates; 3e-4 still reaches 10 s, 2e-4 also holds over 20 s.
    """
    cfg = load_config(overrides=["controller.type=nussbaum", "sim.timestep=2e-4", "sim.duration=10"])
    res = simulate(cfg)
    assert res.status == "completed", res.message
    m = res.metrics
    assert max(m["rms_error_tail"]) < 0.01
    assert all(tail < full for tail, full in zip(m["rms_error_tail"], m["rms_error"]))
    assert np.all(np.isfinite(res.series["N"])) and m["nussbaum_max_abs"] < 100.0
    assert res.series["N"][-1] < 0.0
    assert 1.0 < m["zeta_final"] < 3.0  # cos(πζ/2) < 0 there
    assert max(m["max_abs_torque"]) < 100.0


def test_controller3_with_N1_finds_the_reversed_direction():
    """The unknown-direction claim (Theorem 4) on the arm with control_direction -1 (D = -I), N1 = ζ² cos ζ.

    Measured (5 s, dt = 2e-4): tail RMS e ≈ (5.7e-4, 4.1e-4), ζ settles near 6.25 with N ≈ +39
    (choice 1: N estimates Sign(-d_ii) = +1). With the paper's N3 the same run diverges at t ≈ 0.44 s
    (ζ̇ = SᵀB > 0 carries ζ through the wrong-sign lobe 1 < ζ < 3, where |N3| reaches ~790, before any
    positive lobe is reached), even at dt = 1e-5.
    """
    cfg = load_config(overrides=["controller.type=nussbaum", "controller.nussbaum.function=N1",
                                 "plant.control_direction=-1", "sim.timestep=2e-4", "sim.duration=5"])
    res = simulate(cfg)
    assert res.status == "completed", res.message
    assert max(res.metrics["rms_error_tail"]) < 0.005
    assert res.series["N"][-1] > 0.0 and res.metrics["nussbaum_max_abs"] < 100.0


# ---------------------------------------------------------------- config errors


@pytest.mark.parametrize(
    "overrides, key",
    [
        (["controller.type=indirect", "controller.D=[1, 0]"], "controller.D"),
        (["controller.type=indirect", "controller.D=0"], "controller.D"),
        (["controller.type=indirect", "controller.D=[1, 2]"], "controller.D"),
        (["controller.type=indirect", "controller.zbar=xyz"], "controller.zbar"),
        (["controller.type=indirect", "controller.fuzzy.inputs=[[q1, u1], [q2]]"], "controller.fuzzy.inputs"),
        (["controller.type=indirect", "controller.fuzzy.inputs=[[q1], [q2, u2]]"], "controller.fuzzy.inputs"),
        (["controller.type=nussbaum", "controller.nussbaum.choice=5"], "controller.nussbaum.choice"),
        (["controller.type=nussbaum", "controller.nussbaum.choice=1.0"], "controller.nussbaum.choice"),
        (["controller.type=nussbaum", "controller.nussbaum.function=N9"], "controller.nussbaum.function"),
        (["controller.type=nussbaum", "controller.nussbaum.zeta0=.nan"], "controller.nussbaum.zeta0"),
        (["controller.type=nussbaum", "controller.nussbaum.typo=1"], "controller.nussbaum.typo"),
    ],
)
def test_config_errors_name_the_key(overrides, key):
    with pytest.raises(ConfigError) as exc:
        load_config(overrides=overrides)
    assert exc.value.key == key
    assert key in str(exc.value)


@pytest.mark.parametrize("overrides", [
    ["controller.type=indirect", "controller.D=[1, -1]", "controller.zbar=x_E"],
    ["controller.type=nussbaum", "controller.nussbaum.choice=3", "controller.nussbaum.function=N1"],
])
def test_resolved_config_resolves_to_itself(tmp_path, overrides):
    c = load_config(overrides=overrides)
    path = tmp_path / "config.yaml"
    path.write_text(dump_config(c))
    assert load_config(path) == c


def test_explicit_inputs_and_signs_are_kept():
    cfg = load_config(overrides=["controller.type=indirect", "controller.D=[-1, 1]",
                                 "controller.fuzzy.inputs=[[q1, qd1, u2], [q2, qd2]]"])
    assert cfg["controller"]["D"] == [-1.0, 1.0]
    assert cfg["controller"]["fuzzy"]["inputs"] == [["q1", "qd1", "u2"], ["q2", "qd2"]]
    cls = get_controller_class("indirect")
    ctrl = cls(cfg["controller"], plant_info(cfg))
    assert [b.n_rules for b in ctrl.bases] == [27, 9]


# ---------------------------------------------------------------- the sign report (Lemma 2)


def _arm_states(n=300, seed=1):
    rng = np.random.default_rng(seed)
    return rng.uniform(-2.0, 2.0, (n, 4))


@pytest.mark.parametrize("direction, D, kind", [(1, [1.0, 1.0], "positive"), (-1, [-1.0, -1.0], "negative")])
def test_sign_report_on_the_arm(direction, D, kind):
    cfg = load_config(overrides=[f"plant.control_direction={direction}"])
    plant = build_plant(build_plan(cfg))
    rep = gain_sign_report(plant.gain_matrix, _arm_states())
    assert rep["true_D"] == D and rep["definite"] == kind and rep["D_constant"] is True
    assert rep["min_abs_leading_minor"] > 0.0 and rep["n_samples"] == 300


def test_sign_report_on_a_recorded_academic_run(academic_c2_run):
    cfg, res = academic_c2_run
    rep = gain_sign_report(build_plant(build_plan(cfg)).gain_matrix, res.series["x"], max_samples=200)
    assert rep["true_D"] == [1.0, 1.0] and rep["D_constant"] is True and rep["definite"] == "positive"
    assert rep["n_samples"] == 200
    assert rep["min_abs_leading_minor"] >= 2.0  # Δ_1 = 3 + cos x11 >= 2, Δ_2 = (1 + x21²)(4 + cos x11) >= 3


def test_sign_report_indefinite_and_changing_signs():
    xs = np.linspace(-1.0, 1.0, 11)[:, None]
    rep = gain_sign_report(lambda x: np.diag([1.0, -2.0]), xs)
    assert rep["true_D"] == [1.0, -1.0] and rep["definite"] == "indefinite" and rep["D_constant"] is True
    rep = gain_sign_report(lambda x: np.diag([1.0, x[0] + 0.05]), xs)  # Δ_2 changes sign along the run
    assert rep["true_D"] == [1.0, -1.0] and rep["D_constant"] is False and rep["definite"] == "indefinite"
    rep = gain_sign_report(lambda x: np.diag([x[0], 1.0]), xs)  # Δ_1 = 0 at the middle row
    assert rep["D_constant"] is False and rep["min_abs_leading_minor"] == 0.0
    rep = gain_sign_report(lambda x: np.array([[0.0, 1.0], [1.0, 0.0]]), xs)  # Δ_1 = 0: no Lemma 2
    assert rep["true_D"] is None and rep["definite"] == "indefinite"


def test_sample_rows():
    assert sample_rows(1, 500).tolist() == [0]
    assert sample_rows(10, 500).tolist() == list(range(10))
    rows = sample_rows(20001, 500)
    assert len(rows) == 500 and rows[0] == 0 and rows[-1] == 20000 and np.all(np.diff(rows) > 0)
    assert sample_rows(7, 1).tolist() == [0]
    with pytest.raises(ValueError, match="no recorded states"):
        sample_rows(0, 5)
    with pytest.raises(ValueError, match="max_samples"):
        sample_rows(5, 0)
    with pytest.raises(ValueError, match="expected \\(n_steps, r\\)"):
        gain_sign_report(lambda x: np.eye(2), np.zeros(4))


def test_controller3_on_the_arm_defaults_to_its_recommended_step():
    from fuzzy_mujoco.config.loader import load_config

    assert load_config(overrides=["controller.type=nussbaum"])["sim"]["timestep"] == 2e-4
    assert load_config(overrides=["controller.type=nussbaum", "plant.type=academic"])["sim"]["timestep"] == 5e-4


def _nussbaum_run(choice: int, zeta0: float):
    cfg = load_config(
        overrides=[
            "controller.type=nussbaum",
            f"controller.nussbaum.choice={choice}",
            f"controller.nussbaum.zeta0={zeta0}",
            "sim.duration=0.2",
        ],
        notices=[],
    )
    res = run(cfg)
    assert res.status == "completed", res.message
    return res.series


def test_table1_choices_3_and_4_are_told_apart_by_a_run() -> None:
    z0 = 0.5  # N3(0.5 + δ) ≠ N3(0.5 − δ): the two ζ̇ signs give two runs
    rows = {3: (1.0, 1.0), 4: (1.0, -1.0)}  # Table 1, typed from the paper: (sign of u vs N·B, of ζ̇ vs SᵀB)
    runs = {c: _nussbaum_run(c, z0) for c in rows}
    for c, (u_sign, rate_sign) in rows.items():
        s = runs[c]
        B = s["u"] / (u_sign * s["N"][:, None])
        np.testing.assert_allclose(s["zeta_dot"], rate_sign * np.sum(s["S"] * B, axis=1), rtol=1e-9, atol=1e-12)
        np.testing.assert_array_equal(s["N"], [N3(z) for z in s["zeta"]])
    assert runs[3]["zeta_dot"][0] == -runs[4]["zeta_dot"][0] != 0.0  # same start, opposite ζ̇
    assert np.max(np.abs(runs[3]["u"] - runs[4]["u"])) > 1e-3
    # why a run from ζ0 = 0 cannot tell them apart: N3 is even, so ζ and -ζ give the same run
    same = {c: _nussbaum_run(c, 0.0) for c in rows}
    np.testing.assert_array_equal(same[3]["u"], same[4]["u"])
    np.testing.assert_array_equal(same[3]["zeta"], -same[4]["zeta"])
