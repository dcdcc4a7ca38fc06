"""MjData recycled within a process: a sweep worker's runs each build a model, and a new ``MjData`` costs
~0.4 ms of the Python bindings' wrapper (its arena is not the cost), more than ``mj_resetData`` of one.

:func:`recycle_data` takes the ``MjData`` of a plant no run uses any more (a sweep worker's evicted plant,
:class:`fuzzy_mujoco.study.worker.Runner`); :func:`new_data` hands it to the next model of the very same
sizes, reset for that model, field for field the state ``MjData(model)`` starts in
(tests/plants/test_data_reuse.py). ``fm.run`` never recycles.
"""

from __future__ import annotations

import threading
import weakref
from operator import attrgetter
from typing import Any, Callable

import mujoco

SPARE_DATA = 4  # MjData kept per process for reuse (recycle_data), each some kB plus its model's arena
_LOCK = threading.Lock()  # a sweep's thread workers share the spares: one MjData is never handed out twice
_SPARE: list[tuple[tuple[int, ...], mujoco.MjData]] = []
_SIZE_NAMES: tuple[str, ...] = ()
_SIZES: Callable[[mujoco.MjModel], tuple[int, ...]] | None = None
_LAYOUT_OF: weakref.WeakKeyDictionary[mujoco.MjData, tuple[int, ...]] = weakref.WeakKeyDictionary()
"""The layout of each MjData :func:`new_data` handed out (fixed when it was made), so :func:`recycle_data`
need not read its model's sizes again; an entry goes with its MjData."""


def size_names(model: mujoco.MjModel) -> tuple[str, ...]:
    """The names of ``model``'s integer attributes an ``MjData``'s layout depends on: MuJoCo's ``n*``
    counts and its ``signature`` (the same for every model of these bindings; found once)."""
    names = [n for n in dir(model) if n.startswith("n") or n == "signature"]
    return tuple(n for n in names if type(getattr(model, n, None)) is int)


def data_layout(model: mujoco.MjModel) -> tuple[int, ...]:
    """Every size of ``model`` an ``MjData``'s layout depends on (MuJoCo's ``n*`` counts, its ``signature``),
    read by one ``attrgetter`` of :func:`size_names` (~8x cheaper than a loop of ``getattr``)."""
    global _SIZE_NAMES, _SIZES
    if _SIZES is None:
        _SIZE_NAMES = size_names(model)
        _SIZES = attrgetter(*_SIZE_NAMES)  # type: ignore[assignment]  # several names: a tuple each call
    return _SIZES(model)  # type: ignore[misc]


def new_data(model: mujoco.MjModel) -> mujoco.MjData:
    """``mujoco.MjData(model)``, or a recycled one (:func:`recycle_data`) of a model of the very same sizes,
    reset for ``model`` by ``mj_resetData``: the state ``MjData(model)`` starts in, field for field (see the
    module docstring).
    ``data.model`` of a recycled one still names the model it was made for: pass ``model`` to MuJoCo."""
    layout = data_layout(model)
    with _LOCK:
        i = next((i for i, (shape, _) in enumerate(_SPARE) if shape == layout), None)
        data = _SPARE.pop(i)[1] if i is not None else None
    if data is None:
        data = mujoco.MjData(model)
    else:
        mujoco.mj_resetData(model, data)
    with _LOCK:
        _LAYOUT_OF[data] = layout
    return data


def recycle_data(data: Any) -> None:
    """Offer ``data`` (an ``MjData`` nothing uses any more: an evicted plant's) to :func:`new_data`."""
    if not isinstance(data, mujoco.MjData):
        return
    with _LOCK:
        if any(d is data for _, d in _SPARE):
            return
        layout = _LAYOUT_OF.get(data)
        _SPARE.append((data_layout(data.model) if layout is None else layout, data))
        del _SPARE[:-SPARE_DATA]
