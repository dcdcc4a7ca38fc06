"""Baseline control laws as pure functions: computed torque (the model-based oracle) and sliding mode.

Both use the tracking errors ``e = y_d − q`` and ``ė = ẏ_d − q̇`` (rad, rad/s) of the joint angles
q = y and ``ref`` = rows (y_d, ẏ_d, ÿ_d) of the chain's reference stage.

Computed torque
---------------
``u = M(q)(ÿ_d + K_d ė + K_p e) + C(q, q̇)q̇ + g(q) − τ_passive(q, q̇)``, evaluated by MuJoCo's own inverse
dynamics: ``mj_inverse`` on the *true* model (the one being simulated, events included) with
``qacc = ÿ_d + K_d ė + K_p e`` gives ``qfrc_inverse``, the joint force that produces that acceleration
(it includes bias, passive damping and the friction-loss constraint force of the inverse model), and the
motor command is ``qfrc_inverse / gear`` (gear = ``plant.control_direction``). It knows the model
exactly but not the disturbance d, which enters through ``qfrc_applied``.
With exact feedback linearisation the error obeys ``ë + K_d ė + K_p e = 0`` in continuous time; what is
left in simulation is the discretisation. Two first-order effects limit it: MuJoCo's semi-implicit Euler
step (q̇ first, then q with the new q̇) leaves a position defect of about h²/2·q̈ per step, and u is
computed at t_k and held over the step (a zero-order hold) while M(q), C(q, q̇) and y_d move. On
y_d = sin t the tail RMS error (last 25 % of 20 s, K_p = 100, K_d = 20, x(0) of Example 1) is, measured:
1.26e-4 rad at h = 2 ms, 6.29e-5 at 1 ms, 3.15e-5 at 0.5 ms (Euler and implicitfast alike): exactly
first order. RK4 gives 1.7e-5 / 3.2e-5 (joint 1 / 2) at 1 ms and still halves with h, because the held
u remains. So the figure measures the floor of the testbed, not of the law.

In the compiled loop, :func:`computed_torque_stage` calls ``mj_inverse`` through its C address
(:func:`mj_inverse_address`) on a scratch ``MjData`` whose ``qpos``, ``qvel``, ``qacc`` and
``qfrc_inverse`` arrays it writes and reads in place (no allocation, no Python).

Sliding mode (Slotine & Li, *Applied Nonlinear Control*, 1991, §7.2, §9.2)
-----------------------------------------------------------------------------
``S = ė + λ e``, reference velocity ``q̇_r = ẏ_d + λ e``, ``q̈_r = ÿ_d + λ ė``, and

    u = [M̂(q) q̈_r + Ĉ(q, q̇) q̇_r + K sat(S / Φ)] / gear,

with the nominal eq. (76) coefficients â1..â4 (the controller's model, which may differ from the plant),
gains K_i > 0 (N·m) and boundary-layer widths Φ_i > 0 (rad/s), sat = clip to [−1, 1]. With
``V = ½ SᵀMS`` and the skew symmetry of Ṁ − 2C, ``V̇ = Sᵀ(Δ − K sat(S/Φ))`` where

    Δ = (M − M̂) q̈_r + (C − Ĉ) q̇_r − d + τ_friction.

**Known bound needed:** if ``K_i ≥ sup_t |Δ_i(t)| + η_i`` (η_i > 0) over the operating region, every S_i
outside its layer decreases at a rate ≥ η_i / λ_max(M) and reaches |S_i| ≤ Φ_i in finite time; inside,
|S_i| stays of order Φ_i sup|Δ_i| / K_i, so |e_i| ≤ Φ_i / λ_i ultimately. For the Section 5 square
disturbance alone (|d_i| = 1 N·m, exact model) K_i > 1 suffices. A K below the bound is not stable in
this sense; the benchmark shows what happens then.
"""

from __future__ import annotations

from collections import namedtuple
from collections.abc import Sequence

import mujoco
import numpy as np

from fuzzy_mujoco.cfuncs import call_c_pp, mujoco_address
from fuzzy_mujoco.jit import stage as _stage
from fuzzy_mujoco.paper.arm_eq76 import C_eq76, M_eq76, g_eq76
from fuzzy_mujoco.plants.arm import ArmParams, arm_coefficients


def mj_inverse_address() -> int:
    """Address of the C function ``mj_inverse(const mjModel*, mjData*)`` of the loaded MuJoCo."""
    return mujoco_address("mj_inverse")


CTParams = namedtuple("CTParams", "fn m_addr d_addr qpos qvel qacc qfrc kp kd gear")
CTParams.__doc__ = """Parameters of :func:`computed_torque_stage`: the C address of mj_inverse, the model's
and the scratch data's addresses, the scratch arrays (views into its C memory), gains K_p (1/s²) and
K_d (1/s) per joint, and the gear (±1)."""


def make_computed_torque(
    model: mujoco.MjModel, kp: Sequence[float], kd: Sequence[float], gear: float = 1.0
) -> tuple[CTParams, mujoco.MjData]:
    """CTParams over a fresh scratch MjData; keep the returned MjData alive as long as the params."""
    scratch = mujoco.MjData(model)
    n = model.nv
    params = CTParams(
        mj_inverse_address(),
        model._address,
        scratch._address,
        scratch.qpos,
        scratch.qvel,
        scratch.qacc,
        scratch.qfrc_inverse,
        np.broadcast_to(np.asarray(kp, float), n).copy(),
        np.broadcast_to(np.asarray(kd, float), n).copy(),
        float(gear),
    )
    return params, scratch


@_stage
def computed_torque_stage(p, q, qd, ref, out):
    """Compiled computed torque: write u (nv,) into ``out`` from q, q̇ (nv,) and ref (≥ 3, nv)."""
    for i in range(q.shape[0]):
        p.qpos[i] = q[i]
        p.qvel[i] = qd[i]
        p.qacc[i] = ref[2, i] + p.kd[i] * (ref[1, i] - qd[i]) + p.kp[i] * (ref[0, i] - q[i])
    call_c_pp(p.fn, p.m_addr, p.d_addr)  # mj_inverse(m, scratch)
    for i in range(q.shape[0]):
        out[i] = p.qfrc[i] / p.gear


SMCParams = namedtuple("SMCParams", "a lam k phi gear")
SMCParams.__doc__ = """Parameters of :func:`smc_stage`: nominal â1..â4 (4,) of eq. (76) (kg·m²), λ (2,) (1/s),
K (2,) (N·m), Φ (2,) (rad/s), gear (±1)."""


def make_smc(
    nominal: ArmParams, lam: Sequence[float], k: Sequence[float], phi: Sequence[float], gear: float = 1.0
) -> SMCParams:
    """SMCParams from the controller's nominal arm parameters and its gains."""
    vec = [np.broadcast_to(np.asarray(v, float), 2).copy() for v in (lam, k, phi)]
    return SMCParams(np.array(arm_coefficients(nominal)), vec[0], vec[1], vec[2], float(gear))


@_stage
def smc_stage(p, q, qd, ref, out):
    """Sliding-mode command u (2,) of the module docstring for the two-link arm of eq. (76)."""
    m11, m12, m22 = M_eq76(p.a, q[1])
    c11, c12, c21, c22 = C_eq76(p.a, q[1], qd[0], qd[1])
    g1, g2 = g_eq76(p.a, q[1])
    e0, e1 = ref[0, 0] - q[0], ref[0, 1] - q[1]
    ed0, ed1 = ref[1, 0] - qd[0], ref[1, 1] - qd[1]
    vr0, vr1 = ref[1, 0] + p.lam[0] * e0, ref[1, 1] + p.lam[1] * e1
    ar0, ar1 = ref[2, 0] + p.lam[0] * ed0, ref[2, 1] + p.lam[1] * ed1
    # M̂(q) q̈_r + Ĉ(q, q̇) q̇_r + ĝ(q), eq. (76) on the nominal coefficients
    u0 = m11 * ar0 + m12 * ar1 + c11 * vr0 + c12 * vr1 + g1
    u1 = m12 * ar0 + m22 * ar1 + c21 * vr0 + c22 * vr1 + g2
    s0, s1 = ed0 + p.lam[0] * e0, ed1 + p.lam[1] * e1
    u0 += p.k[0] * min(1.0, max(-1.0, s0 / p.phi[0]))
    u1 += p.k[1] * min(1.0, max(-1.0, s1 / p.phi[1]))
    out[0] = u0 / p.gear
    out[1] = u1 / p.gear
