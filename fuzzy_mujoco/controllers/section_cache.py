"""A controller's typed section, kept per process: a sweep's runs of one ``controller`` section share it.

:func:`typed_section` is ``Section(cfg, cls.DEFAULTS)`` (:class:`~fuzzy_mujoco.keys.Section`: read-only, its
arrays not writeable), built once for each class, ``DEFAULTS`` object and distinct plain ``cfg``; the key of
the cfg is its pickle (:func:`plain_key`), which holds every leaf's type and exact bits.
"""

from __future__ import annotations

import io
import pickle  # nosec B403  # dumps plain data into a key, never loads
from typing import Any, Mapping

from fuzzy_mujoco.keys import Section


class _PlainPickler(pickle.Pickler):
    """Pickles plain data only: the C pickler writes None, bools and exact ints, floats, strs, bytes, dicts,
    lists, tuples, sets itself and asks this method for anything else (numpy values, subclasses, objects)."""

    def reducer_override(self, obj: Any) -> Any:
        raise TypeError(f"not plain data: {type(obj).__name__}")


def plain_key(value: Any) -> bytes | None:
    """A key of a plain config value (dicts, lists, tuples, str, int, float, bool, None, nested), its pickle,
    so that two values with one key are the same data: each leaf's type (1, 1.0 and True differ; a list and
    a tuple too), a float's exact bits (-0.0 and 0.0 differ), every dict's keys and their order. None when the
    value holds anything else (a numpy array, a Section, any object): such a value is never kept."""
    buf = io.BytesIO()
    try:
        _PlainPickler(buf, 5).dump(value)
    except (TypeError, pickle.PicklingError, RecursionError):
        return None
    return buf.getvalue()


_SECTIONS: dict[Any, tuple[Any, Section]] = {}
SECTIONS_KEPT = 64
"""Typed controller sections kept per process (:func:`typed_section`)."""


def typed_section(cls: Any, cfg: Mapping[str, Any]) -> Section:
    """``Section(cfg, cls.DEFAULTS)``, built once per process for each class and distinct plain ``cfg`` (a
    sweep's runs share their controller's section; a Section is read-only, its arrays not writeable). Kept
    by the class, the very ``DEFAULTS`` object and :func:`plain_key` of ``cfg``; a cfg holding anything but
    plain values is typed afresh each time."""
    defaults = cls.DEFAULTS
    data = plain_key(cfg)
    if data is None:
        return Section(cfg, defaults)
    key = (cls, data)
    hit = _SECTIONS.get(key)
    if hit is not None and hit[0] is defaults:
        return hit[1]
    sec = Section(cfg, defaults)
    if len(_SECTIONS) >= SECTIONS_KEPT:
        _SECTIONS.clear()
    _SECTIONS[key] = (defaults, sec)
    return sec
