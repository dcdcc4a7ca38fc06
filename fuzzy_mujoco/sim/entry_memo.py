"""The machine code a run's loop is called with, kept per process by the types of its arguments.

numba's dispatch of a call types every argument (``typeof`` of a chain's ~70 arrays in named tuples,
~0.5 ms); a sweep worker makes the same call once per run. :func:`entry_point` finds the overload numba's
own typing picks and keeps it per dispatcher and :func:`_fingerprint` of the arguments (what ``typeof``
depends on, a few times cheaper to compute); :func:`known_entry` answers a later run from that memo.
"""

from __future__ import annotations

import contextlib
from typing import Any, Callable

import numpy as np
from numba.core.dispatcher import Dispatcher

from fuzzy_mujoco.jit import HelperDispatcher

_ARRAY_FLAGS = 0x1 | 0x2 | 0x100 | 0x400  # NPY_ARRAY_ C_CONTIGUOUS, F_CONTIGUOUS, ALIGNED, WRITEABLE: what typeof reads


def _fingerprint(x: Any) -> tuple:
    """What numba's ``typeof`` of ``x`` depends on, for the kinds a chain's arguments are made of (named
    tuples of arrays, dispatchers, Python scalars); TypeError for anything else. Flat: each tuple is its
    class and length before its elements, so one call per tuple, not per element (~110 leaves, ~15 tuples)."""
    out: list[Any] = []
    _walk((x,), out.append)
    return tuple(out)


def _walk(x: tuple, add: Callable[[Any], None]) -> None:
    for e in x:
        t = type(e)
        if t is np.ndarray:
            add((e.dtype, e.ndim, e.flags.num & _ARRAY_FLAGS))
        elif t is float or t is bool:
            add(t)
        elif isinstance(e, tuple):
            add((t, len(e)))
            _walk(e, add)
        elif t is int and -(2**63) <= e < 2**63:
            add(t)
        elif isinstance(e, Dispatcher):
            add(id(e))
        else:
            raise TypeError(t)


_ENTRIES: dict[tuple, tuple[Any, Callable[..., Any]]] = {}


def entry_point(disp: Any, args: tuple) -> Callable[..., Any]:
    """The machine code of ``disp`` for arguments of these types (an overload it already has), else ``disp``.

    numba's ``typeof`` of a chain's ~70 arrays costs ~0.5 ms; a sweep worker asks once per run, so the
    answer is kept per dispatcher and :func:`_fingerprint` of the arguments (~5x cheaper to compute). A
    helper or stage has no CPython wrapper: its Python twin's entry point is the one to call."""
    disp = disp.python_twin if isinstance(disp, HelperDispatcher) else disp
    hit = known_entry(disp, args)
    if hit is not None:
        return hit
    try:
        if len(disp.overloads) == 1:
            entry = next(iter(disp.overloads.values())).entry_point
        else:
            entry = disp.overloads[tuple(disp.typeof_pyval(a) for a in args)].entry_point
    except Exception:  # noqa: BLE001 - numba internals: the dispatcher itself works the same, only slower
        return disp
    _remember(disp, args, entry)
    return entry


def _remember(disp: Any, args: tuple, entry: Callable[..., Any]) -> None:
    """Note ``entry`` as the machine code of ``disp`` for arguments of these types (for :func:`known_entry`)."""
    with contextlib.suppress(TypeError):  # an argument numba types by value: asked each time
        _ENTRIES[(id(disp), _fingerprint(args))] = (disp, entry)


def known_entry(disp: Any, args: tuple) -> Callable[..., Any] | None:
    """The machine code :func:`entry_point` already found for ``disp`` and arguments of these types, else
    None: a later run of a process (a sweep worker's) calls it directly, without numba's dispatch of its
    first call (typing the ~70 arguments, ~0.3 ms a run)."""
    if isinstance(disp, HelperDispatcher):
        disp = disp.python_twin
    try:
        hit = _ENTRIES.get((id(disp), _fingerprint(args)))
    except TypeError:
        return None
    return hit[1] if hit is not None and hit[0] is disp else None
