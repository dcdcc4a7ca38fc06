"""The compiled engine (fuzzy_mujoco.sim.compiled) against the numpy reference loop (fuzzy_mujoco.sim.runner.simulate).

Every comparison runs the same resolved config through both and asks for the same status, message, series
keys and shapes, and values equal to 1e-9 (relative, atol 1e-10). Runs are a few thousand steps; controller
3 on the arm uses dt = 0.1 ms because at 1 ms its closed loop amplifies rounding differences (both engines
diverge there, at the same step, with trajectories that differ after ~0.4 s).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import numba  # noqa: E402,F401  (a core dependency: fail, never skip, without it)

from fuzzy_mujoco.paper.adaptation_law import PIGains, pi_integrand, pi_theta  # noqa: E402
from fuzzy_mujoco.config.loader import load_config  # noqa: E402
from fuzzy_mujoco.controllers.direct import DirectController  # noqa: E402
from fuzzy_mujoco.errors import ConfigError  # noqa: E402
from fuzzy_mujoco.sim.experiment import Experiment  # noqa: E402
from fuzzy_mujoco.sim import compiled as engine, kernels as K  # noqa: E402
from fuzzy_mujoco.paper.fuzzy_basis import FuzzyBasis, InputUniverse  # noqa: E402
from fuzzy_mujoco.paper.nussbaum_functions import NUSSBAUM_FUNCTIONS, ZETA_MAX_N3  # noqa: E402
from fuzzy_mujoco.sim.references import Disturbance  # noqa: E402
from fuzzy_mujoco.paper.robust_terms import ROBUST_KINDS, robust_function  # noqa: E402
from fuzzy_mujoco.sim.runner import StopFlag, simulate  # noqa: E402

RTOL, ATOL = 1e-9, 1e-10


def _both(overrides, **kwargs):
    cfg = load_config(overrides=overrides)
    assert engine.supports(cfg), engine.unsupported_reason(cfg)
    ref = simulate(cfg, **kwargs)
    fast = engine.simulate_compiled(cfg, **kwargs)
    return ref, fast


def _assert_same(ref, fast):
    assert (fast.status, fast.message) == (ref.status, ref.message)
    assert list(fast.series) == list(ref.series)
    for key, a in ref.series.items():
        b = fast.series[key]
        assert b.shape == a.shape, key
        np.testing.assert_allclose(b, a, rtol=RTOL, atol=ATOL, err_msg=key)
    assert set(fast.metrics) == set(ref.metrics)
    for key, a in ref.metrics.items():
        if key == "wall_time_s":
            continue
        b = fast.metrics[key]
        if isinstance(a, (float, list)) and not isinstance(a, bool):
            np.testing.assert_allclose(np.asarray(b, float), np.asarray(a, float), rtol=1e-8, atol=ATOL, err_msg=key)
        else:
            assert b == a, key


CASES = {
    "arm-direct": ["sim.duration=3"],
    "arm-direct-tanh-adaptive-k0": ["sim.duration=3", "controller.robust.type=tanh",
                                    "controller.k0_adaptive.enabled=true", "controller.k0_adaptive.gamma2=2"],
    "arm-direct-sat-limit-sinusoid": ["sim.duration=2", "controller.robust.type=sat", "sim.torque_limit=3",
                                      "disturbance.type=sinusoid", "controller.adaptation.theta0=0.3"],
    "arm-indirect": ["controller.type=indirect", "sim.duration=3"],
    "arm-nussbaum": ["controller.type=nussbaum", "sim.timestep=1e-4", "sim.duration=0.4"],
    "arm-nussbaum-N1-choice3-ratio": ["controller.type=nussbaum", "sim.timestep=1e-4", "sim.duration=0.2",
                                      "controller.nussbaum.function=N1", "controller.nussbaum.choice=3",
                                      "controller.robust.type=ratio", "plant.control_direction=-1"],
    "academic-direct": ["plant.type=academic", "sim.duration=3", "controller.robust.type=arctan"],
    "academic-indirect": ["plant.type=academic", "controller.type=indirect", "sim.duration=3"],
    "academic-nussbaum": ["plant.type=academic", "controller.type=nussbaum", "sim.duration=3"],
}


@pytest.mark.parametrize("name", list(CASES))
def test_compiled_series_equal_reference(name):
    ref, fast = _both(CASES[name], chunk=700)
    assert ref.status == "completed" and len(ref.series["t"]) >= 2000
    assert fast.extra["engine"] == "compiled"
    _assert_same(ref, fast)


def test_paper_run_equals_reference(default_run):
    """The whole 20 s of Example 1 with controller 1 (20,000 steps; the reference run is shared)."""
    cfg, ref = default_run
    _assert_same(ref, engine.simulate_compiled(cfg))


def test_seven_sets_per_input_equal_reference():
    """16,807 + 2,401 rules: the active-rule path and its shared scale, short run."""
    ref, fast = _both(["controller.type=indirect", "controller.fuzzy.universe.n_sets=7", "sim.duration=0.25"])
    _assert_same(ref, fast)


@pytest.mark.parametrize("overrides, message", [
    (["controller.k1=1e4"], "state qd2 = -1.41227e+06 left the bound 1e+06 at t = 0.004 s"),
    (["plant.control_direction=-1", "sim.divergence_bound=50"], "left the bound 50 at t = 0.215 s"),
    (["controller.adaptation.gamma1=0", "controller.adaptation.gamma0=1e4", "controller.adaptation.sigma=1"],
     "MuJoCo rejected u or q̈ as too large at t = 0.014 s"),
    (["controller.type=nussbaum", "controller.nussbaum.zeta0=27"], "u became non-finite at t = 0 s"),
])
def test_divergence_ends_both_at_the_same_step(overrides, message):
    ref, fast = _both(overrides + ["sim.duration=1"], chunk=100)
    assert ref.status == "diverged" and message in ref.message
    _assert_same(ref, fast)


def test_stop_flag_and_sinks_see_the_same_chunks():
    class Sink:
        def __init__(self):
            self.calls = []

        def write(self, buf, lo, hi):
            self.calls.append((lo, hi, float(buf["u"][hi - 1, 0])))

        def close(self):
            pass

    cfg = load_config(overrides=["sim.duration=1.2"])
    sinks = (Sink(), Sink())
    fracs = ([], [])
    ref = simulate(cfg, sinks=(sinks[0],), progress=fracs[0].append, chunk=500)
    fast = engine.simulate_compiled(cfg, sinks=(sinks[1],), progress=fracs[1].append, chunk=500)
    _assert_same(ref, fast)
    assert [c[:2] for c in sinks[1].calls] == [c[:2] for c in sinks[0].calls] == [(0, 500), (500, 1000), (1000, 1200)]
    np.testing.assert_allclose([c[2] for c in sinks[1].calls], [c[2] for c in sinks[0].calls], rtol=RTOL)
    assert fracs[1] == fracs[0]
    stops = (StopFlag(), StopFlag())
    for s in stops:
        s("SIGINT")
    ref = simulate(cfg, stop=stops[0])
    fast = engine.simulate_compiled(cfg, stop=stops[1])
    assert ref.status == "interrupted" and len(ref.series["t"]) == 1
    _assert_same(ref, fast)


def test_experiment_receives_the_final_adaptive_state():
    cfg = load_config(overrides=["controller.type=nussbaum", "sim.timestep=1e-4", "sim.duration=0.1"])
    a, b = Experiment.from_config(cfg), Experiment.from_config(cfg)
    simulate(cfg, experiment=a)
    engine.run(cfg, experiment=b)
    for Ia, Ib in zip(a.controller.integrals, b.controller.integrals):
        np.testing.assert_allclose(Ib, Ia, rtol=RTOL, atol=1e-12)
    assert b.controller.zeta == pytest.approx(a.controller.zeta, rel=RTOL)


# ---- the shared-scale PI law against the dense one, including f = 0, f < 0 and folding ------------------


def _pack_system(basis: FuzzyBasis, I0: np.ndarray, g: PIGains):
    n = basis.n_inputs
    n_max = max(u.n_sets for u in basis.universes)
    centres = np.zeros((n, n_max))
    for j, u in enumerate(basis.universes):
        centres[j, : u.n_sets] = u.centres
    fz_sys = np.array([[0, n, 0, basis.n_rules]], np.int64)
    fz_in = np.array([[j, u.n_sets] for j, u in enumerate(basis.universes)], np.int64)
    gains = np.array([[g.gamma0, g.gamma1, g.sigma]])
    J = I0.copy()
    st = np.zeros((1, K.ST_SIZE))
    st[0, K.ST_SCALE] = 1.0
    st[0, K.ST_Q] = st[0, K.ST_QMAX] = J @ J
    na = 1 << n
    scratch = [np.zeros((1, na), np.int64)] + [np.zeros((1, na)) for _ in range(3)]
    return fz_sys, fz_in, centres, gains, J, st, np.zeros(1, np.int64), scratch


@pytest.mark.parametrize("gains, dt, theta0", [
    (PIGains(500.0, 500.0, 0.005), 1e-3, 0.3),  # the paper's gains, inactive entries decaying from 0.3
    (PIGains(2000.0, 0.0, 1.0), 1e-3, -0.7),  # f = 1 - 2|S| in [-1, 1]: sign flips, f = 0, frequent folds
])
def test_shared_scale_equals_dense_pi_law(gains, dt, theta0):
    rng = np.random.default_rng(4)
    basis = FuzzyBasis([InputUniverse(-1.0, 1.0, 4), InputUniverse(-2.0, 2.0, 3), InputUniverse(0.0, 1.0, 5)])
    I = np.full(basis.n_rules, theta0)
    fz_sys, fz_in, centres, g, J, st, cnt_q, (idx, val, tha, iaa) = _pack_system(basis, I, gains)
    sig = np.zeros(3)
    z = np.array([0.1, -0.5, 0.5])
    folds = 0
    for k in range(3000):
        z = np.clip(z + rng.normal(0.0, 0.05, 3), [-1.2, -2.2, -0.2], [1.2, 2.2, 1.2])  # also beyond the edges
        S = 0.5 if k % 97 == 0 else float(rng.uniform(-1.0, 1.0))  # S = 0.5 gives f = 0 in the second case
        sig[:] = z
        psi = basis.psi(z)
        theta = pi_theta(I, S, psi, gains)
        out, norm, cnt = K.fuzzy_eval(0, S, sig, fz_sys, fz_in, centres, g, J, st, idx, val, tha, iaa)
        assert out == pytest.approx(float(theta @ psi), rel=RTOL, abs=1e-12)
        assert norm == pytest.approx(float(np.linalg.norm(theta)), rel=RTOL)
        I = I + dt * pi_integrand(theta, S, psi, gains)
        K.fuzzy_advance(0, cnt, dt, fz_sys, g, J, st, cnt_q, idx, val, tha, iaa)
        folds += st[0, K.ST_SCALE] == 1.0
    np.testing.assert_allclose(st[0, K.ST_SCALE] * J, I, rtol=RTOL, atol=1e-12 * np.max(np.abs(I)))
    if gains.gamma1 == 0.0:
        assert folds > 10


# ---- the scalar pieces are the reference's functions, bit for bit ----------------------------------------


def test_scalar_kernels_equal_reference_functions():
    for name, code in K.NUSSBAUM_CODES.items():
        f = NUSSBAUM_FUNCTIONS[name]
        for z in [*np.linspace(-30.0, 30.0, 601), 26.6, 26.7, math.inf, math.nan]:
            a, b = f(float(z)), K.nussbaum_value(code, float(z), ZETA_MAX_N3)
            assert a == b or (math.isnan(a) and math.isnan(b)), (name, z)
    for code, kind in enumerate(ROBUST_KINDS):
        f = robust_function(kind, 7.0, 0.02)
        for s in np.linspace(-1.0, 1.0, 401):
            assert K.robust_value(code, float(s), 7.0, 0.02) == f(float(s)), (kind, s)
    for code, kind in enumerate(("none", "square", "sinusoid")):
        d = Disturbance(kind, np.array([1.5]), np.array([2.0 * math.pi]), np.array([0.25]))
        for t in np.linspace(0.0, 20.0, 997):
            assert K.disturbance_value(code, float(t), 1.5, 2.0 * math.pi, 0.25) == d(float(t))[0], (kind, t)


# ---- dispatch --------------------------------------------------------------------------------------------


class _Subclassed(DirectController):
    """A plugin that only renames controller 1: the compiled engine must not assume it computes eq. 39."""

    name = "test_fast_subclassed"


@pytest.fixture
def subclassed_plugin(monkeypatch):
    from fuzzy_mujoco.controllers import controller as base

    monkeypatch.setitem(base._REGISTRY, _Subclassed.name, _Subclassed)  # removed again after the test


@pytest.mark.usefixtures("subclassed_plugin")
@pytest.mark.parametrize("overrides, reason", [
    (["controller.fuzzy.universe.kind=gaussian"], "gaussian"),
    (["controller.type=pd"], "not a built-in fuzzy controller"),
    (["controller.type=test_fast_subclassed"], "not a built-in fuzzy controller"),
])
def test_unsupported_configs_run_on_the_reference(overrides, reason):
    cfg = load_config(overrides=overrides + ["sim.duration=0.05"])
    assert not engine.supports(cfg) and reason in engine.unsupported_reason(cfg)
    res = engine.run(cfg)
    assert res.extra["engine"] == "reference" and res.status == "completed"
    with pytest.raises(ConfigError, match="sim.engine"):
        engine.run(cfg, engine="compiled")


def test_run_dispatches_on_the_engine():
    cfg = load_config(overrides=["sim.duration=0.05"])
    assert engine.run(cfg).extra["engine"] == "compiled"
    assert engine.run(cfg, engine="reference").extra["engine"] == "reference"
    assert engine.run({**cfg, "sim": {**cfg["sim"], "engine": "reference"}}).extra["engine"] == "reference"
    with pytest.raises(ConfigError, match="sim.engine"):
        engine.run(cfg, engine="fast")


def test_a_key_the_kernel_does_not_know_falls_back_to_the_reference():
    cfg = load_config(overrides=["sim.duration=0.05"])
    cfg["controller"]["adaptation"]["law"] = "something new"  # e.g. an option added to the reference later
    assert engine.unsupported_reason(cfg) == "the key controller.adaptation.law is not handled by the compiled kernel"
    assert engine.run(cfg).extra["engine"] == "reference"


def test_huge_torque_ends_both_engines_the_same_way_before_mujoco_resets():
    """A huge but finite u ends the run (|u| > runner.U_MAX) identically in both engines."""
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.sim.engine import run

    a = run(load_config(overrides=["controller.type=nussbaum", "controller.nussbaum.zeta0=4.5", "sim.duration=2",
                                   "sim.engine=reference"]))
    b = run(load_config(overrides=["controller.type=nussbaum", "controller.nussbaum.zeta0=4.5", "sim.duration=2",
                                   "sim.engine=compiled"]))
    assert a.status == b.status == "diverged"
    assert a.message == b.message and "exceeded" in a.message
    assert len(a.series["t"]) == len(b.series["t"])
