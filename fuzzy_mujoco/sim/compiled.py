"""The compiled engine: the runner's loop in numba, for the built-in controllers and plants.

:func:`run` is the dispatcher: it runs a config through :func:`simulate_compiled` when
:func:`unsupported_reason` finds nothing against it, and through the readable numpy reference
:func:`fuzzy_mujoco.sim.runner.simulate` otherwise. Both return the same :class:`~fuzzy_mujoco.sim.runner.RunResult`:
same series keys, shapes and (to rounding) values, same metrics, same statuses and messages.

Supported (everything else, e.g. a third-party controller plugin, gaussian sets or a plant registered
by a user, runs through the reference loop unchanged, only slower):

- plants ``arm`` (:class:`~fuzzy_mujoco.plants.plant.ArmPlant`) and ``academic``
  (:class:`~fuzzy_mujoco.plants.academic.AcademicPlant`), any integrator;
- controllers ``direct`` (eq. 39), ``indirect`` (eq. 63) and ``nussbaum`` (eq. 67-69, Table 1, every
  function of :mod:`fuzzy_mujoco.paper.nussbaum_functions`), with every robust term of Remark 9(a), adaptive k0
  (Remark 9(b)), any fuzzy inputs and any number of triangular sets per input;
- the sinusoid reference and the ``none``, ``square`` and ``sinusoid`` disturbances.

What differs from the reference, by design: the stop flag (SIGINT/SIGTERM) is looked at between chunks
of ``chunk`` steps (a signal handler cannot run inside compiled code), so an interrupted run ends at a
chunk boundary; a flag already set when a chunk starts stops the run after one step, as the reference
does. The controller objects of the :class:`~fuzzy_mujoco.sim.experiment.Experiment` receive the final
adaptive state (I_i, k0, ζ) when the run ends.

Cost: the first call in a fresh install compiles the kernels (a few seconds, see ``scripts/bench.py``);
numba caches the machine code on disk (``__pycache__`` beside this package, or ``NUMBA_CACHE_DIR``),
so later processes load it in well under a second.
"""

from __future__ import annotations

import ctypes
import glob
import os
import time
from dataclasses import dataclass
from typing import Any, Callable, Mapping

import mujoco
import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim.experiment import Experiment
from fuzzy_mujoco.io.metrics import compute_metrics
from fuzzy_mujoco.sim.runner import Recorder, RunResult, StopFlag, huge_u_message, plant_metrics, simulate

ENGINES = ("auto", "reference", "compiled")

# Diagnostics the kernel computes, by key, with the bit it reports when the value is not finite.
_DIAG_KEYS = ("theta_norm", "k0", "zeta", "N", "zeta_dot")
_ROBUST = ("sign", "tanh", "sat", "arctan", "ratio")
_DIST = ("none", "square", "sinusoid")
_SIGNALS = ("x", "e", "e_dot", "S", "v", "yd", "u")  # the kernel's signal vector, in this order

# The config keys whose meaning the kernel reproduces. A key added later (a new option of the runner or of
# a controller) makes the config unsupported, so it runs on the reference until the kernel learns it.
_FUZZY_KEYS = {"type", "lambda", "k1", "k0", "robust", "k0_adaptive", "adaptation", "fuzzy"}
_CONTROLLER_KEYS = {"direct": _FUZZY_KEYS, "indirect": _FUZZY_KEYS | {"D", "zbar"},
                    "nussbaum": _FUZZY_KEYS | {"zbar", "nussbaum"}}
_SECTION_KEYS = {
    "": {"plant", "sim", "reference", "disturbance", "controller", "output"},
    "plant": {"type", "control_direction", "x0", "params"},
    "sim": {"duration", "timestep", "integrator", "divergence_bound", "torque_limit", "engine"},
    "reference": {"type", "amplitude", "frequency", "phase", "offset"},
    "disturbance": {"type", "amplitude", "period", "phase"},
    "controller.robust": {"type", "k", "eps"},
    "controller.k0_adaptive": {"enabled", "gamma2"},
    "controller.adaptation": {"gamma0", "gamma1", "sigma", "theta0"},
    "controller.fuzzy": {"inputs", "universe", "universes"},
    "controller.nussbaum": {"choice", "function", "zeta0"},
}


def _unknown_key(cfg: Mapping[str, Any]) -> str | None:
    """The first config key (dotted) that the kernel does not know, or None."""
    c = cfg["controller"]
    sections = [("controller", c, _CONTROLLER_KEYS[c["type"]])]
    for name, known in _SECTION_KEYS.items():
        tree = cfg
        for part in name.split(".") if name else ():
            tree = tree.get(part) if isinstance(tree, Mapping) else None
        if isinstance(tree, Mapping):
            sections.append((name, tree, known))
    for name, tree, known in sections:
        extra = sorted(set(tree) - known)
        if extra:
            return f"{name}.{extra[0]}" if name else extra[0]
    return None

_kernels = None  # the module, imported on first use (importing numba costs ~0.3 s)


def _load_kernels():
    global _kernels
    if _kernels is None:
        from fuzzy_mujoco.sim import kernels

        _kernels = kernels
    return _kernels


# ---- MuJoCo's C entry points -------------------------------------------------------------------------

_MJ_STEP: int | None = None
_TIME_OFFSET: int | None = None


def mj_step_address() -> int:
    """Address of the C function ``mj_step`` of the loaded MuJoCo library."""
    global _MJ_STEP
    if _MJ_STEP is None:
        libs = sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco.so*")))
        libs += sorted(glob.glob(os.path.join(os.path.dirname(mujoco.__file__), "libmujoco*.dylib")))
        if not libs:
            raise OSError(f"no libmujoco.so* beside {mujoco.__file__}")
        lib = ctypes.CDLL(libs[0])
        _MJ_STEP = ctypes.cast(lib.mj_step, ctypes.c_void_p).value
    return _MJ_STEP


def time_view(data: mujoco.MjData) -> np.ndarray:
    """A (1,) float64 array aliasing ``data.time`` in the C struct.

    The bindings expose ``time`` as a plain property, but the loop must read it each step as the
    reference does (MuJoCo resets it to 0 when it auto-resets an unstable simulation). Its offset in
    ``mjData`` is found once by writing two marker values through the property and locating them.
    """
    global _TIME_OFFSET
    base = data._address
    saved = data.time
    try:
        if _TIME_OFFSET is None:
            marks = (1.2345678912345679e-77, -9.876543210987654e-99)
            data.time = marks[0]
            for off in range(0, 1 << 22, 8):  # stops at the field, which lies inside the struct
                if ctypes.c_double.from_address(base + off).value == marks[0]:
                    data.time = marks[1]
                    if ctypes.c_double.from_address(base + off).value == marks[1]:
                        _TIME_OFFSET = off
                        break
                    data.time = marks[0]
            if _TIME_OFFSET is None:
                raise OSError("mjData.time not found in the struct")
        view = np.ctypeslib.as_array((ctypes.c_double * 1).from_address(base + _TIME_OFFSET))
        data.time = 0.5
        ok = view[0] == 0.5
    finally:
        data.time = saved
    if not ok:
        raise OSError("mjData.time is not where it was found before")
    return view


# ---- what the compiled path covers -------------------------------------------------------------------


def _builtin_classes() -> tuple[dict[str, type], dict[str, type]]:
    from fuzzy_mujoco.plants.academic import AcademicPlant
    from fuzzy_mujoco.controllers.direct import DirectController
    from fuzzy_mujoco.controllers.indirect import IndirectController
    from fuzzy_mujoco.controllers.nussbaum import NussbaumController
    from fuzzy_mujoco.plants.plant import ArmPlant

    return ({"arm": ArmPlant, "academic": AcademicPlant},
            {"direct": DirectController, "indirect": IndirectController, "nussbaum": NussbaumController})


def unsupported_reason(cfg: Mapping[str, Any], experiment: Experiment | None = None) -> str | None:
    """Why the compiled engine cannot run this config (None when it can).

    Parameters
    ----------
    cfg
        A resolved config.
    experiment
        The objects the run would use; built-in classes are required, not subclasses (a subclass may
        change the equations the kernel hard-codes).
    """
    try:
        import numba  # noqa: F401
    except ImportError:
        return "numba is not installed (pip install numba)"
    plants, ctrls = _builtin_classes()
    ptype, ctype = cfg["plant"]["type"], cfg["controller"]["type"]
    from fuzzy_mujoco.controllers import get_controller_class
    from fuzzy_mujoco.plants.plant import get_plant_class

    if ptype not in plants or get_plant_class(ptype) is not plants[ptype]:
        return f"plant {ptype!r} is not a built-in plant (arm, academic)"
    if ctype not in ctrls or get_controller_class(ctype) is not ctrls[ctype]:
        return f"controller {ctype!r} is not a built-in fuzzy controller ({', '.join(ctrls)})"
    if experiment is not None:
        if type(experiment.plant) is not plants[ptype]:
            return f"experiment plant is a {type(experiment.plant).__name__}, not {plants[ptype].__name__}"
        if type(experiment.controller) is not ctrls[ctype]:
            return f"experiment controller is a {type(experiment.controller).__name__}, not {ctrls[ctype].__name__}"
        from fuzzy_mujoco.sim.experiment import Tracker
        from fuzzy_mujoco.sim.references import Disturbance, SinusoidReference

        if type(experiment.tracker) is not Tracker or type(experiment.tracker.reference) is not SinusoidReference:
            return "experiment tracker or reference is not the built-in Tracker / SinusoidReference"
        if type(experiment.disturbance) is not Disturbance:
            return f"experiment disturbance is a {type(experiment.disturbance).__name__}, not Disturbance"
    c = cfg["controller"]
    unknown = _unknown_key(cfg)
    if unknown is not None:
        return f"the key {unknown} is not handled by the compiled kernel"
    if c["robust"]["type"] not in _ROBUST:
        return f"robust term {c['robust']['type']!r}"
    for name, u in c["fuzzy"]["universes"].items():
        if u["kind"] != "triangular":
            return f"fuzzy input {name!r} has {u['kind']} sets (every rule is active; the reference is as fast)"
    if cfg["reference"]["type"] != "sinusoid":
        return f"reference {cfg['reference']['type']!r}"
    if cfg["disturbance"]["type"] not in _DIST:
        return f"disturbance {cfg['disturbance']['type']!r}"
    if ctype == "nussbaum" and c["nussbaum"]["function"] not in _load_kernels().NUSSBAUM_CODES:
        return f"Nussbaum function {c['nussbaum']['function']!r} is not compiled"
    return None


def supports(cfg: Mapping[str, Any], experiment: Experiment | None = None) -> bool:
    """Whether :func:`run` takes the compiled path for this config (see :func:`unsupported_reason`)."""
    return unsupported_reason(cfg, experiment) is None


# ---- packing an Experiment into arrays ---------------------------------------------------------------


@dataclass
class _Packed:
    args: tuple  # run_chunk's arguments after lo, hi
    diag_keys: list[str]  # diagnostics recorded, in the controller's order
    diag_bits: dict[str, int]
    J: np.ndarray
    st: np.ndarray
    k0: np.ndarray
    zeta: np.ndarray
    rule_off: list[int]
    n_rules: list[int]


def _nussbaum_code(fn: Callable[[float], float]) -> int:
    from fuzzy_mujoco.paper.nussbaum_functions import NUSSBAUM_FUNCTIONS

    K = _load_kernels()
    for name, f in NUSSBAUM_FUNCTIONS.items():
        if f is fn:
            return K.NUSSBAUM_CODES[name]
    raise ValueError(f"Nussbaum function {fn!r} is not one of fuzzy_mujoco.paper.nussbaum_functions.NUSSBAUM_FUNCTIONS")


def _pack(cfg: Mapping[str, Any], exp: Experiment, rec: Recorder) -> _Packed:
    K = _load_kernels()
    info, ctrl, plant, tr = exp.info, exp.controller, exp.plant, exp.tracker
    p, nx = info.p, len(info.state_names)
    ctype = cfg["controller"]["type"]
    ccfg = ctrl.cfg
    m, d = plant.model, plant.data

    ip = np.zeros(K.IP_SIZE, np.int64)
    fp = np.zeros(K.FP_SIZE, np.float64)
    ip[K.IP_PLANT] = K.PLANT_ARM if cfg["plant"]["type"] == "arm" else K.PLANT_ACADEMIC
    ip[K.IP_CTRL] = {"direct": K.CTRL_DIRECT, "indirect": K.CTRL_INDIRECT, "nussbaum": K.CTRL_NUSSBAUM}[ctype]
    ip[K.IP_P], ip[K.IP_NX], ip[K.IP_RMAX] = p, nx, tr.rmax
    ip[K.IP_ROBUST] = _ROBUST.index(ccfg["robust"]["type"])
    ip[K.IP_K0_ADAPT] = int(ctrl.k0_adaptive)
    ip[K.IP_DIST] = _DIST.index(exp.disturbance.kind)
    fp[K.FP_DT] = float(cfg["sim"]["timestep"])
    fp[K.FP_BOUND] = float(cfg["sim"]["divergence_bound"])
    fp[K.FP_CDIR] = float(getattr(plant, "control_direction", 1))
    fp[K.FP_ROBUST_K] = float(ccfg["robust"]["k"])
    fp[K.FP_ROBUST_EPS] = float(ccfg["robust"]["eps"])
    ip[K.IP_WARN_CTRL] = int(mujoco.mjtWarning.mjWARN_BADCTRL)
    ip[K.IP_WARN_QACC] = int(mujoco.mjtWarning.mjWARN_BADQACC)
    limit = cfg["sim"].get("torque_limit")
    ip[K.IP_LIMIT] = int(limit is not None)
    limit = np.asarray(limit if limit is not None else np.zeros(p), float).reshape(p)
    zeta = np.zeros(4)
    if ctype == "nussbaum":
        from fuzzy_mujoco.paper.nussbaum_functions import ZETA_MAX_N3

        ip[K.IP_NFUN] = _nussbaum_code(ctrl.N_fn)
        fp[K.FP_U_SIGN], fp[K.FP_RATE_SIGN], fp[K.FP_ZETA_MAX] = ctrl.u_sign, ctrl.rate_sign, ZETA_MAX_N3
        zeta[0] = ctrl.zeta
    D = np.asarray(getattr(ctrl, "D", np.ones(p)), float).copy()

    # x = [qpos0, qvel0, qpos1, qvel1] for both built-in plants (their state()).
    xsrc = np.array([j % 2 for j in range(nx)], np.int64)
    xidx = np.array([j // 2 for j in range(nx)], np.int64)

    deg = np.array(info.degrees, np.int64)
    xoff = np.array(tr.offsets, np.int64)
    C = np.zeros((p, tr.rmax))
    Cr = np.zeros((p, tr.rmax))
    for i, r in enumerate(info.degrees):
        C[i, :r], Cr[i, :r] = tr.C[i], tr.Cr[i]
    rf = tr.reference
    ref = np.array([rf.amplitude, rf.frequency, rf.phase, rf.offset], float).reshape(4, p)
    ds = exp.disturbance
    dist = np.array([ds.amplitude, ds.period, ds.phase], float).reshape(3, p)

    # Fuzzy systems: inputs (signal index, number of sets), centres, rule offsets in the flat J.
    base = {name: (nx + (k - 1) * p if k else 0) for k, name in enumerate(_SIGNALS)}
    rows, cents, sys_rows, rule_off, n_rules = [], [], [], [], []
    off = 0
    for i, b in enumerate(ctrl.bases):
        sys_rows.append((len(rows), b.n_inputs, off, b.n_rules))
        for (src, j), u in zip(ctrl.sources[i], b.universes):
            rows.append((base[src] + j, u.n_sets))
            cents.append(u.centres)
        rule_off.append(off)
        n_rules.append(b.n_rules)
        off += b.n_rules
    n_max = max(r[1] for r in rows)
    fz_in = np.array(rows, np.int64).reshape(-1, 2)
    centres = np.zeros((len(rows), n_max))
    for j, c in enumerate(cents):
        centres[j, : len(c)] = c
    fz_sys = np.array(sys_rows, np.int64).reshape(p, 4)
    nin_max = int(fz_sys[:, K.SYS_N_IN].max())
    gains = np.array([(g.gamma0, g.gamma1, g.sigma) for g in ctrl.gains], float).reshape(p, 3)
    J = np.concatenate([np.asarray(I, float) for I in ctrl.integrals])
    st = np.zeros((p, K.ST_SIZE))
    st[:, K.ST_SCALE] = 1.0
    for i in range(p):  # Q = ‖J_i‖² (compiled: np.dot on large J would wake OpenBLAS's spinning threads)
        st[i, K.ST_Q] = st[i, K.ST_QMAX] = K.exact_q(i, J, fz_sys)
    cnt_q = np.zeros(p, np.int64)
    k1 = np.asarray(ctrl.k1, float).copy()
    k0 = np.asarray(ctrl.k0, float).copy()
    gamma2 = np.asarray(ctrl.gamma2, float).copy()

    na = 1 << nin_max
    scratch = (
        np.zeros((p, na), np.int64), np.zeros((p, na)), np.zeros((p, na)), np.zeros((p, na)), np.zeros(p, np.int64),
        np.zeros(nx + 6 * p), np.zeros((tr.rmax + 1, p)), np.zeros(p), np.zeros(p), np.zeros(p),
        np.zeros(p), np.zeros(p), np.zeros(nx), np.zeros(nx),
    )

    # Diagnostics: the controller's own keys, order and shapes (before its first torque call).
    template = dict(ctrl.diagnostics())
    keys = list(template)
    unknown = [k for k in keys if k not in _DIAG_KEYS]
    if unknown:
        raise ValueError(f"diagnostics {unknown} are not computed by the compiled kernel")
    for key in keys:
        rec.ensure(key, template[key])
    buf = rec.buf
    dummy_p, dummy_1 = np.zeros((1, p)), np.zeros(1)
    bufs = (
        buf["t"], buf["x"], buf["e"], buf["e_dot"], buf["S"], buf["v"], buf["y"], buf["yd"], buf["u"],
        buf["d"], buf.get("u_cmd", dummy_p), buf.get("theta_norm", dummy_p), buf.get("k0", dummy_p),
        buf.get("zeta", dummy_1), buf.get("N", dummy_1), buf.get("zeta_dot", dummy_1),
    )
    bits = {"theta_norm": K.BAD_THETA, "k0": K.BAD_K0, "zeta": K.BAD_ZETA, "N": K.BAD_N,
            "zeta_dot": K.BAD_ZETA_DOT}
    args = (
        mj_step_address(), m._address, d._address, d.qpos, d.qvel, d.ctrl, d.qfrc_applied, time_view(d),
        d.warning.number, ip, fp, limit, xsrc, xidx, deg, xoff, C, Cr, ref, dist,
        fz_sys, fz_in, centres, gains, J, st, cnt_q,
        k1, k0, gamma2, D, zeta,
        *scratch, *bufs,
    )
    return _Packed(args, keys, bits, J, st, k0, zeta, rule_off, n_rules)


def _write_back(exp: Experiment, pk: _Packed) -> None:
    """Give the controller object the run's final adaptive state (I = s·J, k0, ζ)."""
    K = _load_kernels()
    ctrl = exp.controller
    for i in range(len(pk.rule_off)):
        J = pk.J[pk.rule_off[i]: pk.rule_off[i] + pk.n_rules[i]]
        ctrl.integrals[i] = pk.st[i, K.ST_SCALE] * J
    ctrl.k0 = pk.k0.copy()
    if hasattr(ctrl, "zeta"):
        ctrl.zeta = float(pk.zeta[0])


# ---- the loop ------------------------------------------------------------------------------------------


def simulate_compiled(
    cfg: Mapping[str, Any],
    *,
    experiment: Experiment | None = None,
    sinks: tuple[Any, ...] = (),
    stop: StopFlag | None = None,
    progress: Callable[[float], None] | None = None,
    chunk: int = 2000,
) -> RunResult:
    """:func:`fuzzy_mujoco.sim.runner.simulate` through the compiled kernel (same arguments, same result).

    Raises
    ------
    ConfigError
        With key ``sim.engine`` if the config is not supported (:func:`unsupported_reason`).
    """
    exp = experiment or Experiment.from_config(cfg)
    reason = unsupported_reason(cfg, exp)
    if reason is not None:
        raise ConfigError(f"the compiled engine does not support this run: {reason}; use sim.engine: auto "
                          "or reference", key="sim.engine")
    K = _load_kernels()
    d = exp.plant.data
    dt = float(cfg["sim"]["timestep"])
    n_steps = int(round(cfg["sim"]["duration"] / dt))
    bound = float(cfg["sim"]["divergence_bound"])
    info = exp.info
    clock = time.perf_counter
    t_start = clock()
    rec = Recorder(n_steps, info.p, len(info.state_names))
    limit = cfg["sim"].get("torque_limit")
    if limit is not None:
        limit = np.asarray(limit, float)
        rec.buf["u_cmd"] = np.empty((n_steps, info.p))
    pk = _pack(cfg, exp, rec)
    chunk = max(1, int(chunk))
    status, message = "completed", ""
    flushed = 0
    k = 0
    t_kernel = t_sinks = 0.0
    t0 = clock()
    t_pack = t0 - t_start
    while k < n_steps:
        hi = min(n_steps, (k // chunk + 1) * chunk)
        if stop is not None and stop.set:
            hi = k + 1  # the reference looks at the flag after every step
        tk = clock()
        rows, rc, extra = K.run_chunk(k, hi, *pk.args)
        t_kernel += clock() - tk
        rec.rows = int(rows)
        k = int(rows)
        if rc == K.RC_BAD_OUTPUT:
            if extra == K.BAD_U_HUGE:
                status, message = "diverged", huge_u_message(d.time)
                break
            bad = "u" if extra & K.BAD_U else next(key for key in pk.diag_keys if extra & pk.diag_bits[key])
            status, message = "diverged", f"{bad} became non-finite at t = {d.time:.6g} s"
            break
        if rc == K.RC_MJ_WARNING:
            t = float(rec.buf["t"][k - 1])
            status, message = "diverged", f"MuJoCo rejected u or q̈ as too large at t = {t + dt:.6g} s"
            break
        if rc == K.RC_BAD_STATE:
            status, message = "diverged", f"state x became non-finite at t = {d.time:.6g} s"
            break
        if rc == K.RC_BOUND:
            xn = exp.plant.state()
            j = int(extra)
            status = "diverged"
            message = f"state {info.state_names[j]} = {xn[j]:.6g} left the bound {bound:g} at t = {d.time:.6g} s"
            break
        if stop is not None and stop.set:
            status, message = "interrupted", f"{stop.reason} at t = {d.time:.6g} s"
            break
        if k % chunk == 0:
            ts = clock()
            for s in sinks:
                s.write(rec.buf, flushed, rec.rows)
            flushed = rec.rows
            if progress is not None:
                progress(k / n_steps)
            t_sinks += clock() - ts
    wall = clock() - t0
    _write_back(exp, pk)
    if rec.rows == 0:  # the reference creates the diagnostics' buffers when it records row 0
        for key in pk.diag_keys:
            rec.buf.pop(key, None)
    ts = clock()
    for s in sinks:
        if rec.rows > flushed:
            s.write(rec.buf, flushed, rec.rows)
    t_sinks += clock() - ts
    tm = clock()
    # Recorder.series() copies; a run that filled its buffers hands them over instead (same values, and no
    # second pass over fresh memory: ~0.15 µs/step on this machine's page faults).
    series = {k: v if len(v) == rec.rows else v[: rec.rows].copy() for k, v in rec.buf.items()}
    t_end = rec.rows * dt
    metrics = compute_metrics(series, dt, status=status, t_end=t_end, message=message, torque_limit=limit)
    metrics.update(plant_metrics(exp, series))
    metrics["n_steps"] = rec.rows
    metrics["wall_time_s"] = wall
    timing = {"setup_s": t_pack, "kernel_s": t_kernel, "sinks_and_progress_s": t_sinks,
              "series_and_metrics_s": clock() - tm, "steps": rec.rows}
    return RunResult(status, message, series, metrics, wall, extra={"engine": "compiled", "timing": timing})


def run(
    cfg: Mapping[str, Any],
    *,
    experiment: Experiment | None = None,
    sinks: tuple[Any, ...] = (),
    stop: StopFlag | None = None,
    progress: Callable[[float], None] | None = None,
    chunk: int = 2000,
    engine: str | None = None,
) -> RunResult:
    """Run one experiment on the engine ``sim.engine`` of the config (or ``engine`` when given).

    ``auto`` (the default when the key is absent): compiled when :func:`supports` says so, else the
    reference; ``reference``: always :func:`fuzzy_mujoco.sim.runner.simulate`; ``compiled``: the compiled
    engine or a :class:`ConfigError` saying why not. ``RunResult.extra["engine"]`` names the engine used.
    """
    if engine is None:
        engine = cfg.get("sim", {}).get("engine", "auto")
    if engine not in ENGINES:
        raise ConfigError(f"expected one of {', '.join(ENGINES)}, got {engine!r}", key="sim.engine")
    kwargs = dict(sinks=sinks, stop=stop, progress=progress, chunk=chunk)
    if engine != "reference":
        exp = experiment or Experiment.from_config(cfg)
        reason = unsupported_reason(cfg, exp)
        if reason is None:
            return simulate_compiled(cfg, experiment=exp, **kwargs)
        if engine == "compiled":
            raise ConfigError(f"the compiled engine does not support this run: {reason}; use sim.engine: "
                              "auto or reference", key="sim.engine")
        experiment = exp
    result = simulate(cfg, experiment=experiment, **kwargs)
    result.extra.setdefault("engine", "reference")
    return result
