"""Assembling one run's chain: its stage functions, their parameters, the scratch and the chunk buffers.

:func:`assemble` turns an :class:`~fuzzy_mujoco.sim.experiment.Experiment` into the arguments of
:func:`fuzzy_mujoco.sim.chain.run_chain`, compiled or interpreted. A plain-Python controller (one without
``build()``) gets Python stages that call its ``torque(obs)`` / ``advance(dt)`` / ``diagnostics()``; they
run only interpreted.
"""

from __future__ import annotations

import ctypes
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from fuzzy_mujoco.cfuncs import mujoco_address
from fuzzy_mujoco.controllers.controller import (
    ControllerStages,
    Observation,
    is_plain_python,
)
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.filtered_error import tracker_params
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim.stage_config import (
    actuator_stage,
    disturbance_stage,
    events_stage,
    reference_stage,
    sensor_stage,
)

_TIME_OFFSET: int | None = None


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


def python_controller_stages(exp: Any, yd: np.ndarray) -> ControllerStages:
    """Stages around a plain-Python controller object (interpreted path only)."""
    ctrl, info = exp.controller, exp.info
    template = {k: np.asarray(v, float) for k, v in dict(ctrl.diagnostics()).items()}
    diagnostics = tuple((k, v.shape) for k, v in template.items())
    nx, p = len(info.state_names), info.p
    offsets = exp.tracker.offsets

    def torque(cp, cs, t, sig, u, diag):
        x = sig[:nx].copy()
        E = np.empty(nx)
        for i, r in enumerate(info.degrees):
            E[offsets[i] : offsets[i] + r] = yd[:r, i] - x[offsets[i] : offsets[i] + r]
        blocks = [sig[nx + b * p : nx + (b + 1) * p].copy() for b in range(5)]
        obs = Observation(t, x, blocks[0], blocks[1], E, blocks[2], blocks[3], blocks[4])
        u[:] = np.asarray(ctrl.torque(obs), float).reshape(p)
        k = 0
        for val in dict(ctrl.diagnostics()).values():
            v = np.asarray(val, float).ravel()
            diag[k : k + v.size] = v
            k += v.size

    def advance(cp, cs, sig, dt):
        ctrl.advance(dt)

    return ControllerStages(torque, advance, None, None, diagnostics)


@dataclass
class Assembled:
    """The arguments of :func:`~fuzzy_mujoco.sim.chain.run_chain` and what the engine needs to read them."""

    chain: C.Chain
    params: C.ChainParams
    state: Any
    scratch: C.Scratch
    buffers: C.Buffers
    diagnostics: tuple[tuple[str, tuple[int, ...]], ...]
    compiled: bool
    plain_python: bool


def _controller_stages(exp: Any, yd: np.ndarray) -> tuple[ControllerStages, bool]:
    if is_plain_python(exp.controller):
        return python_controller_stages(exp, yd), True
    bind = getattr(exp.controller, "bind_run", None)
    if callable(bind):  # a model-based controller (computed_torque): the true plant and the y_d rows
        bind(exp.plant, yd)
    st = exp.controller.build()
    if not isinstance(st, ControllerStages):
        raise TypeError(f"{type(exp.controller).__name__}.build() must return a ControllerStages")
    return st, False


def assemble(exp: Any, *, compiled: bool, chunk: int) -> Assembled:
    """The chain of one run (compiled stages, or their interpreted twins when ``compiled`` is false)."""
    cfg, info, plant = exp.cfg, exp.info, exp.plant
    sim = cfg["sim"]
    p, nx = info.p, len(info.state_names)
    rmax = max(info.degrees)
    yd = np.zeros((rmax + 1, p))
    cst, plain = _controller_stages(exp, yd)
    n_diag = sum(int(np.prod(s, dtype=int)) for _, s in cst.diagnostics)
    forces, plant_params = plant.forces()
    ref_fn, ref_p = reference_stage(cfg, rmax, p)
    act_fn, act = actuator_stage(cfg, p)
    every = int(act.period)
    sen_fn, sen_p, sensed = sensor_stage(cfg, info.degrees, nx, every)
    dist_fn, dist_p = disturbance_stage(cfg, p)
    ev_fn, ev_p = events_stage(cfg, plant.model)
    stages = [ev_fn, ref_fn, sen_fn, cst.torque, cst.advance, act_fn, dist_fn, forces, C.mj_step_stage]
    if not compiled:
        stages = [interpreted(s) for s in stages]
    chain = C.Chain(*stages)  # type: ignore[call-arg]  # 9 stages: mypy cannot count a list
    m, d = plant.model, plant.data
    xsrc, xidx = plant.layout()
    limit = sim.get("torque_limit")
    sample = int(sensed or every > 1)
    loop = C.LoopParams(
        mj_step_address(),
        m._address,
        d._address,
        d.qpos,
        d.qvel,
        d.ctrl,
        d.qfrc_applied,
        time_view(d),
        d.warning.number,
        int(mujoco.mjtWarning.mjWARN_BADCTRL),
        int(mujoco.mjtWarning.mjWARN_BADQACC),
        xsrc,
        xidx,
        float(sim["timestep"]),
        float(sim["divergence_bound"]),
        every,
        sample,
        limit is not None,
    )
    params = C.ChainParams(
        ev_p,
        ref_p,
        sen_p,
        tracker_params(np.asarray(cfg["controller"]["lambda"], float), info.degrees, nx),
        cst.params,
        act,
        dist_p,
        plant_params,
        loop,
    )
    sig = np.full(info.n_signals, np.nan)
    sigt = np.full(info.n_signals, np.nan) if sample else sig  # sample 0: the controller reads the true signals
    scratch = C.Scratch(
        np.zeros(nx), np.zeros(nx), np.zeros(nx), yd, sig, sigt, np.zeros(p), np.zeros(p), np.zeros(p), np.zeros(n_diag)
    )
    diagnostics = cst.diagnostics + ((("e_sensed", (p,)),) if sensed else ())
    n_rec = n_diag + (p if sensed else 0)
    buffers = C.Buffers(  # type: ignore[call-arg]  # 12 fields, 8 of them from a generator
        np.zeros(chunk),
        np.zeros((chunk, nx)),
        *(np.zeros((chunk, p)) for _ in range(8)),
        np.zeros((chunk if act.use_limit else 1, p)),
        np.zeros((chunk, n_rec)),
    )
    return Assembled(chain, params, cst.state, scratch, buffers, diagnostics, compiled, plain)
