"""Switching off the MuJoCo pipeline stages a plant declares it does not use (``opt.disableflags``).

Every ``mj_step`` runs collision detection and builds (then solves) the constraint rows even when the
model has no geom that can touch another and no joint limit, friction loss or equality: on the two-link
arm that empty work is 20-35 % of the physics step (``scripts/bench.py``). A plant class opts in by
declaring which stages it never needs::

    class ArmPlant(Plant):
        UNUSED_MJ_STAGES = ("contact", "constraint")

The declaration is a promise this module checks against the compiled model before it acts: a stage is
switched off only where switching it off cannot change the physics, i.e. where the model has nothing
for it to do (no colliding geom pair for ``contact``; no limit, friction loss, equality or possible
contact for ``constraint``, and no event that writes a friction loss later). Otherwise the declaration
is ignored for that stage and the step is MuJoCo's full one. With nothing to do the skipped stages
contribute exactly zero, so the series are bit-identical (``tests/paper/test_golden.py``,
``tests/sim/test_mj_stages.py``).

MuJoCo's profiling timers are a per-step cost of the same kind: ``mj_step`` reads the clock through the
global ``mjcb_time`` twice for each of its ~15 timed sub-stages (``TM_START``/``TM_END``) to fill
``mjData.timer``, and the ``mujoco`` Python bindings install such a callback on import. On the arm that
is 30-45 % of the step (``scripts/bench_speed.py``, section 3). :func:`timers_off` clears ``mjcb_time``
while a run steps (the physics does not read the timers: ``tests/paper/test_golden.py``), and puts the
previous callback back after; ``mjData.timer`` then stays as it was. ``FUZZY_MUJOCO_MJ_TIMERS=1`` keeps
them running (for MuJoCo's own profile of a run).
"""

from __future__ import annotations

import contextlib
import ctypes
import os
import threading
from typing import Any, Iterator, Mapping, Sequence

import mujoco
import numpy as np

STAGE_FLAGS: dict[str, int] = {
    "contact": int(mujoco.mjtDisableBit.mjDSBL_CONTACT),
    "constraint": int(mujoco.mjtDisableBit.mjDSBL_CONSTRAINT),
}
"""The stages a plant may declare unused, and the ``mjtDisableBit`` that switches each off."""


def _no_contact(model: mujoco.MjModel) -> bool:
    """No geom pair can ever collide: no explicit ``<pair>`` and no contype bit that meets a conaffinity bit
    (MuJoCo's filter is ``contype_i & conaffinity_j || contype_j & conaffinity_i``)."""
    if model.npair:
        return False
    if model.ngeom == 0:
        return True
    types = int(np.bitwise_or.reduce(model.geom_contype.astype(np.int64)))
    affinities = int(np.bitwise_or.reduce(model.geom_conaffinity.astype(np.int64)))
    return (types & affinities) == 0


def _no_constraint(model: mujoco.MjModel, events: Any) -> bool:
    """No constraint row can ever be made: no contact, equality, joint or tendon limit, friction loss
    (now, or written later by an event)."""
    if not _no_contact(model) or model.neq or np.any(model.jnt_limited) or np.any(model.dof_frictionloss):
        return False
    if model.ntendon and (np.any(model.tendon_limited) or np.any(model.tendon_frictionloss)):
        return False
    return not any("frictionloss" in str(key) for e in (events or ()) for key in dict(e.get("set") or {}))


def unused_stages(plant: Any, events: Sequence[Mapping[str, Any]] | None = None) -> tuple[str, ...]:
    """The stages of ``plant.UNUSED_MJ_STAGES`` that its model really leaves idle (safe to switch off) under
    the run's ``events``."""
    declared = tuple(getattr(plant, "UNUSED_MJ_STAGES", ()) or ())
    model = plant.model
    checks = {"contact": lambda: _no_contact(model), "constraint": lambda: _no_constraint(model, events)}
    return tuple(s for s in declared if s in checks and checks[s]())


def disable_unused(plant: Any, events: Sequence[Mapping[str, Any]] | None = None) -> tuple[str, ...]:
    """Set the ``opt.disableflags`` bits of :func:`unused_stages` on ``plant.model``; returns the stages."""
    stages = unused_stages(plant, events)
    for s in stages:
        plant.model.opt.disableflags |= STAGE_FLAGS[s]
    return stages


_TIMER_LOCK = threading.Lock()
_TIMER_STATE: dict[str, Any] = {"depth": 0, "saved": None, "slot": None}


def _timer_slot() -> ctypes.c_void_p | None:
    """The library's ``mjcb_time`` pointer (None when this MuJoCo does not export it)."""
    if _TIMER_STATE["slot"] is None:
        from fuzzy_mujoco.cfuncs import mujoco_library

        try:
            _TIMER_STATE["slot"] = ctypes.c_void_p.in_dll(mujoco_library(), "mjcb_time")
        except (OSError, ValueError):
            _TIMER_STATE["slot"] = False
    slot = _TIMER_STATE["slot"]
    return None if slot is False else slot  # (a c_void_p holding NULL is falsy)


@contextlib.contextmanager
def timers_off() -> Iterator[None]:
    """MuJoCo's profiling timers (``mjcb_time``) cleared inside the block, the previous callback restored
    after it (nested or from several threads: cleared from the first entry to the last exit). A no-op with
    ``FUZZY_MUJOCO_MJ_TIMERS=1``."""
    slot = None if os.environ.get("FUZZY_MUJOCO_MJ_TIMERS") == "1" else _timer_slot()
    if slot is None:
        yield
        return
    with _TIMER_LOCK:
        if _TIMER_STATE["depth"] == 0:
            _TIMER_STATE["saved"] = slot.value
            slot.value = None
        _TIMER_STATE["depth"] += 1
    try:
        yield
    finally:
        with _TIMER_LOCK:
            _TIMER_STATE["depth"] -= 1
            if _TIMER_STATE["depth"] == 0:
                slot.value = _TIMER_STATE["saved"]
