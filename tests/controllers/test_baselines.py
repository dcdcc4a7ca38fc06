"""The baseline controllers as plugins of the chain: computed torque, sliding mode and PD (issue 11).

Each test runs through ``fm.run`` (or the CLI) on the compiled path and checks its feature against a
closed form: eq. 76 / eq. 79 for the computed torque, the boundary layer for the sliding mode.
"""

import json
import math
import os

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.controllers.computed_torque import ComputedTorqueController
from fuzzy_mujoco.controllers.controller import PlantInfo
from fuzzy_mujoco.controllers.smc import SMCController
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.plants.academic import academic_F, academic_G
from fuzzy_mujoco.plants.arm import ArmParams, arm_bias, arm_mass_matrix
from tests.support.cli import cli

NOMINAL = {"disturbance.type": "none", "sim.duration": 20.0}


def _run(overrides):
    r = fm.run(None, overrides)
    assert r.extra["engine"] == "compiled", r.extra
    assert r.status == "completed", r.message
    return r


def _ref(t):
    """y_d = sin t and its two derivatives, rows (3, n): the default reference on both outputs."""
    return np.sin(t), np.cos(t), -np.sin(t)


@pytest.fixture(scope="module")
def ct_tails():
    """Tail RMS error (both joints) of computed torque on the nominal arm at 2, 1 and 0.5 ms."""
    out = {}
    for dt in (2e-3, 1e-3, 5e-4):
        r = _run({**NOMINAL, "controller.type": "computed_torque", "sim.timestep": dt})
        out[dt] = np.array(r.metrics["rms_error_tail"])
    return out


def test_computed_torque_tracks_to_the_integrators_accuracy(ct_tails):
    # Measured 7.00e-5 rad at 1 ms over whole periods (6.29e-5 over 15-20 s): the floor of semi-implicit Euler.
    assert np.all(ct_tails[1e-3] <= 1e-4)
    assert np.all(ct_tails[1e-3] > 1e-6)  # not zero: the discretisation is what limits it


def test_computed_torque_error_is_first_order_in_the_step(ct_tails):
    for coarse, fine in ((2e-3, 1e-3), (1e-3, 5e-4)):
        ratio = ct_tails[coarse] / ct_tails[fine]
        np.testing.assert_allclose(ratio, 2.0, rtol=0.05)


def test_computed_torque_is_eq76_inverse_dynamics_in_the_loop():
    """u recorded by the chain = M(q)(ÿ_d + K_d ė + K_p e) + C(q, q̇)q̇ (eq. 76), with ÿ_d from the reference."""
    kp, kd = np.array([100.0, 60.0]), np.array([20.0, 12.0])
    r = _run({"controller.type": "computed_torque", "controller.kp": kp.tolist(), "controller.kd": kd.tolist(),
              "sim.duration": 0.5})
    s, P = r.series, ArmParams()
    for k in range(0, len(s["t"]), 37):
        x, t = s["x"][k], s["t"][k]
        q, qd = x[[0, 2]], x[[1, 3]]
        yd, ydd, yddd = _ref(t)
        qacc = yddd + kd * (ydd - qd) + kp * (yd - q)
        want = arm_mass_matrix(q, P) @ qacc + arm_bias(q, qd, P)
        np.testing.assert_allclose(s["u"][k], want, rtol=1e-9, atol=1e-9)


def test_computed_torque_on_the_academic_plant_inverts_eq79():
    """u = (c G(x))⁻¹(ÿ_d + K_d ė + K_p e − F(x)), and it tracks to the same floor, for c = ±1."""
    for c in (1, -1):
        r = _run({**NOMINAL, "plant.type": "academic", "controller.type": "computed_torque",
                  "plant.control_direction": c, "sim.timestep": 1e-3})
        assert np.all(np.array(r.metrics["rms_error_tail"]) <= 1e-4)
        s = r.series
        for k in range(0, len(s["t"]), 4999):
            x, t = s["x"][k], s["t"][k]
            yd, ydd, yddd = _ref(t)
            qacc = yddd + 20.0 * (ydd - x[[1, 3]]) + 100.0 * (yd - x[[0, 2]])
            want = np.linalg.solve(c * academic_G(x), qacc - academic_F(x))
            np.testing.assert_allclose(s["u"][k], want, rtol=1e-9, atol=1e-12)


SMC = {"controller.type": "smc", "sim.duration": 20.0}


def test_smc_reaches_its_boundary_layer_when_the_bound_holds():
    """Exact nominal model + the ±1 N·m square disturbance: sup|Δ| = 1 < bound = 2, so |S| ≤ Φ after the
    reaching transient, and ultimately |e| ≤ Φ/λ."""
    r = _run(SMC)
    s, t = r.series, r.series["t"]
    phi, lam = 0.05, 5.0
    np.testing.assert_array_equal(s["s_over_phi"], s["S"] / phi)
    assert np.max(np.abs(s["S"][0])) > phi  # it starts outside the layer (x(0) of Example 1)
    after = t >= 2.0
    assert np.max(np.abs(s["S"][after])) <= phi
    assert np.max(np.abs(s["e"][after])) <= phi / lam


def test_smc_with_a_model_error_inside_the_bound_reaches_the_layer():
    r = _run({**SMC, "controller.nominal.me": 1.6, "controller.nominal.Ie": 0.2, "controller.bound": 6.0})
    after = r.series["t"] >= 2.0
    assert np.max(np.abs(r.series["s_over_phi"][after])) <= 1.0


def test_smc_below_the_bound_leaves_the_layer():
    """K = 0.1 N·m < sup|Δ| = 1 N·m: the guarantee is void and S does leave the layer (the bound matters)."""
    r = _run({**SMC, "controller.bound": 0.0, "controller.eta": 0.1})
    after = r.series["t"] >= 2.0
    assert np.max(np.abs(r.series["s_over_phi"][after])) > 1.5


@pytest.mark.parametrize("overrides", [
    {"controller.type": "pd"},
    {"controller.type": "pd", "plant.type": "academic"},
    {"controller.type": "computed_torque", "controller.kp": [100.0, 50.0]},
    {"controller.type": "computed_torque", "plant.type": "academic"},
    {"controller.type": "smc", "controller.nominal.me": 1.5},
    {"controller.type": "smc", "plant.type": "academic"},
], ids=["pd-arm", "pd-academic", "ct-arm", "ct-academic", "smc-arm", "smc-academic"])
def test_compiled_and_interpreted_are_bit_identical(overrides):
    base = {**overrides, "sim.duration": 0.25}
    a = fm.run(None, {**base, "sim.engine": "compiled"})
    b = fm.run(None, {**base, "sim.engine": "interpreted"})
    assert (a.extra["engine"], b.extra["engine"]) == ("compiled", "interpreted")
    assert a.status == b.status == "completed"
    assert set(a.series) == set(b.series)
    for key in a.series:
        np.testing.assert_array_equal(a.series[key], b.series[key], err_msg=key)


def test_smc_on_the_academic_plant_reaches_its_layer_and_inverts_eq79():
    """Exact eq. 79 model: Δ = −d, sup|d| = 1 < bound = 2; u = (c G)⁻¹(ÿ_d + λė − F + K sat(S/Φ))."""
    for c in (1, -1):
        r = _run({**SMC, "plant.type": "academic", "plant.control_direction": c})
        s, t = r.series, r.series["t"]
        assert np.max(np.abs(s["S"][0])) > 0.05
        assert np.max(np.abs(s["S"][t >= 2.0])) <= 0.05
        for k in range(0, len(t), 4999):
            x, (yd, ydd, yddd) = s["x"][k], _ref(t[k])
            e, ed = yd - x[[0, 2]], ydd - x[[1, 3]]
            rhs = yddd + 5.0 * ed - academic_F(x) + 3.0 * np.clip((ed + 5.0 * e) / 0.05, -1.0, 1.0)
            np.testing.assert_allclose(s["u"][k], np.linalg.solve(c * academic_G(x), rhs), rtol=1e-9, atol=1e-12)


@pytest.mark.parametrize("cls", [ComputedTorqueController, SMCController])
def test_model_based_baselines_refuse_plants_they_cannot_model(cls):
    other = PlantInfo(2, (2, 2), ("a", "ad", "b", "bd"))  # a plant this controller cannot know
    with pytest.raises(ConfigError) as exc:
        cls.resolve(dict(cls.DEFAULTS), other)
    assert exc.value.key == "controller.type" and "KNOWN_MODEL" in str(exc.value)
    for plant in ("arm", "academic", "mjcf"):  # the plant says which model it has: each of these declares one
        cls.resolve(dict(cls.DEFAULTS), PlantInfo(2, (2, 2), ("a", "ad", "b", "bd"), plant=plant))


def test_smc_keys_are_in_the_schema_and_checked():
    cfg = fm.load_config(None, {"controller.type": "smc"})
    c = cfg["controller"]
    assert (c["bound"], c["eta"], c["phi"], c["lambda"]) == ([2.0, 2.0], [1.0, 1.0], [0.05, 0.05], [5.0, 5.0])
    assert c["nominal"]["me"] == 2.0
    with pytest.raises(ConfigError) as exc:
        fm.load_config(None, {"controller.type": "smc", "controller.phi": -1})
    assert exc.value.key == "controller.phi"
    with pytest.raises(ConfigError) as exc:
        fm.load_config(None, {"controller.type": "smc", "controller.nominal.m1": 0})
    assert exc.value.key == "controller.nominal.m1"


def test_cli_runs_each_baseline_compiled(tmp_path):
    env = dict(os.environ)
    for name in ("computed_torque", "smc", "pd"):
        out = tmp_path / name
        proc = cli("run", "--quiet", "--set", f"controller.type={name}", "--set", "sim.duration=1", "--out", str(out),
                   env=env, timeout=300)
        assert proc.returncode == 0, proc.stderr
        metrics = json.loads((out / "metrics.json").read_text())
        assert metrics["engine"] == "compiled" and metrics["status"] == "completed"
        assert all(math.isfinite(v) for v in metrics["rms_error_tail"])
    proc = cli("run", "--set", "controller.type=smc", "--set", "controller.phi=0", "--out", str(tmp_path / "refused"),
               env=env, timeout=300)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
    assert "controller.phi" in proc.stderr
    assert not (tmp_path / "refused").exists()
