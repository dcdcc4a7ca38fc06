"""Tests for the planted bugs that slipped through (issue 20 item 8; docs/testing.md, "Planted bugs").

Each test here was seen to fail with its bug planted by hand, then pass with the bug reverted:

1. two white-noise terms sharing one random stream (``sim/disturbances.py``);
2. SMC's boundary layer of joint 2 using joint 1's Φ (``controllers/baselines_math.py``);
3. the controller-period advance by dt instead of the update's length (``sim/chain.py``), a second test;
4. the event step one step late (``sim/chain.py::apply_events``, ``<=`` → ``<``), a second test;
5. Table 1's choices 3 and 4 swapped (``controllers/nussbaum.py``), told apart by a run from ζ0 where
   the even N3 differs on both sides (from ζ0 = 0 the two runs are the same, bit for bit).
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import ClassVar

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import Controller, ControllerStages
from fuzzy_mujoco.controllers.baselines_math import make_smc, smc_stage
from fuzzy_mujoco.controllers.fuzzy_terms import Vec
from fuzzy_mujoco.jit import interpreted, stage
from fuzzy_mujoco.paper.nussbaum_functions import N3
from fuzzy_mujoco.plants.arm import ArmParams, arm_coriolis_matrix, arm_mass_matrix
from fuzzy_mujoco.plants.unmodelled import event_schedule, model_from_config
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim.disturbances import disturbance_sum, make_disturbance
from fuzzy_mujoco.sim.engine import run


def _white_sum(terms: list[dict], n: int = 4000) -> np.ndarray:
    p = make_disturbance(terms, 2, seed=11)
    f, out, d = interpreted(disturbance_sum), np.empty(2), np.empty((n, 2))
    for k in range(n):
        f(p, k * 1e-3, out)
        d[k] = out
    return d


@pytest.mark.parametrize("stds,want", [((1.0, 1.0), math.sqrt(2.0)), ((1.0, 2.0), math.sqrt(5.0))])
def test_white_terms_are_independent_streams_their_variances_add(stds, want) -> None:
    d = _white_sum([{"type": "white", "std": s} for s in stds])
    # independent: var = Σ std² (√2 ≈ 1.41, √5 ≈ 2.24); one shared stream would give Σ std (2, 3)
    np.testing.assert_allclose(d.std(axis=0), want, rtol=0.05)  # 4000 draws: std error ≈ 1.1%
    assert abs(np.corrcoef(d[:, 0], d[:, 1])[0, 1]) < 0.06  # and the two channels are independent too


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


def test_an_event_is_written_at_the_start_of_its_step_not_before_not_after() -> None:
    cfg = load_config(overrides=["sim.duration=1.0", "events=[{t: 0.5, set: {plant.payload.mass: 1.0}}]"], notices=[])
    model = model_from_config(cfg["plant"], cfg["events"], cfg["sim"]["timestep"], cfg["sim"]["integrator"])
    events = [{"t": t, "set": {"plant.payload.mass": m}} for t, m in ((0.15, 1.0), (0.1505, 2.0), (0.0, 3.0))]
    sched = event_schedule(events, model, 1e-3, duration=1.0)
    assert [(e[0], e[3]) for e in sched] == [(0, 3.0), (150, 1.0), (151, 2.0)]  # step ceil(t/h)
    steps = np.array([e[0] for e in sched], np.int64)
    values = np.array([e[3] for e in sched])
    view = np.zeros(1)
    ep = C.EventParams(steps, np.zeros(3, np.int64), np.zeros(3, np.int64), values, np.zeros(1, np.int64), (view,))
    seen = []
    for k in range(200):
        interpreted(C.apply_events)(ep, k)
        seen.append(view[0])  # what step k's controller and mj_step see
    want = np.where(np.arange(200) < 150, 3.0, np.where(np.arange(200) < 151, 1.0, 2.0))
    np.testing.assert_array_equal(seen, want)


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
