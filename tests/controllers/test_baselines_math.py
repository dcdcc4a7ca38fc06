"""Baseline laws: computed torque tracks to the integrator's accuracy; SMC is its closed form."""

import math

import mujoco
import numpy as np

from fuzzy_mujoco.controllers.baselines_math import (
    computed_torque_stage,
    make_computed_torque,
    make_smc,
    smc_stage,
)
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.plants.arm import (
    ArmParams,
    arm_bias,
    arm_coriolis_matrix,
    arm_mass_matrix,
    build_arm_model,
)
from fuzzy_mujoco.sim.disturbances import disturbance_sum, make_disturbance
from fuzzy_mujoco.sim.reference_build import make_reference
from fuzzy_mujoco.sim.trajectories import reference_eval

P = ArmParams()


def _closed_loop(dt, law, T=20.0, dist=None):
    """Tail (last 25 %) RMS of e and max |S|-style residual; a Python loop over mj_step."""
    m = build_arm_model(P, 1, dt)
    d = mujoco.MjData(m)
    d.qpos[:] = (paper.EX1_X0[0], paper.EX1_X0[2])
    ref, r, u, dv = make_reference({"type": "sinusoid"}, 2), np.empty((3, 2)), np.empty(2), np.zeros(2)
    n = round(T / dt)
    e, ed = np.empty((n, 2)), np.empty((n, 2))
    ctx = law(m)
    for k in range(n):
        reference_eval(ref, d.time, r)
        q, qd = d.qpos.copy(), d.qvel.copy()
        e[k], ed[k] = r[0] - q, r[1] - qd
        ctx(q, qd, r, u)
        d.ctrl[:] = u
        if dist is not None:
            disturbance_sum(dist, d.time, dv)
            d.qfrc_applied[:] = dv
        mujoco.mj_step(m, d)
    tail = np.arange(n) * dt >= 0.75 * T
    return np.sqrt(np.mean(e[tail] ** 2, axis=0)), e[tail], ed[tail]


def _ct_python(m):
    params, scratch = make_computed_torque(m, 100.0, 20.0)

    def law(q, qd, r, u, _keep=scratch):
        interpreted(computed_torque_stage)(params, q, qd, r, u)  # the same stage, run by CPython
    return law


def _ct_compiled(m):
    params, scratch = make_computed_torque(m, 100.0, 20.0)

    def law(q, qd, r, u, _keep=scratch):
        computed_torque_stage(params, q, qd, r, u)
    return law


def test_computed_torque_is_eq76_inverse_dynamics():
    m = build_arm_model(P)
    params, _scratch = make_computed_torque(m, [100.0, 50.0], [20.0, 10.0])
    q, qd = np.array([0.3, -1.1]), np.array([0.7, -0.4])
    ref = np.array([[0.5, 0.2], [0.1, -0.3], [1.2, -0.8]])
    qacc = ref[2] + np.array([20.0, 10.0]) * (ref[1] - qd) + np.array([100.0, 50.0]) * (ref[0] - q)
    want = arm_mass_matrix(q, P) @ qacc + arm_bias(q, qd, P)
    out, out_py = np.empty(2), np.empty(2)
    computed_torque_stage(params, q, qd, ref, out)
    np.testing.assert_allclose(out, want, rtol=1e-12)
    computed_torque_stage.py_func(params, q, qd, ref, out_py)  # the interpreted twin calls mj_inverse too
    assert np.array_equal(out, out_py)


def test_computed_torque_tracks_to_first_order_in_the_step():
    rms_2, _, _ = _closed_loop(2e-3, _ct_compiled)
    rms_1, _, _ = _closed_loop(1e-3, _ct_compiled)
    assert np.all(rms_1 <= 1e-4)
    assert np.all(np.abs(rms_2 / rms_1 - 2.0) < 0.1)  # first order: halving h halves the error
    assert np.array_equal(_closed_loop(2e-3, _ct_python, T=2.0)[1], _closed_loop(2e-3, _ct_compiled, T=2.0)[1])


def test_smc_is_its_closed_form():
    nominal = ArmParams(me=2.3, Ie=0.3)  # the controller's model need not be the plant
    p = make_smc(nominal, [5.0, 4.0], [3.0, 2.0], [0.05, 0.1], gear=-1.0)
    rng = np.random.default_rng(0)
    for _ in range(5):
        q, qd, ref = rng.normal(size=2), rng.normal(size=2), rng.normal(size=(3, 2))
        lam = np.array([5.0, 4.0])
        e, ed = ref[0] - q, ref[1] - qd
        vr, ar, s = ref[1] + lam * e, ref[2] + lam * ed, ed + lam * e
        want = arm_mass_matrix(q, nominal) @ ar + arm_coriolis_matrix(q, qd, nominal) @ vr
        want = -(want + np.array([3.0, 2.0]) * np.clip(s / np.array([0.05, 0.1]), -1, 1))
        out, out_py = np.empty(2), np.empty(2)
        smc_stage(p, q, qd, ref, out)
        smc_stage.py_func(p, q, qd, ref, out_py)
        np.testing.assert_allclose(out, want, rtol=1e-12, atol=1e-12)
        assert np.array_equal(out, out_py)


def test_smc_with_the_bound_stays_in_its_boundary_layer():
    """Square disturbance of ±1 N·m (Section 5), exact model: K = 3 > sup|Δ| = 1."""
    lam, phi = 5.0, 0.05
    dist = make_disturbance({"type": "square", "amplitude": 1.0, "period": 2 * math.pi}, 2)

    def smc(k):
        def factory(m):
            p = make_smc(P, lam, k, phi)
            return lambda q, qd, r, u: smc_stage(p, q, qd, r, u)
        return factory

    _, e, ed = _closed_loop(1e-3, smc(3.0), T=12.0, dist=dist)
    s = ed + lam * e
    assert np.max(np.abs(s)) <= phi and np.max(np.abs(e)) <= phi / lam
    _, e0, _ = _closed_loop(1e-3, smc(0.0), T=12.0, dist=dist)  # without the switching term
    assert np.max(np.abs(e0)) > 3 * np.max(np.abs(e))


def test_smc_boundary_layer_uses_each_joints_own_phi() -> None:
    nominal = ArmParams()
    lam, k, phi = np.array([5.0, 4.0]), np.array([3.0, 2.0]), np.array([0.05, 0.8])
    p = make_smc(nominal, lam, k, phi)
    rng = np.random.default_rng(4)
    for s_want in ([0.02, 0.4], [-0.03, -0.6], [0.01, 0.2]):  # inside both layers: sat(S/Φ) = S/Φ
        q, qd, ref = rng.normal(size=2), rng.normal(size=2), rng.normal(size=(3, 2))
        e = ref[0] - q
        ref[1] = qd + np.array(s_want) - lam * e  # so that S = ė + λe is s_want
        ed = ref[1] - qd
        vr, ar, s = ref[1] + lam * e, ref[2] + lam * ed, ed + lam * e
        np.testing.assert_allclose(s, s_want, atol=1e-12)
        want = arm_mass_matrix(q, nominal) @ ar + arm_coriolis_matrix(q, qd, nominal) @ vr + k * s / phi
        out = np.empty(2)
        smc_stage(p, q, qd, ref, out)
        np.testing.assert_allclose(out, want, rtol=1e-12, atol=1e-12)
        interpreted(smc_stage)(p, q, qd, ref, out)
        np.testing.assert_allclose(out, want, rtol=1e-12, atol=1e-12)
