"""The signal chain and its loop: reference → sensor → controller → actuator → disturbance → plant → mj_step.

:func:`run_chain` is the only caller of ``mj_step``. Per physics step k (time t_k = ``mjData.time``):

0. the parameter changes scheduled for step k (``events``: ``events:`` of the config, written into the
   compiled model; a no-op stage without events);
1. x from ``qpos``/``qvel`` (the plant's ``STATE_LAYOUT``); y_d and its derivatives (``reference``);
   e, ė, S (eq. 7), v (eq. 27) of the TRUE state (:func:`track`), which are recorded and scored;
2. every ``every`` steps (1: each step; ``controller.period``) the controller samples: the sensed state
   (``sensor``) and its e, ė, S, v (``sig``), then ``torque``: u and its diagnostics from those samples;
   in between u and the samples are held (zero-order hold). Without sensor effects and with
   ``every == 1`` the controller's signals are the true ones (``LoopParams.sample == 0``: one array, no
   second :func:`track`, so the paper's runs cost what they did);
3. the run stops as diverged if u or a diagnostic is not finite, or |u| > :data:`U_MAX` without a torque
   limit (nothing is written for step k);
4. ``actuator`` (clip to ``sim.torque_limit``), ``disturbance`` d(t), the plant's ``forces`` (``ctrl``,
   ``qfrc_applied``, held over the step), the row is recorded, ``mj_step`` once, and after the last step
   of a controller update its ``advance`` by the update's length, from the signals it sampled (so the
   adaptive state advances exactly once per update, by ``every · dt``);
5. the run stops as diverged if MuJoCo flagged a huge ctrl or q̈ (it resets mjData), or the new state
   is not finite or leaves ``sim.divergence_bound``.

Every stage is a function over named tuples (parameters, state, scratch), passed in as an argument: numba
compiles one specialisation of the loop per distinct set of stages and caches it on disk. The same
source runs interpreted (:func:`fuzzy_mujoco.jit.interpreted`). The loop writes rows into buffers of one
chunk and returns to Python after each chunk.
"""

from __future__ import annotations

import hashlib
import math
import types as pytypes
from collections import namedtuple

from numba.core.dispatcher import Dispatcher

from fuzzy_mujoco.cfuncs import call_c_pp
from fuzzy_mujoco.jit import call_void_pp, helper, kernel, stabilise, stage
from fuzzy_mujoco.paper.filtered_error import track

U_MAX = 1.0e9
"""|u| beyond this ends the run before MuJoCo sees it: MuJoCo resets mjData (and prints a warning) for a
ctrl above its mjMAXVAL = 1e10, so the run could not go on meaningfully anyway (N·m or plant units)."""

RC_OK, RC_BAD_OUTPUT, RC_HUGE_U, RC_BAD_STATE, RC_BOUND, RC_MJ_WARNING = range(6)
"""Return codes of :func:`run_chain`."""

Chain = namedtuple("Chain", "events reference sensor torque advance actuator disturbance forces step")
"""The stage functions of one run."""
ChainParams = namedtuple("ChainParams", "events reference sensor tracker controller actuator disturbance plant loop")
"""The parameters of each stage (named tuples)."""
LoopParams = namedtuple(
    "LoopParams",
    "fn m_addr d_addr qpos qvel ctrl qfrc tview warn w_ctrl w_qacc xsrc xidx dt bound every sample limited",
)
"""MuJoCo's addresses and views, the state layout, dt (s), the divergence bound, the controller period
(in steps), ``sample`` (0: the controller reads the true signals, ``Scratch.sig`` is ``Scratch.sigt``;
1: it samples the sensor every ``every`` steps) and ``limited`` (a torque limit is set: a huge command
is clipped, not an error)."""
Scratch = namedtuple("Scratch", "x xs xn yd sig sigt u ua d diag")
"""Per-step vectors: true, sensed and next state, y_d derivatives, the controller's (sampled) and the
true signals, commanded and applied u, d, diagnostics."""
Buffers = namedtuple("Buffers", "t x e e_dot S v y yd u d u_cmd diag")
"""One chunk of recorded rows; names are the series keys (``u_cmd`` only with a torque limit)."""
IdealSensorParams = namedtuple("IdealSensorParams", "nx")
NoEvents = namedtuple("NoEvents", "n")
EventParams = namedtuple("EventParams", "steps fields idx values cursor views")
"""The schedule of :func:`fuzzy_mujoco.plants.unmodelled.event_arrays`, its cursor int64 (1,) and the
model's views (:func:`fuzzy_mujoco.plants.unmodelled.event_views`)."""


@stage
def no_events(ep, k):
    """No parameter changes (a config without ``events``)."""


@stage
def apply_events(ep, k):
    """Write every scheduled change with step <= k not yet applied into the compiled model (no recompile:
    MuJoCo recomputes inertia, passive forces and friction rows from these fields at every step)."""
    c = ep.cursor[0]
    while c < ep.steps.shape[0] and ep.steps[c] <= k:
        ep.views[ep.fields[c]][ep.idx[c]] = ep.values[c]
        c += 1
    ep.cursor[0] = c


@stage
def ideal_sensor(sp, x, xs):
    """The controller sees the true state (no ``sensor.*`` effect; with one, :func:`fuzzy_mujoco.sim.sensors.sense`)."""
    for j in range(sp.nx):
        xs[j] = x[j]


@stage
def clip_actuator(ap, u, ua):
    """u applied = u commanded, clipped to ±limit when ``sim.torque_limit`` is set (the controller is not told)."""
    for i in range(u.shape[0]):
        ua[i] = min(max(u[i], -ap.limit[i]), ap.limit[i]) if ap.use_limit else u[i]


@stage
def mj_step_stage(fn, m, d):
    """``mj_step(m, d)`` through its C address (a direct call compiled, ctypes interpreted)."""
    call_c_pp(fn, m, d)


@helper
def read_state(lp, x):
    """x_j = qpos[idx_j] or qvel[idx_j] (the plant's STATE_LAYOUT)."""
    for j in range(x.shape[0]):
        x[j] = lp.qpos[lp.xidx[j]] if lp.xsrc[j] == 0 else lp.qvel[lp.xidx[j]]


@helper
def check_outputs(u, diag, use_limit):
    """-1: u not finite; j >= 0: diagnostic entry j not finite; -2: |u| > U_MAX (no limit); -3: fine."""
    for i in range(u.shape[0]):
        if not math.isfinite(u[i]):
            return -1
    for j in range(diag.shape[0]):
        if not math.isfinite(diag[j]):
            return j
    if not use_limit:
        for i in range(u.shape[0]):
            if abs(u[i]) > U_MAX:
                return -2
    return -3


@helper
def record(tp, scr, buf, r, t, use_limit):
    """Row r of the chunk: t, x, e, ė, S, v (true), y, y_d, u (applied), d, u_cmd, diagnostics and, when
    ``buf.diag`` has p more columns than the controller's diagnostics, the sensed e (``e_sensed``)."""
    nx, p = tp.nx, tp.p
    sig = scr.sigt
    buf.t[r] = t
    for j in range(nx):
        buf.x[r, j] = scr.x[j]
    for i in range(p):
        buf.e[r, i] = sig[nx + i]
        buf.e_dot[r, i] = sig[nx + p + i]
        buf.S[r, i] = sig[nx + 2 * p + i]
        buf.v[r, i] = sig[nx + 3 * p + i]
        buf.y[r, i] = scr.x[tp.xoff[i]]
        buf.yd[r, i] = scr.yd[0, i]
        buf.u[r, i] = scr.ua[i]
        buf.d[r, i] = scr.d[i]
        if use_limit:
            buf.u_cmd[r, i] = scr.u[i]
    nd = scr.diag.shape[0]
    for j in range(nd):
        buf.diag[r, j] = scr.diag[j]
    if buf.diag.shape[1] > nd:
        for i in range(p):
            buf.diag[r, nd + i] = scr.sig[nx + i]


@helper
def check_state(lp, xn, bound):
    """After a step: (RC_MJ_WARNING | RC_BAD_STATE | RC_BOUND | RC_OK, index of the largest |x_j|)."""
    if lp.warn[lp.w_ctrl] != 0 or lp.warn[lp.w_qacc] != 0:
        return RC_MJ_WARNING, 0
    read_state(lp, xn)
    big = -1.0
    jbig = 0
    for j in range(xn.shape[0]):
        if not math.isfinite(xn[j]):
            return RC_BAD_STATE, 0
        if abs(xn[j]) > big:
            big = abs(xn[j])
            jbig = j
    if big > bound:
        return RC_BOUND, jbig
    return RC_OK, 0


@kernel
def run_chain(chain, prm, cstate, scr, buf, lo, hi):
    """Steps lo..hi-1 of the closed loop into rows 0..hi-lo-1 of ``buf``; returns (k, code, info).

    ``k`` is the number of steps done in total. Codes: RC_OK; RC_BAD_OUTPUT (info -1: u, j >= 0:
    diagnostic entry j, non-finite at the start of step k; nothing written for it); RC_HUGE_U;
    RC_MJ_WARNING, RC_BAD_STATE, RC_BOUND (info: index of the largest |x_j|) after step k-1.
    """
    lp = prm.loop
    use_limit = prm.actuator.use_limit
    every = lp.every
    for k in range(lo, hi):
        chain.events(prm.events, k)
        t = lp.tview[0]
        read_state(lp, scr.x)
        chain.reference(prm.reference, t, scr.yd)
        track(prm.tracker, scr.x, scr.yd, scr.sigt)
        if every == 1 or k % every == 0:
            if lp.sample != 0:
                chain.sensor(prm.sensor, scr.x, scr.xs)
                track(prm.tracker, scr.xs, scr.yd, scr.sig)
            chain.torque(prm.controller, cstate, t, scr.sig, scr.u, scr.diag)
            bad = check_outputs(scr.u, scr.diag, lp.limited)
            if bad == -2:
                return k, RC_HUGE_U, 0
            if bad != -3:
                return k, RC_BAD_OUTPUT, bad
        chain.actuator(prm.actuator, scr.u, scr.ua)
        chain.disturbance(prm.disturbance, t, scr.d)
        chain.forces(prm.plant, scr.x, scr.ua, scr.d, lp.ctrl, lp.qfrc)
        record(prm.tracker, scr, buf, k - lo, t, use_limit)
        chain.step(lp.fn, lp.m_addr, lp.d_addr)
        if every == 1 or (k + 1) % every == 0:
            chain.advance(prm.controller, cstate, scr.sig, lp.dt * every)
        rc, info = check_state(lp, scr.xn, lp.bound)
        if rc != RC_OK:
            return k + 1, rc, info
    return hi, RC_OK, 0


@kernel
def mj_step_loop(fn, m_addr, d_addr, n):
    """The compiled floor: ``n`` calls of ``mj_step`` and nothing else."""
    for _ in range(n):
        call_void_pp(fn, m_addr, d_addr)


_LOOPS: dict[str, object] = {}
_BY_IDS: dict[tuple[int, ...], tuple[tuple, object, str]] = {}
"""The loop of a set of stage objects by their ids (a later run's lookup without building the key's text):
(stages, loop, key); each entry holds its stages, so no id is reused while it stands, and answers only
while ``_LOOPS[key]`` is that loop."""


def compiled_loop(chain: Chain):
    """The compiled :func:`run_chain` for this set of stages, with its own disk cache.

    numba keeps one cache index per function, and it unpickles the whole index (every specialisation's
    stage types, so every plugin module they name) to look one up. A loop per stage set, named after a
    hash of the stages' cache keys, keeps an uninstalled plugin's entry from breaking every other run, and
    a changed stage from ever finding stale code. Its cache is stale when a source file of this package or
    of a stage's package changes (:class:`fuzzy_mujoco.jit.SourceKeyedCache`).
    """
    ids = tuple(map(id, chain))
    seen = _BY_IDS.get(ids)
    if seen is not None and all(a is b for a, b in zip(seen[0], chain)) and _LOOPS.get(seen[2]) is seen[1]:
        return seen[1]  # these very stages (kept alive by the entry), and the loop _LOOPS still has for them
    for f in chain:
        if isinstance(f, Dispatcher) and not getattr(f, "_fm_stabilised", False):
            stabilise(f)  # once per dispatcher: it walks the stage's callees (~1 ms a run in a sweep)
            f._fm_stabilised = True  # type: ignore[attr-defined]
    key = "|".join(str(getattr(f, "_uuid", f)) for f in chain)
    loop = _LOOPS.get(key)
    if loop is None:
        f = run_chain.py_func
        g = pytypes.FunctionType(f.__code__, f.__globals__, f.__name__, f.__defaults__, f.__closure__)
        g.__qualname__ = "run_chain_" + hashlib.sha256(key.encode()).hexdigest()[:16]
        g.__doc__ = f.__doc__
        loop = _LOOPS[key] = kernel(g, draws_from=chain)  # its disk cache keyed by the stages' sources too
    _BY_IDS[ids] = (tuple(chain), loop, key)
    return loop


def interpreted_loop():
    """:func:`run_chain` run by CPython (the same source; its helpers interpreted too)."""
    from fuzzy_mujoco.jit import interpreted

    return interpreted(run_chain)
