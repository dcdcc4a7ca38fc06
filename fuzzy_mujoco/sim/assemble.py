"""Assembling one run's chain: its stage functions, their parameters, the scratch and the chunk buffers.

:func:`assemble` turns an :class:`~fuzzy_mujoco.sim.experiment.Experiment` into the arguments of
:func:`fuzzy_mujoco.sim.chain.run_chain`, compiled or interpreted. A plain-Python controller (one without
``build()``, or whose ``build()`` returns None) gets Python stages that call its ``torque(obs)`` /
``advance(dt)`` (or ``advance(dt, obs)``) / ``diagnostics()``; they run only interpreted. A third party's
compiled controller is checked first and its stages compiled with bounds checks
(:mod:`fuzzy_mujoco.sim.plugin_check`).
"""

from __future__ import annotations

import copy
import ctypes
import functools
import inspect
import math
from dataclasses import dataclass
from typing import Any, Callable, NamedTuple

import mujoco
import numpy as np

from fuzzy_mujoco.cfuncs import mujoco_address
from fuzzy_mujoco.controllers.controller import (
    Controller,
    ControllerStages,
    Observation,
    is_plain_python,
    stages_of,
)
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.filtered_error import track
from fuzzy_mujoco.plugin_origin import is_builtin, origin_of
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim.plugin_check import bounds_checked, verify_controller
from fuzzy_mujoco.sim.run_plan import RunPlan

BOUNDSCHECK = True
"""Compile a third party's stages with numba's bounds checks (``scripts/bench.py --controller`` measures
the cost; built-in stages are never recompiled)."""
_TIME_OFFSET: int | None = None
_W_CTRL, _W_QACC = int(mujoco.mjtWarning.mjWARN_BADCTRL), int(mujoco.mjtWarning.mjWARN_BADQACC)
"""The indices of ``mjData.warning`` the loop reads (huge ctrl, huge q̈), read once (an enum's lookup each)."""


def mj_step_address() -> int:
    """Address of the C function ``mj_step`` of the loaded MuJoCo library."""
    return mujoco_address("mj_step")


def time_view(data: mujoco.MjData) -> np.ndarray:
    """A (1,) float64 array aliasing ``data.time`` in the C struct.

    The bindings expose ``time`` as a plain property, but the loop must read it each step (MuJoCo resets
    it to 0 when it auto-resets an unstable simulation). Its offset in ``mjData`` is found once by writing
    two marker values through the property and locating them.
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


def _accepts_obs(method: Any) -> bool:
    """Whether a plain-Python ``advance`` takes the observation too: ``advance(dt, obs)``."""
    try:
        inspect.signature(method).bind(0.0, None)
    except (TypeError, ValueError):
        return False
    return True


def python_controller_stages(exp: Any, yd: np.ndarray) -> ControllerStages:
    """Stages around a plain-Python controller object (interpreted path only).

    ``torque(obs)`` gets the :class:`Observation` of the step; ``advance(dt)`` (or ``advance(dt, obs)``,
    with the observation ``torque`` saw) advances its state; ``diagnostics()`` (a dict) is recorded.
    """
    ctrl, info = exp.controller, exp.info
    org = origin_of("controller", type(ctrl))
    try:
        template = {k: np.asarray(v, float) for k, v in dict(ctrl.diagnostics()).items()}
    except Exception as exc:  # noqa: BLE001 - the plugin's diagnostics() before the run
        raise org.error(
            f"raised {type(exc).__name__}: {exc}", "diagnostics", "a dict of name: number or array"
        ) from None
    diagnostics = tuple((k, v.shape) for k, v in template.items())
    n_diag = sum(v.size for v in template.values())
    nx, p = len(info.state_names), info.p
    offsets = exp.plan.tracker.xoff
    with_obs = _accepts_obs(ctrl.advance)
    seen: list[Observation] = []

    def torque(cp, cs, t, sig, u, diag):
        x = sig[:nx].copy()
        E = np.empty(nx)
        for i, r in enumerate(info.degrees):
            E[offsets[i] : offsets[i] + r] = yd[:r, i] - x[offsets[i] : offsets[i] + r]
        v = {k: a.copy() for k, a in info.views(sig).items() if k not in ("x", "u")}
        obs = Observation(t, x, E=E, **v)
        seen[:] = [obs]
        out = np.asarray(ctrl.torque(obs), float)
        if out.size != p:
            raise org.error(f"returned {out.size} values", "torque", f"u with p = {p} entries")
        u[:] = out.reshape(p)
        vals = [np.asarray(val, float).ravel() for val in dict(ctrl.diagnostics()).values()]
        if sum(v.size for v in vals) != n_diag:
            raise org.error("changed the number of its diagnostics", "diagnostics", f"{n_diag} values every step")
        k = 0
        for val in vals:
            diag[k : k + val.size] = val
            k += val.size

    def advance(cp, cs, sig, dt):
        if with_obs:
            ctrl.advance(dt, seen[0] if seen else None)
        else:
            ctrl.advance(dt)

    return ControllerStages(torque, advance, None, None, diagnostics)


class ViewPlan(NamedTuple):
    """How a chunk's buffers read as named series (:func:`chunk_views`), worked out once per run.

    ``fields``: (series name, index into :class:`~fuzzy_mujoco.sim.chain.Buffers`) of the plain buffers;
    ``diag``: (name, first column, end column, shape of a row, or None when the columns are the row)
    of each diagnostic in ``Buffers.diag``."""

    fields: tuple[tuple[str, int], ...]
    diag: tuple[tuple[str, int, int, tuple[int, ...] | None], ...]


def view_plan(diagnostics: tuple[tuple[str, tuple[int, ...]], ...], use_limit: bool) -> ViewPlan:
    """The :class:`ViewPlan` of buffers with these diagnostics (``u_cmd`` only with a torque limit), kept
    per process by its arguments (a run's are hashable tuples; a plugin's lists are worked out each run)."""
    try:
        return _view_plan(diagnostics, use_limit)
    except TypeError:  # unhashable diagnostics (lists): not kept
        return _view_plan.__wrapped__(diagnostics, use_limit)


@functools.lru_cache(maxsize=64)
def _view_plan(diagnostics: tuple[tuple[str, tuple[int, ...]], ...], use_limit: bool) -> ViewPlan:
    names = [k for k in C.Buffers._fields if k not in ("u_cmd", "diag")] + (["u_cmd"] if use_limit else [])
    fields = tuple((k, C.Buffers._fields.index(k)) for k in names)
    diag, j = [], 0
    for name, shape in diagnostics:
        shape = tuple(int(n) for n in shape)
        w = int(math.prod(shape))
        diag.append((name, j, j + w, None if shape == (w,) else shape))
        j += w
    return ViewPlan(fields, tuple(diag))


def chunk_views(chunk: C.Buffers, n: int, asm: Assembled) -> dict[str, np.ndarray]:
    """The first ``n`` rows of a chunk as named series (views): t, x, e, ..., u_cmd, the diagnostics."""
    plan = asm.views
    out = {name: chunk[i][:n] for name, i in plan.fields}
    if plan.diag:
        rows = chunk.diag[:n]
        for name, j, k, shape in plan.diag:
            out[name] = rows[:, j:k] if shape is None else rows[:, j:k].reshape((n,) + shape)
    return out


@dataclass
class Assembled:
    """The arguments of :func:`~fuzzy_mujoco.sim.chain.run_chain` and what the engine needs to read them
    (``views``: how :func:`chunk_views` names the buffers' rows)."""

    chain: C.Chain
    params: C.ChainParams
    state: Any
    scratch: C.Scratch
    buffers: C.Buffers
    diagnostics: tuple[tuple[str, tuple[int, ...]], ...]
    compiled: bool
    plain_python: bool
    views: ViewPlan


def _controller_stages(exp: Any, yd: np.ndarray) -> tuple[ControllerStages, bool]:
    if is_plain_python(exp.controller):
        return python_controller_stages(exp, yd), True
    bind = getattr(exp.controller, "bind_run", None)
    if callable(bind):  # a model-based controller (computed_torque): the true plant and the y_d rows
        bind(exp.plant, yd)
    st = stages_of(exp.controller, fresh=True)
    if st is None:  # build() returned None: plain Python, as documented
        if type(exp.controller).torque is Controller.torque:
            raise origin_of("controller", type(exp.controller)).error(
                "build() returned None, so the controller is plain Python, but it does not override torque(obs)",
                "torque",
                "a torque(obs) method returning u (p,)",
            )
        return python_controller_stages(exp, yd), True
    return st, False


def _first_signals(exp: Any, ref_fn: Any, ref_p: Any, tracker: Any, yd: np.ndarray) -> np.ndarray:
    """The signal vector of step 0 (x from the plant, y_d from a copy of the reference stage's state)."""
    sig0 = np.zeros(exp.info.n_signals)
    yd0 = yd.copy()
    interpreted(ref_fn)(copy.deepcopy(ref_p), float(exp.plant.data.time), yd0)
    interpreted(track)(tracker, np.asarray(exp.plant.state(), float), yd0, sig0)
    return sig0


def _engine(
    exp: Any, cst: ControllerStages, plain: bool, compiled: bool, fallback: bool, sig0: Any, notice: Any
) -> bool:
    """Whether to run compiled, once the controller is built (and a plugin's stages checked)."""
    name = exp.plan.controller_type
    if plain and getattr(type(exp.controller), "build", Controller.build) is not Controller.build:
        if compiled and not fallback:  # build() returned None under sim.engine: compiled
            raise ConfigError(
                f"the compiled engine does not support this run: controller {name!r} is plain Python "
                "(its build() returned None); use sim.engine: auto or interpreted",
                key="sim.engine",
            )
        if compiled and notice is not None:
            notice(f"controller {name!r} is plain Python (build() returned None): running the interpreted chain")
        return False
    if plain or is_builtin(type(exp.controller)):
        return compiled
    verdict = verify_controller(exp, cst, sig0(), compiled=compiled, fallback=fallback)
    if verdict.notice and notice is not None:
        notice(verdict.notice)
    return verdict.compiled


_CHECKED: dict[int, tuple[Any, Any]] = {}
""":func:`~fuzzy_mujoco.sim.plugin_check.bounds_checked` of each stage object met (the object kept with its
answer, so its id is not reused while the entry stands; at most 256 entries)."""


def _bounds_checked(fn: Any) -> Any:
    """``bounds_checked(fn)``, kept per stage object (a built-in's answer is itself, found by an ABC check)."""
    hit = _CHECKED.get(id(fn))
    if hit is not None and hit[0] is fn:
        return hit[1]
    out = bounds_checked(fn)
    if len(_CHECKED) >= 256:  # a plugin that builds new stage objects per run: never a growing memo
        _CHECKED.clear()
    _CHECKED[id(fn)] = (fn, out)
    return out


def events_stage(plan: RunPlan, model: mujoco.MjModel) -> tuple[Any, Any]:
    """(stage, params) of the plan's scheduled events, with views of the ``model`` they change."""
    if not plan.events:
        return C.no_events, C.NoEvents(0)
    from fuzzy_mujoco.plants.unmodelled import event_arrays, event_views

    steps, fields, idx, values = event_arrays(plan.events)
    return C.apply_events, C.EventParams(steps, fields, idx, values, np.zeros(1, np.int64), event_views(model))


def assemble(
    exp: Any,
    *,
    compiled: bool,
    chunk: int,
    fallback: bool = False,
    notice: Callable[[str], None] | None = None,
    zeroed: bool = True,
) -> Assembled:
    """The chain of one run (compiled stages, or their interpreted twins when ``compiled`` is false).

    ``zeroed`` false leaves the chunk buffers uninitialised (``np.empty``: zeroing a run's ~1.5 MB of
    them was a tenth of the engine's set-up) for a caller that reads only the rows a call of the loop
    reports written, as :mod:`fuzzy_mujoco.sim.engine` does (``rows`` of each call; a plugin's fault
    reads the steps done from the simulated time, one row recorded before each ``mj_step``).

    A third-party controller is checked first (:func:`~fuzzy_mujoco.sim.plugin_check.verify_controller`);
    ``fallback`` (``sim.engine: auto``) runs it interpreted, with a ``notice``, when a stage cannot
    compile. ``Assembled.compiled`` says which chain was built.
    """
    plan, info, plant = exp.plan, exp.info, exp.plant
    p, nx = info.p, len(info.state_names)
    rmax = max(info.degrees)
    yd = np.zeros((rmax + 1, p))
    cst, plain = _controller_stages(exp, yd)
    (ref_fn, ref_p), tracker = plan.fresh(plan.reference), plan.tracker
    sig0 = lambda: _first_signals(exp, ref_fn, ref_p, tracker, yd)  # noqa: E731 - only for a plugin's check
    compiled = _engine(exp, cst, plain, compiled, fallback, sig0, notice)
    n_diag = sum(int(math.prod(s)) for _, s in cst.diagnostics)
    forces, plant_params = plant.forces()
    (act_fn, act), (sen_fn, sen_p) = plan.fresh(plan.actuator), plan.fresh(plan.sensor)
    every, sensed = int(act.period), plan.sensed
    dist_fn, dist_p = plan.fresh(plan.disturbance)
    ev_fn, ev_p = events_stage(plan, plant.model)
    stages = [ev_fn, ref_fn, sen_fn, cst.torque, cst.advance, act_fn, dist_fn, forces, C.mj_step_stage]
    if not compiled:
        stages = [interpreted(s) for s in stages]
    elif BOUNDSCHECK:  # a third party's compiled stages raise IndexError instead of writing out of bounds
        stages = [_bounds_checked(s) for s in stages]
    chain = C.Chain(*stages)  # type: ignore[call-arg]  # 9 stages: mypy cannot count a list
    sample = int(sensed or every > 1)
    loop = loop_params(plant, plan.sim, every, sample)
    params = C.ChainParams(ev_p, ref_p, sen_p, tracker, cst.params, act, dist_p, plant_params, loop)
    sig = np.full(info.n_signals, np.nan)
    sigt = np.full(info.n_signals, np.nan) if sample else sig  # sample 0: the controller reads the true signals
    scratch = C.Scratch(
        np.zeros(nx), np.zeros(nx), np.zeros(nx), yd, sig, sigt, np.zeros(p), np.zeros(p), np.zeros(p), np.zeros(n_diag)
    )
    diagnostics = cst.diagnostics + ((("e_sensed", (p,)),) if sensed else ())
    n_rec = n_diag + (p if sensed else 0)
    buffers = chunk_buffers(chunk, nx, p, act.use_limit, n_rec, np.zeros if zeroed else np.empty)
    views = view_plan(diagnostics, act.use_limit)
    return Assembled(chain, params, cst.state, scratch, buffers, diagnostics, compiled, plain, views)


def loop_params(plant: Any, sim: Any, every: int, sample: int) -> C.LoopParams:
    """The loop's own parameters: MuJoCo's ``mj_step`` and the plant's model and data (addresses and the
    arrays the loop writes), the state's layout, the step, the divergence bound, the control period
    ``every``, whether the controller reads sampled signals (``sample``) and whether u is limited."""
    m, d = plant.model, plant.data
    xsrc, xidx = plant.layout()
    return C.LoopParams(
        mj_step_address(),
        m._address,
        d._address,
        d.qpos,
        d.qvel,
        d.ctrl,
        d.qfrc_applied,
        time_view(d),
        d.warning.number,
        _W_CTRL,
        _W_QACC,
        xsrc,
        xidx,
        sim.timestep,
        sim.divergence_bound,
        every,
        sample,
        sim.torque_limit is not None,
    )


def chunk_buffers(chunk: int, nx: int, p: int, use_limit: bool, n_rec: int, new: Callable[..., Any]) -> C.Buffers:
    """The buffers of one chunk's rows (``new``: ``np.zeros``, or ``np.empty`` when only rows the loop has
    written are ever read); ``u_cmd`` has one row without a torque limit (never written)."""
    return C.Buffers(  # type: ignore[call-arg]  # 12 fields, 8 of them from a generator
        new(chunk),
        new((chunk, nx)),
        *(new((chunk, p)) for _ in range(8)),
        new((chunk if use_limit else 1, p)),
        new((chunk, n_rec)),
    )
