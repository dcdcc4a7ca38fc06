"""Compiled (numba) kernels of the closed loop: the same equations as the numpy reference, step by step.

One call of :func:`run_chunk` advances the loop of :func:`fuzzy_mujoco.sim.runner.simulate` over a range of
physics steps without returning to Python. Per step k, in the reference's order:

1. t = d.time and x from ``qpos``/``qvel``; e, ė, S (eq. 7), v (eq. 27), y_d (the Tracker);
2. u from the state at the start of the step: controller 1 (eq. 39), 2 (eq. 63) or 3 (eq. 67, Table 1),
   each fuzzy system θ_iᵀψ_i(z_i) with θ_i of Remark 3; diagnostics ‖θ_i‖, k0, ζ, N(ζ), ζ̇;
3. stop as diverged if u or a diagnostic is not finite (before anything is written);
4. write u and d(t) (arm: ``ctrl`` and ``qfrc_applied``; academic: ``qfrc_applied`` = F + c·G u + d,
   eq. 79), record row k, call ``mj_step`` once (through its C pointer), advance I_i (eq. 42), k0
   (Remark 9(b)) and ζ (eq. 69) once by explicit Euler;
5. stop as diverged if the new state is not finite or leaves the bound.

Active rules only
-----------------
With triangular sets at most two sets per input are non-zero, so ψ_i has at most 2^n non-zero entries
(:meth:`fuzzy_mujoco.paper.fuzzy_basis.FuzzyBasis.active_rules`, same order and same products). The PI law of eq. 42
(Remark 3) is θ = (I + γ1 S ψ)/c with c = 1 + γ1σ|S|, İ = γ0(Sψ - σ|S|θ). An inactive rule (ψ_j = 0) has
θ_j = I_j/c and İ_j = -σγ0|S| I_j/c, so one explicit Euler step multiplies every inactive I_j by the same
factor f = 1 - dt·γ0σ|S|/c. Each system therefore stores I = s·J with one shared scalar s: a step
multiplies s by f and rewrites only the active entries of J, exactly. ‖θ‖² needs Σ over all rules, so
Q = ‖J‖² is kept up to date from the active entries' changes and recomputed exactly every
:data:`RECOMPUTE_EVERY` steps (and when it drops by 100x, and whenever s is folded back into J), then

    ‖θ‖² = (s/c)² (Q - Σ_active J_j²) + Σ_active θ_j²,

whose rounding error is a few ulps of ‖θ‖². The cost per step grows with 2^n, not with the rule count.

Argument packing: integer and float parameters travel in two small arrays indexed by the ``IP_*`` and
``FP_*`` constants below (mirrored in :mod:`fuzzy_mujoco.sim.compiled`).
"""

from __future__ import annotations

import math

from llvmlite import ir
from numba import njit, types
from numba.core.options import DefaultOptions
from numba.extending import intrinsic

# The kernels never allocate, so numba's reference counting (an atomic increment and decrement per
# array argument of every call, ~40% of the controller's time when measured) is switched off, and the
# helpers are inlined by LLVM. Both options are numba target options; without them the code is the same,
# only slower.
_FAST = {k: v for k, v in (("_nrt", False),) if hasattr(DefaultOptions, k)}
kernel = njit(cache=True, nogil=True, error_model="numpy", **_FAST)
"""Decorator of the loop itself (error_model "numpy": x/0 gives inf or nan, never raises; nogil: a sink's
worker thread, e.g. rerun's, runs on the other core while a chunk is simulated)."""
helper = njit(cache=True, error_model="numpy", **_FAST,
              **({"forceinline": True} if hasattr(DefaultOptions, "forceinline") else {}))
"""Decorator of the helpers the loop calls every step."""

# ---- integer parameters (ip) -------------------------------------------------------------------------
(IP_PLANT, IP_CTRL, IP_P, IP_NX, IP_RMAX, IP_ROBUST, IP_K0_ADAPT, IP_DIST, IP_NFUN, IP_LIMIT,
 IP_WARN_CTRL, IP_WARN_QACC) = range(12)
IP_SIZE = 12
PLANT_ARM, PLANT_ACADEMIC = 0, 1
CTRL_DIRECT, CTRL_INDIRECT, CTRL_NUSSBAUM = 1, 2, 3
ROBUST_SIGN, ROBUST_TANH, ROBUST_SAT, ROBUST_ARCTAN, ROBUST_RATIO = range(5)
DIST_NONE, DIST_SQUARE, DIST_SINUSOID = range(3)
NUSSBAUM_CODES = {"N1": 0, "N2": 1, "N3": 2, "N4": 3, "N1s": 4, "N2s": 5, "N3s": 6, "N4s": 7}

# ---- float parameters (fp) ---------------------------------------------------------------------------
FP_DT, FP_BOUND, FP_CDIR, FP_ROBUST_K, FP_ROBUST_EPS, FP_U_SIGN, FP_RATE_SIGN, FP_ZETA_MAX = range(8)
FP_SIZE = 8

# ---- per fuzzy system (fz_sys rows) and per fuzzy input (fz_in rows) ---------------------------------
SYS_IN_OFF, SYS_N_IN, SYS_RULE_OFF, SYS_N_RULES = range(4)
IN_SRC, IN_NSETS = range(2)
# ---- per fuzzy system float state (fz_state rows) ----------------------------------------------------
ST_SCALE, ST_Q, ST_QMAX, ST_C, ST_S, ST_J2 = range(6)
ST_SIZE = 6

# ---- return codes ------------------------------------------------------------------------------------
RC_OK, RC_BAD_OUTPUT, RC_BAD_STATE, RC_BOUND, RC_MJ_WARNING = range(5)
# bits of RC_BAD_OUTPUT's info; the engine names the first one in the controller's diagnostics order
BAD_U, BAD_THETA, BAD_K0, BAD_ZETA, BAD_N, BAD_ZETA_DOT, BAD_U_HUGE = (1 << k for k in range(7))
U_MAX = 1.0e9  # mirrors fuzzy_mujoco.sim.runner.U_MAX

RECOMPUTE_EVERY = 1024
"""Steps between exact recomputations of Q = ‖J‖² (O(rules) each: negligible per step)."""
SCALE_LIMIT = 1e100
"""s is folded back into J (J ← s·J, s ← 1) when |s| leaves [1/SCALE_LIMIT, SCALE_LIMIT]."""


@intrinsic
def _call_void_pp(typingctx, fn, a, b):
    """Call the C function ``void fn(void*, void*)`` at address ``fn`` with pointers ``a``, ``b``.

    Addresses travel as plain integers, so compiled code holds no process-specific pointer and can be
    cached on disk (a ctypes function object would be a "dynamic global" that numba refuses to cache).
    """
    sig = types.void(types.intp, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        f, x, y = args
        vp = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [vp, vp])
        callee = builder.inttoptr(f, fnty.as_pointer())
        builder.call(callee, [builder.inttoptr(x, vp), builder.inttoptr(y, vp)])
        return context.get_dummy_value()

    return sig, codegen


@kernel
def mj_step_loop(fn, m_addr, d_addr, n):
    """The compiled floor: ``n`` calls of ``mj_step`` and nothing else."""
    for _ in range(n):
        _call_void_pp(fn, m_addr, d_addr)


# ---- pure scalar pieces (same expressions as the reference modules) ----------------------------------


@helper
def robust_value(kind, s, k, eps):
    """Sign(S) or a Remark 9(a) replacement (fuzzy_mujoco.paper.robust_terms.robust_function)."""
    if kind == ROBUST_SIGN:
        return float((s > 0.0) - (s < 0.0))
    if kind == ROBUST_TANH:
        return math.tanh(k * s)
    if kind == ROBUST_SAT:
        return max(-1.0, min(1.0, k * s))
    if kind == ROBUST_ARCTAN:
        return (2.0 / math.pi) * math.atan(k * s)
    return s / (eps + abs(s))


@helper
def _times_exp_sq(factor, zeta, zeta_max):
    if abs(zeta) <= zeta_max:
        ex = math.exp(zeta * zeta)
        if ex != math.inf:
            return factor * ex
    if factor != 0.0:
        return math.copysign(math.inf, factor)
    return math.inf


@helper
def nussbaum_value(code, zeta, zeta_max):
    """N1..N4, N1s..N4s of fuzzy_mujoco.paper.nussbaum_functions (codes of NUSSBAUM_CODES); nan for non-finite ζ."""
    if not math.isfinite(zeta):
        return math.nan
    if code == 0:
        return zeta * zeta * math.cos(zeta)
    if code == 1:
        return zeta * math.cos(math.sqrt(abs(zeta)))
    if code == 2:
        return _times_exp_sq(math.cos(0.5 * math.pi * zeta), zeta, zeta_max)
    if code == 3:
        u = math.log1p(abs(zeta))
        return u * math.cos(math.sqrt(u))
    if code == 4:
        return zeta * zeta * math.sin(zeta)
    if code == 5:
        return zeta * math.sin(math.sqrt(abs(zeta)))
    if code == 6:
        return _times_exp_sq(math.sin(0.5 * math.pi * zeta), zeta, zeta_max)
    u = math.log1p(abs(zeta))
    return u * math.sin(math.sqrt(u))


@helper
def disturbance_value(kind, t, amp, period, phase):
    """d_i(t) of fuzzy_mujoco.sim.references.Disturbance for one channel."""
    if kind == DIST_SQUARE:
        frac = (t / period + phase) % 1.0
        return amp if frac < 0.5 else -amp
    if kind == DIST_SINUSOID:
        return amp * math.sin(2.0 * math.pi * t / period + phase)
    return 0.0


@helper
def _power(w, k):
    # numpy's w**k: exact for k <= 2, pow() beyond.
    if k == 0:
        return 1.0
    if k == 1:
        return w
    if k == 2:
        return w * w
    return math.pow(w, k)


@helper
def observe(t, x, p, rmax, deg, xoff, C, Cr, ref, yd, sig, nx):
    """The Tracker (eq. 3-27): writes y_d^(k) into ``yd`` (rmax+1, p) and e, ė, S, v, y_d into ``sig``.

    ``sig`` layout: [x (nx) | e (p) | ė (p) | S (p) | v (p) | y_d (p) | u (p)].
    """
    for i in range(p):
        if i > 0 and ref[0, i] == ref[0, i - 1] and ref[1, i] == ref[1, i - 1] and ref[2, i] == ref[2, i - 1] \
                and ref[3, i] == ref[3, i - 1]:
            for k in range(rmax + 1):  # the same sinusoid as output i-1 (the paper's y_d1 = y_d2 = sin t)
                yd[k, i] = yd[k, i - 1]
            continue
        A, w, ph, off = ref[0, i], ref[1, i], ref[2, i], ref[3, i]
        arg = w * t + ph
        for k in range(rmax + 1):
            yd[k, i] = A * _power(w, k) * math.sin(arg + 0.5 * math.pi * k)
        yd[0, i] += off
    for j in range(nx):
        sig[j] = x[j]
    for i in range(p):
        r = deg[i]
        o = xoff[i]
        s = 0.0
        v = 0.0
        for j in range(r):
            Ej = yd[j, i] - x[o + j]
            s += C[i, j] * Ej
            v += Cr[i, j] * Ej
        sig[nx + i] = yd[0, i] - x[o]
        sig[nx + p + i] = (yd[1, i] - x[o + 1]) if r > 1 else 0.0
        sig[nx + 2 * p + i] = s
        sig[nx + 3 * p + i] = v + yd[r, i]
        sig[nx + 4 * p + i] = yd[0, i]


# ---- the fuzzy systems on their active rules ---------------------------------------------------------


@helper
def active_rules(i, sig, fz_sys, fz_in, centres, idx, val):
    """Rule indices and ψ values of system i's 2^n possibly non-zero rules (FuzzyBasis.active_rules)."""
    in_off = fz_sys[i, SYS_IN_OFF]
    n_in = fz_sys[i, SYS_N_IN]
    cnt = 1
    idx[i, 0] = 0
    val[i, 0] = 1.0
    for jj in range(n_in):
        j = in_off + jj
        n = fz_in[j, IN_NSETS]
        x = min(max(sig[fz_in[j, IN_SRC]], centres[j, 0]), centres[j, n - 1])  # shoulders
        # k = bisect_right(centres, x) - 1 clipped to [0, n-2], i.e. #{1 <= m <= n-2: c_m <= x}
        if n <= 16:
            k = 0
            for m in range(1, n - 1):
                k += centres[j, m] <= x  # no branch: the count is data-independent work
        else:
            a, b = 0, n
            while a < b:
                mid = (a + b) // 2
                if x < centres[j, mid]:
                    b = mid
                else:
                    a = mid + 1
            k = min(max(a - 1, 0), n - 2)
        c0 = centres[j, k]
        c1 = centres[j, k + 1]
        w = (c1 - x) / (c1 - c0)
        for q in range(cnt - 1, -1, -1):  # in place, back to front: entry q feeds 2q and 2q+1
            base = idx[i, q] * n + k
            v = val[i, q]
            idx[i, 2 * q] = base
            idx[i, 2 * q + 1] = base + 1
            val[i, 2 * q] = v * w
            val[i, 2 * q + 1] = v * (1.0 - w)
        cnt *= 2
    return cnt


@helper
def exact_q(i, J, fz_sys):
    """Q = ‖J_i‖², summed afresh."""
    off = fz_sys[i, SYS_RULE_OFF]
    q = 0.0
    for r in range(off, off + fz_sys[i, SYS_N_RULES]):
        q += J[r] * J[r]
    return q


@helper
def fuzzy_eval(i, S, sig, fz_sys, fz_in, centres, gains, J, st, idx, val, tha, iaa):
    """θ_iᵀψ_i(z_i) and ‖θ_i‖ (Remark 3) from the active rules.

    Keeps for :func:`fuzzy_advance`: θ and I = s·J of the active rules (``tha``, ``iaa``), c, S and
    Σ_active J² (``st``). Returns (θᵀψ, ‖θ‖, number of active rules).
    """
    cnt = active_rules(i, sig, fz_sys, fz_in, centres, idx, val)
    g1, sg = gains[i, 1], gains[i, 2]
    c = 1.0 + g1 * sg * abs(S)
    gS = g1 * S
    s = st[i, ST_SCALE]
    off = fz_sys[i, SYS_RULE_OFF]
    out = 0.0
    th2 = 0.0
    j2 = 0.0
    for q in range(cnt):
        Jr = J[off + idx[i, q]]
        Ia = s * Jr
        th = (Ia + gS * val[i, q]) / c
        iaa[i, q] = Ia
        tha[i, q] = th
        out += th * val[i, q]
        th2 += th * th
        j2 += Jr * Jr
    rest = st[i, ST_Q] - j2  # Σ of J² over the inactive rules
    if rest < 0.0:  # rounding of the running Q; the exact value is >= 0
        rest = 0.0
    sc = s / c
    st[i, ST_C] = c
    st[i, ST_S] = S
    st[i, ST_J2] = j2
    return out, math.sqrt(sc * sc * rest + th2), cnt


@helper
def fuzzy_advance(i, cnt, dt, fz_sys, gains, J, st, cnt_q, idx, val, tha, iaa):
    """One explicit Euler step of eq. 42 for system i: s ← s·f for all rules, active entries exactly."""
    g0, sg = gains[i, 0], gains[i, 2]
    S = st[i, ST_S]
    sgS = sg * abs(S)
    s_new = st[i, ST_SCALE] * (1.0 - dt * g0 * sgS / st[i, ST_C])
    off = fz_sys[i, SYS_RULE_OFF]
    if abs(s_new) >= 1.0 / SCALE_LIMIT and abs(s_new) <= SCALE_LIMIT:
        inv = 1.0 / s_new
        j2 = 0.0
        for q in range(cnt):
            Jn = (iaa[i, q] + dt * (g0 * (S * val[i, q] - sgS * tha[i, q]))) * inv
            J[off + idx[i, q]] = Jn
            j2 += Jn * Jn
        st[i, ST_SCALE] = s_new
        qv = st[i, ST_Q] + (j2 - st[i, ST_J2])
        cnt_q[i] += 1
        if cnt_q[i] < RECOMPUTE_EVERY and qv >= 0.01 * st[i, ST_QMAX]:
            st[i, ST_Q] = qv
            if qv > st[i, ST_QMAX]:
                st[i, ST_QMAX] = qv
            return
    else:
        # Fold s into J (inactive entries take their true value, 0 if f = 0), then write the active
        # entries unscaled.
        for q in range(cnt):
            iaa[i, q] = iaa[i, q] + dt * (g0 * (S * val[i, q] - sgS * tha[i, q]))
        for r in range(off, off + fz_sys[i, SYS_N_RULES]):
            J[r] *= s_new
        for q in range(cnt):
            J[off + idx[i, q]] = iaa[i, q]
        st[i, ST_SCALE] = 1.0
    qv = exact_q(i, J, fz_sys)
    st[i, ST_Q] = qv
    st[i, ST_QMAX] = qv
    cnt_q[i] = 0


@kernel
def run_chunk(lo, hi, fn, m_addr, d_addr, qpos, qvel, ctrl, qfrc, tview, warn,
              ip, fp, limit, xsrc, xidx, deg, xoff, C, Cr, ref, dist,
              fz_sys, fz_in, centres, gains, J, st, cnt_q,
              k1, k0, gamma2, D, zeta,
              idx, val, tha, iaa, cnt_a, sig, yd, u, B, rob, fz, thn, x, xn,
              b_t, b_x, b_e, b_ed, b_S, b_v, b_y, b_yd, b_u, b_d, b_ucmd, b_thn, b_k0, b_zeta, b_N, b_zd):
    """Steps lo..hi-1 of the closed loop; returns (rows recorded, return code, info).

    Return codes: RC_OK (all steps done); RC_BAD_OUTPUT (info: BAD_* bits of the non-finite outputs at
    the start of step ``rows``; nothing written for it); RC_BAD_STATE (the state after step rows-1 is
    not finite); RC_BOUND (info: index of the largest |x_j|, beyond ``FP_BOUND``); RC_MJ_WARNING (MuJoCo
    counted a huge ctrl or q̈ in step rows-1 and reset mjData; ``warn`` is ``mjData.warning.number``).
    With ``IP_LIMIT`` the applied u is clipped to ±``limit`` and the command recorded in ``b_ucmd``.
    ``zeta`` holds [ζ, ζ used by the last torque, N, ζ̇] for controller 3.
    """
    plant = ip[IP_PLANT]
    kind = ip[IP_CTRL]
    p = ip[IP_P]
    nx = ip[IP_NX]
    rmax = ip[IP_RMAX]
    rkind = ip[IP_ROBUST]
    k0_adapt = ip[IP_K0_ADAPT] != 0
    dkind = ip[IP_DIST]
    nfun = ip[IP_NFUN]
    use_limit = ip[IP_LIMIT] != 0
    w_ctrl, w_qacc = ip[IP_WARN_CTRL], ip[IP_WARN_QACC]
    dt = fp[FP_DT]
    bound = fp[FP_BOUND]
    cdir = fp[FP_CDIR]
    rk, reps = fp[FP_ROBUST_K], fp[FP_ROBUST_EPS]
    u_sign, rate_sign, zeta_max = fp[FP_U_SIGN], fp[FP_RATE_SIGN], fp[FP_ZETA_MAX]
    u_off = nx + 5 * p
    s_off = nx + 2 * p
    for k in range(lo, hi):
        # 1. state and observation at the start of the step
        t = tview[0]
        for j in range(nx):
            x[j] = qpos[xidx[j]] if xsrc[j] == 0 else qvel[xidx[j]]
        observe(t, x, p, rmax, deg, xoff, C, Cr, ref, yd, sig, nx)
        # 2. u (eq. 39 / 63 / 67)
        for i in range(p):
            Si = sig[s_off + i]
            rob[i] = k1[i] * Si + k0[i] * robust_value(rkind, Si, rk, reps)
        if kind == CTRL_DIRECT:
            for i in range(p):
                fz[i], thn[i], cnt_a[i] = fuzzy_eval(i, sig[s_off + i], sig, fz_sys, fz_in, centres, gains,
                                                     J, st, idx, val, tha, iaa)
                u[i] = fz[i] + rob[i]
        else:
            if kind == CTRL_NUSSBAUM:
                N = nussbaum_value(nfun, zeta[0], zeta_max)
                gain = N * u_sign
            else:
                N = 0.0
                gain = 0.0
            later_ok = True
            for i in range(p - 1, -1, -1):  # u_p first (eq. 61); z̄_i reads the final u_j, j > i
                if later_ok:
                    fz[i], thn[i], cnt_a[i] = fuzzy_eval(i, sig[s_off + i], sig, fz_sys, fz_in, centres,
                                                         gains, J, st, idx, val, tha, iaa)
                    B[i] = fz[i] + rob[i]
                    u[i] = (D[i] if kind == CTRL_INDIRECT else gain) * B[i]
                else:
                    B[i] = math.nan
                    u[i] = math.nan
                    thn[i] = math.nan
                sig[u_off + i] = u[i]
                if not math.isfinite(u[i]):
                    later_ok = False
            if kind == CTRL_NUSSBAUM:
                sb = 0.0
                for i in range(p):
                    sb += sig[s_off + i] * B[i]
                zeta[1] = zeta[0]
                zeta[2] = N
                zeta[3] = rate_sign * sb
        # 3. non-finite outputs end the run before the step is written
        bad = 0
        for i in range(p):
            if not math.isfinite(u[i]):
                bad |= BAD_U
            if not math.isfinite(thn[i]):
                bad |= BAD_THETA
            if k0_adapt and not math.isfinite(k0[i]):
                bad |= BAD_K0
        if kind == CTRL_NUSSBAUM:
            if not math.isfinite(zeta[1]):
                bad |= BAD_ZETA
            if not math.isfinite(zeta[2]):
                bad |= BAD_N
            if not math.isfinite(zeta[3]):
                bad |= BAD_ZETA_DOT
        if bad == 0 and not use_limit:
            for i in range(p):
                if abs(u[i]) > U_MAX:
                    bad |= BAD_U_HUGE
        if bad != 0:
            return k, RC_BAD_OUTPUT, bad
        # 4. inputs (clipped by the actuators' torque limit), record, physics, adaptation
        if use_limit:
            for i in range(p):
                b_ucmd[k, i] = u[i]
                u[i] = min(max(u[i], -limit[i]), limit[i])
        for i in range(p):
            if i > 0 and dist[0, i] == dist[0, i - 1] and dist[1, i] == dist[1, i - 1] and dist[2, i] == dist[2, i - 1]:
                d_i = qfrc[i - 1]  # the same wave as channel i-1
            else:
                d_i = disturbance_value(dkind, t, dist[0, i], dist[1, i], dist[2, i])
            b_d[k, i] = d_i
            qfrc[i] = d_i
        if plant == PLANT_ARM:
            for i in range(p):
                ctrl[i] = u[i]
        else:  # academic, eq. 79: qfrc_applied = F(x) + c·G(x)u + d, held over the step
            x11, x12, x21, x22 = x[0], x[1], x[2], x[3]
            F0 = x21 - 0.3 * math.sin(x11 * x12) + x12 ** 2
            F1 = x22 ** 2 + x11 + x12 ** 2
            bb = 1.0 + x21 ** 2
            Gu0 = (3.0 + math.cos(x11)) * u[0] + bb * u[1]
            Gu1 = -1.0 * u[0] + bb * u[1]
            qfrc[0] = F0 + cdir * Gu0 + qfrc[0]
            qfrc[1] = F1 + cdir * Gu1 + qfrc[1]
        b_t[k] = t
        for j in range(nx):
            b_x[k, j] = x[j]
        for i in range(p):
            b_e[k, i] = sig[nx + i]
            b_ed[k, i] = sig[nx + p + i]
            b_S[k, i] = sig[s_off + i]
            b_v[k, i] = sig[nx + 3 * p + i]
            b_y[k, i] = x[xoff[i]]
            b_yd[k, i] = yd[0, i]
            b_u[k, i] = u[i]
            b_thn[k, i] = thn[i]
            if k0_adapt:
                b_k0[k, i] = k0[i]
        if kind == CTRL_NUSSBAUM:
            b_zeta[k] = zeta[1]
            b_N[k] = zeta[2]
            b_zd[k] = zeta[3]
        _call_void_pp(fn, m_addr, d_addr)
        for i in range(p):
            fuzzy_advance(i, cnt_a[i], dt, fz_sys, gains, J, st, cnt_q, idx, val, tha, iaa)
        if k0_adapt:
            for i in range(p):
                k0[i] = k0[i] + dt * gamma2[i] * abs(sig[s_off + i])
        if kind == CTRL_NUSSBAUM:
            zeta[0] = zeta[0] + dt * zeta[3]
        # 5. MuJoCo's own verdict (it resets mjData on a huge ctrl or q̈), then the new state
        if warn[w_ctrl] != 0 or warn[w_qacc] != 0:
            return k + 1, RC_MJ_WARNING, 0
        finite = True
        big = -1.0
        jbig = 0
        for j in range(nx):
            xn[j] = qpos[xidx[j]] if xsrc[j] == 0 else qvel[xidx[j]]
            if not math.isfinite(xn[j]):
                finite = False
            elif abs(xn[j]) > big:
                big = abs(xn[j])
                jbig = j
        if not finite:
            return k + 1, RC_BAD_STATE, 0
        if big > bound:
            return k + 1, RC_BOUND, jbig
    return hi, RC_OK, 0
