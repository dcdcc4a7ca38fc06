"""The single signal chain: its compiled and interpreted runs are the same source, so bit-identical.

Every comparison runs one resolved config through ``sim.engine: compiled`` and ``interpreted`` and asks
for the same status, message, series keys, shapes and values bit for bit, and the same metrics. The
independent anchors (closed forms of eq. 42, 68, 76, 78, the paper's claims, the golden series) are in
the other test files; here the shared-scale PI law is also held to the dense law over all rules.
"""

from __future__ import annotations

import math
import subprocess
import sys
from collections import namedtuple
from typing import ClassVar

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import Controller, ControllerStages
from fuzzy_mujoco.controllers.direct import DirectController
from fuzzy_mujoco.controllers.fuzzy_terms import Vec
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import interpreted, stage
from fuzzy_mujoco.paper.adaptation_law import (
    ST_Q,
    ST_QMAX,
    ST_SCALE,
    ST_SIZE,
    PIGains,
    PIParams,
    PIState,
    pi_advance,
    pi_eval,
    pi_integrand,
    pi_theta,
)
from fuzzy_mujoco.paper.fuzzy_basis import FuzzyBasis, InputUniverse, active_rules
from fuzzy_mujoco.paper.nussbaum_functions import N3
from fuzzy_mujoco.sim.engine import StopFlag, run
from fuzzy_mujoco.sim.experiment import Experiment


def _both(overrides, **kwargs):
    cfg = load_config(overrides=overrides)
    a = run(cfg, engine="compiled", **kwargs)
    b = run(cfg, engine="interpreted", **kwargs)
    assert (a.extra["engine"], b.extra["engine"]) == ("compiled", "interpreted")
    return a, b


def _assert_identical(a, b):
    assert (a.status, a.message) == (b.status, b.message)
    assert list(a.series) == list(b.series)
    for key, v in a.series.items():
        assert v.shape == b.series[key].shape, key
        assert np.array_equal(v, b.series[key], equal_nan=True), key
    assert set(a.metrics) == set(b.metrics)
    for key, v in a.metrics.items():
        if key not in ("wall_time_s", "engine"):  # how the run was stepped, not what it gave
            assert v == b.metrics[key] or (v != v and b.metrics[key] != b.metrics[key]), key


CASES = {
    "arm-direct": ["sim.duration=0.3"],
    "arm-direct-tanh-adaptive-k0": ["sim.duration=0.3", "controller.robust.type=tanh",
                                    "controller.k0_adaptive.enabled=true", "controller.k0_adaptive.gamma2=2"],
    "arm-direct-sat-limit-sinusoid": ["sim.duration=0.3", "controller.robust.type=sat", "sim.torque_limit=3",
                                      "disturbance.type=sinusoid", "controller.adaptation.theta0=0.3"],
    "arm-direct-gaussian": ["sim.duration=0.1", "controller.fuzzy.universe.kind=gaussian"],
    "arm-indirect": ["controller.type=indirect", "sim.duration=0.3"],
    "arm-nussbaum": ["controller.type=nussbaum", "sim.timestep=1e-4", "sim.duration=0.05"],
    "arm-nussbaum-N1-choice3-ratio": ["controller.type=nussbaum", "sim.timestep=1e-4", "sim.duration=0.05",
                                      "controller.nussbaum.function=N1", "controller.nussbaum.choice=3",
                                      "controller.robust.type=ratio", "plant.control_direction=-1"],
    "arm-pd": ["controller.type=pd", "sim.duration=0.3"],
    "academic-direct": ["plant.type=academic", "sim.duration=0.3", "controller.robust.type=arctan"],
    "academic-indirect": ["plant.type=academic", "controller.type=indirect", "sim.duration=0.3"],
    "academic-nussbaum": ["plant.type=academic", "controller.type=nussbaum", "sim.duration=0.3"],
    "academic-pd": ["plant.type=academic", "controller.type=pd", "sim.duration=0.3"],
}


@pytest.mark.parametrize("name", list(CASES))
def test_compiled_equals_interpreted(name):
    a, b = _both(CASES[name], chunk=70)
    assert a.status == "completed" and len(a.series["t"]) >= 100
    _assert_identical(a, b)


def test_seven_sets_per_input_compiled_equals_interpreted():
    """16,807 + 2,401 rules: the active-rule path and its shared scale."""
    a, b = _both(["controller.type=indirect", "controller.fuzzy.universe.n_sets=7", "sim.duration=0.02"])
    assert [int(x) for x in (16807, 2401)] == [bb.n_rules for bb in
                                                Experiment.from_config(load_config(overrides=[
                                                    "controller.type=indirect",
                                                    "controller.fuzzy.universe.n_sets=7"])).controller.bases]
    _assert_identical(a, b)


# REGRESSION FIXTURES: the messages below were copied from the output of the run (numbers are the
# values at the step that diverged); they pin where each run ends, not a value derived from the paper.
# What each value must satisfy, independently of the copy, is checked by
# test_divergence_messages_agree_with_the_record below:
# - "left the bound": the named state is beyond the bound, every recorded state is within it, and
#   t = n_steps·dt (the first step whose result left it; nothing after it is recorded);
# - k1 = 1e4: explicit Euler of a stiff loop (k1·dt = 10 ≫ 2), so |qd2| grows by a factor > 10 per step;
# - ζ0 = 27 > ZETA_MAX_N3 ≈ 26.64: e^{ζ0²} overflows, N3(ζ0) = ±inf at t = 0;
# - ζ0 = 4.5: |N3(4.5)| = e^{20.25}/√2 ≈ 4.4e8, so u passes 1e9 at t = 0 (the same step).
@pytest.mark.parametrize("overrides, message", [
    (["controller.k1=1e4"], "state qd2 = -1.41227e+06 left the bound 1e+06 at t = 0.004 s"),
    (["plant.control_direction=-1", "sim.divergence_bound=50"], "left the bound 50 at t = 0.215 s"),
    (["controller.adaptation.gamma1=0", "controller.adaptation.gamma0=1e4", "controller.adaptation.sigma=1"],
     "MuJoCo rejected u or q̈ as too large at t = 0.014 s"),
    (["controller.type=nussbaum", "controller.nussbaum.zeta0=27"], "u became non-finite at t = 0 s"),
    (["controller.type=nussbaum", "controller.nussbaum.zeta0=4.5"], "u exceeded 1e+09 at t = "),
])
def test_divergence_ends_both_paths_at_the_same_step(overrides, message):
    a, b = _both(overrides + ["sim.duration=1"], chunk=100)
    assert a.status == "diverged" and message in a.message, a.message
    _assert_identical(a, b)


@pytest.mark.parametrize("overrides", [["controller.k1=1e4"], ["plant.control_direction=-1", "sim.divergence_bound=50"]])
def test_divergence_messages_agree_with_the_record(overrides):
    """The reasoning behind the fixtures above: the value named is beyond the bound, the record is within it."""
    cfg = load_config(overrides=overrides + ["sim.duration=1"])
    res = run(cfg, chunk=100)
    dt, bound, x = cfg["sim"]["timestep"], cfg["sim"]["divergence_bound"], res.series["x"]
    head, _, rest = res.message.partition(" left the bound ")
    value = float(head.split(" = ")[1])
    t_msg = float(rest.split(" at t = ")[1].split(" s")[0])
    assert abs(value) > bound and np.all(np.abs(x) <= bound)
    assert len(x) == res.metrics["n_steps"] and t_msg == pytest.approx(len(x) * dt, abs=1e-12)
    if "controller.k1=1e4" in overrides:
        qd2 = np.abs(x[:, 3])
        assert np.all(qd2[2:] > 10 * qd2[1:-1]) and abs(value) > 10 * qd2[-1]


def test_nussbaum_divergence_messages_follow_from_N3():
    from fuzzy_mujoco.paper.nussbaum_functions import ZETA_MAX_N3

    assert ZETA_MAX_N3 < 27 and abs(N3(4.5)) == pytest.approx(math.exp(20.25) / math.sqrt(2), rel=1e-12)
    assert 1e8 < abs(N3(4.5)) < 1e9  # u = N(ζ)·(…) passes 1e9 only through the rest of the law, at once
    for z0, msg in ((27, "u became non-finite at t = 0 s"), (4.5, "u exceeded 1e+09 at t = 0 s")):
        res = run(load_config(overrides=["controller.type=nussbaum", f"controller.nussbaum.zeta0={z0}",
                                         "sim.duration=0.1"]))
        assert res.message == msg and res.metrics["n_steps"] == 0


def test_sinks_progress_and_stop_flag():
    class Sink:
        def __init__(self):
            self.calls = []

        def write(self, buf, lo, hi):
            self.calls.append((lo, hi, float(buf["u"][hi - 1, 0])))

        def close(self):
            pass

    cfg = load_config(overrides=["sim.duration=1.2"])
    sink, fracs = Sink(), []
    res = run(cfg, sinks=(sink,), progress=fracs.append, chunk=500)
    assert [c[:2] for c in sink.calls] == [(0, 500), (500, 1000), (1000, 1200)]
    assert [c[2] for c in sink.calls] == [float(res.series["u"][k - 1, 0]) for k in (500, 1000, 1200)]
    assert fracs == [500 / 1200, 1000 / 1200, 1.0]
    for engine in ("compiled", "interpreted"):
        stop = StopFlag()
        stop("SIGINT")
        res = run(cfg, stop=stop, engine=engine)
        assert res.status == "interrupted" and len(res.series["t"]) == 1
        assert res.message == "SIGINT at t = 0.001 s"


def test_the_controller_object_holds_the_final_adaptive_state():
    cfg = load_config(overrides=["controller.type=nussbaum", "sim.timestep=1e-4", "sim.duration=0.02"])
    a, b = Experiment.from_config(cfg), Experiment.from_config(cfg)
    ra = run(cfg, experiment=a, engine="compiled")
    run(cfg, experiment=b, engine="interpreted")
    for Ia, Ib in zip(a.controller.integrals, b.controller.integrals):
        assert np.array_equal(Ia, Ib) and np.any(Ia != 0.0)
    s = ra.series
    assert a.controller.zeta == b.controller.zeta == s["zeta"][-1] + 1e-4 * s["zeta_dot"][-1]


def test_engine_selection_and_notices():
    cfg = load_config(overrides=["sim.duration=0.02"])
    assert run(cfg).extra["engine"] == "compiled"
    assert run(cfg, engine="interpreted").extra["engine"] == "interpreted"
    # the deprecated `reference` is the loader's alias (tests/test_schema.py); the engine takes resolved names only
    for engine in ("fast", "reference"):
        with pytest.raises(ConfigError, match="sim.engine"):
            run(cfg, engine=engine)


class _Subclassed(DirectController):
    """A plugin that only renames controller 1: it inherits build(), so it runs compiled."""

    name = "test_chain_subclassed"


def test_a_subclass_of_a_builtin_runs_compiled(monkeypatch):
    from fuzzy_mujoco.controllers import controller as base

    monkeypatch.setitem(base._REGISTRY, _Subclassed.name, _Subclassed)
    a = run(load_config(overrides=["controller.type=test_chain_subclassed", "sim.duration=0.2"]))
    b = run(load_config(overrides=["sim.duration=0.2"]))
    assert a.extra["engine"] == "compiled"
    assert np.array_equal(a.series["u"], b.series["u"])


# ---- the shared-scale PI law against the dense one, including f = 0, f < 0 and folding ------------------


def _pack_system(basis: FuzzyBasis, I0: np.ndarray, g: PIGains):
    fz_sys, fz_in, centres = basis._packed
    J = I0.copy()
    st = np.zeros((1, ST_SIZE))
    st[0, ST_SCALE] = 1.0
    st[0, ST_Q] = st[0, ST_QMAX] = J @ J
    na = 1 << basis.n_inputs
    ps = PIState(J, st, np.zeros(1, np.int64), np.zeros((1, na), np.int64), np.zeros((1, na)), np.zeros((1, na)),
                 np.zeros((1, na)), np.zeros(1, np.int64))
    return PIParams(fz_sys, np.array([[g.gamma0, g.gamma1, g.sigma]])), fz_in, centres, ps


@pytest.mark.parametrize("gains, dt, theta0", [
    (PIGains(500.0, 500.0, 0.005), 1e-3, 0.3),  # the paper's gains, inactive entries decaying from 0.3
    (PIGains(2000.0, 0.0, 1.0), 1e-3, -0.7),  # f = 1 - 2|S| in [-1, 1]: sign flips, f = 0, frequent folds
])
def test_shared_scale_equals_dense_pi_law(gains, dt, theta0):
    rng = np.random.default_rng(4)
    basis = FuzzyBasis([InputUniverse(-1.0, 1.0, 4), InputUniverse(-2.0, 2.0, 3), InputUniverse(0.0, 1.0, 5)])
    I = np.full(basis.n_rules, theta0)
    pp, fz_in, centres, ps = _pack_system(basis, I, gains)
    z = np.array([0.1, -0.5, 0.5])
    folds = 0
    for k in range(3000):
        z = np.clip(z + rng.normal(0.0, 0.05, 3), [-1.2, -2.2, -0.2], [1.2, 2.2, 1.2])  # also beyond the edges
        S = 0.5 if k % 97 == 0 else float(rng.uniform(-1.0, 1.0))  # S = 0.5 gives f = 0 in the second case
        psi = basis.psi(z)
        theta = pi_theta(I, S, psi, gains)
        ps.cnt_a[0] = active_rules(0, z, pp.fz_sys, fz_in, centres, ps.idx, ps.val)
        out, norm = pi_eval(0, S, pp, ps)
        assert out == pytest.approx(float(theta @ psi), rel=1e-9, abs=1e-12)
        assert norm == pytest.approx(float(np.linalg.norm(theta)), rel=1e-9)
        I = I + dt * pi_integrand(theta, S, psi, gains)
        pi_advance(0, dt, pp, ps)
        folds += ps.st[0, ST_SCALE] == 1.0
    np.testing.assert_allclose(ps.st[0, ST_SCALE] * ps.J, I, rtol=1e-9, atol=1e-12 * np.max(np.abs(I)))
    if gains.gamma1 == 0.0:
        assert folds > 10


def test_interpreted_twin_runs_no_compiled_code():
    from numba.core.dispatcher import Dispatcher

    from fuzzy_mujoco.sim.chain import run_chain

    twin = interpreted(run_chain)
    seen, todo = set(), [twin]
    while todo:
        f = todo.pop()
        if id(f) in seen:
            continue
        seen.add(id(f))
        for name in f.__code__.co_names:
            g = f.__globals__.get(name)
            assert not isinstance(g, Dispatcher), name
            if callable(g) and hasattr(g, "__code__") and getattr(g, "__module__", "").startswith("fuzzy_mujoco"):
                todo.append(g)
    assert len(seen) > 3


def test_stage_cache_keys_are_the_same_in_every_process():
    code = ("from fuzzy_mujoco.controllers.direct import direct_torque; "
            "from fuzzy_mujoco.sim.chain import run_chain; print(direct_torque._uuid)")
    out = [subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
           for _ in range(2)]
    assert out[0] == out[1] and out[0].startswith("fuzzy_mujoco.controllers.direct.direct_torque:")


Count = namedtuple("Count", "n total last")


@stage
def _count_torque(cp, cs, t, sig, u, diag):
    for i in range(u.shape[0]):
        u[i] = 0.0
    diag[0] = cs.n[0]
    diag[1] = cs.total[0]


@stage
def _count_advance(cp, cs, sig, dt):
    cs.n[0] += 1
    cs.total[0] += dt
    cs.last[0] = dt


class _Counter(Controller):
    """u = 0; its state counts the advances and sums the lengths it was given."""

    name = "slipped_counter"
    DEFAULTS: ClassVar[dict] = {"lambda": Vec(2.0)}
    CONSTRAINTS: ClassVar[dict] = {}
    RECOMMENDED_TIMESTEP: ClassVar[dict] = {"arm": 1e-3, "academic": 1e-3}

    def build(self):
        self.state = Count(np.zeros(1), np.zeros(1), np.zeros(1))
        return ControllerStages(_count_torque, _count_advance, Count(0, 0, 0), self.state, (("count", (2,)),))


def test_the_controller_state_advances_by_the_updates_length_once_per_update(monkeypatch) -> None:
    from fuzzy_mujoco.controllers import controller

    monkeypatch.setitem(controller._REGISTRY, _Counter.name, _Counter)
    K, h, n = 4, 1e-3, 200
    cfg = load_config(overrides=[f"controller.type={_Counter.name}", f"controller.period={K * h}", f"sim.duration={n * h}"])
    from fuzzy_mujoco.sim.experiment import Experiment

    exp = Experiment.from_config(cfg)
    res = run(cfg, engine="interpreted", experiment=exp)
    assert res.status == "completed", res.message
    st = exp.controller.state
    assert st.n[0] == n // K and st.last[0] == K * h  # n/K updates, each advanced by its length K·h
    assert st.total[0] == pytest.approx(n * h, rel=1e-12)  # the state's clock is the run's
    count = res.series["count"]  # update j (step jK) sees j advances and j·K·h of time
    np.testing.assert_array_equal(count[::K, 0], np.arange(n // K))
    np.testing.assert_allclose(count[::K, 1], np.arange(n // K) * K * h, rtol=1e-12, atol=1e-15)
