"""The validator, section by section, each distinct section checked once per process.

A sweep's runs share their base config and differ in a few swept keys (``plant.params.me``, a gain): their
``controller``, ``reference``, ``sensor``, ... sections are the very same raw data run after run.
:func:`validate_config` is :func:`~fuzzy_mujoco.config.validator.validate` of a whole config (same result,
same errors in the same order, same notices), but a top-level section met before, with the same raw value,
the same key tree and the same plant shape, is not walked again: its checked value is copied from the memo
and the notices it gave are given again.

Why it is the same result: checking one section is a pure function of its raw value, its key subtree and
the context's plant shape (``p``, ``n_state``) and key tree (for ``map_of`` templates); it reads nothing
else and writes only its notices. The memo's key holds all of them: the raw value as its :func:`plain_tag`
(its pickle, taken only for plain data: dicts, lists, tuples, strings, numbers, booleans, None, and no
subclass of any; the pickle tells ``1`` from ``1.0`` from ``True`` and a list from a tuple, and the value
it loads back is the raw value itself, so two values with one tag are the same data) of bounded size, and
the key tree by identity (the tree object itself is kept in the entry, so a new tree never matches an old
entry). A section that raises is never kept, so every error comes from a real walk.
tests/config/test_section_memo.py holds it.

The copies. :func:`plain_copy` is ``copy.deepcopy`` of a config tree; for plain data it loads the tree's
pickle back (C speed: a few times faster than a walk in Python), a checked section kept in the memo is
kept as its pickle and each hit loads a fresh copy of it. The pickler refuses every object that is not
plain data (:class:`_PlainPickler`), so nothing but plain data is ever pickled, and a pickle is only ever
loaded in the process that wrote it, a moment later: never from a file, a pipe or a config.
"""

from __future__ import annotations

import copy
import io
import pickle  # nosec B403  # only our own pickles of plain data, loaded in the process that wrote them
import threading
from collections.abc import Mapping
from typing import Any

from fuzzy_mujoco.config.validator import Context, validate

ENABLED = True  # False: every section walked every time (the reference the tests and the bench compare with)
MEMO_SIZE = 256  # checked sections kept per process
MAX_TAG = 20_000  # bytes of a section's pickle worth keeping; a larger section is checked every time
MAX_DEPTH = 64  # levels plain_copy rebuilds itself; deeper, copy.deepcopy
_PLAIN = (str, int, float, bool, type(None))
_MEMO: dict[tuple[Any, ...], tuple[Any, Any, bytes | None, list[str]]] = {}  # key → (tree, value, pickle, notices)


class _NotPlain(Exception):
    """Raised by :class:`_PlainPickler` at the first object that is not plain data."""


class _PlainPickler(pickle.Pickler):
    """A pickler of plain data only. The C pickler saves exact dicts, lists, tuples, strings, numbers,
    booleans and None (and exact sets and bytes) itself and asks :meth:`reducer_override` about every
    other object (a subclass, a numpy scalar or array, a function): that refuses it."""

    def reducer_override(self, obj: Any) -> Any:
        raise _NotPlain


_PICKLERS = threading.local()  # each thread's pickler and its buffer, used again (their making is half the cost)


def plain_pickle(value: Any) -> bytes | None:
    """The pickle of ``value`` if it is plain data (see :class:`_PlainPickler`), else None (also when it
    is nested too deep to pickle). Loading it back gives ``copy.deepcopy(value)``: the same types, the
    same values (floats bit for bit), the same key order, shared parts still shared."""
    kept = getattr(_PICKLERS, "pickler", None)
    if kept is None:
        buf = io.BytesIO()
        kept = _PICKLERS.pickler = (buf, _PlainPickler(buf, pickle.HIGHEST_PROTOCOL))
    buf, pickler = kept
    try:
        pickler.dump(value)
        return buf.getvalue()
    except (_NotPlain, RecursionError, pickle.PicklingError):
        return None
    finally:  # empty for the next value, and holding no reference to this one
        pickler.clear_memo()
        buf.seek(0)
        buf.truncate()


def plain_load(data: bytes) -> Any:
    return pickle.loads(data)  # nosec B301  # bytes plain_pickle made in this process, never input


def plain_copy(value: Any, memo: dict[int, Any] | None = None, depth: int = 0) -> Any:
    """``copy.deepcopy(value)``, several times faster for plain data: a dict, list or tuple of plain data is
    loaded back from its pickle (:func:`plain_pickle`); otherwise dicts, lists and tuples are rebuilt (an
    object met twice copied once, so shared parts stay shared, as deepcopy keeps them), strings, numbers,
    booleans and None kept (they are immutable); anything else, and anything nested deeper than
    :data:`MAX_DEPTH`, by ``copy.deepcopy`` with the same memo."""
    t = type(value)
    if t in _PLAIN:
        return value
    if memo is None:
        if t is dict or t is list or t is tuple:
            data = plain_pickle(value)
            if data is not None:
                return plain_load(data)
        memo = {}
    got = memo.get(id(value))
    if got is not None:
        return got
    if depth >= MAX_DEPTH or t not in (dict, list, tuple):
        return copy.deepcopy(value, memo)
    if t is tuple:
        out: Any = tuple(plain_copy(v, memo, depth + 1) for v in value)
        memo[id(value)] = out
        return out
    out = {} if t is dict else []
    memo[id(value)] = out
    if t is dict:
        for k, v in value.items():
            out[k] = plain_copy(v, memo, depth + 1)
    else:
        out.extend([plain_copy(v, memo, depth + 1) for v in value])
    return out


def plain_tag(value: Any, budget: int = MAX_TAG) -> bytes | None:
    """The pickle of ``value`` (:func:`plain_pickle`) if it is plain data of at most ``budget`` bytes, else
    None: a memo key that tells every two different plain values apart."""
    data = plain_pickle(value)
    return data if data is not None and len(data) <= budget else None


def _section(name: str, raw: Any, node: Mapping[str, Any], ctx: Context, share: bool = False) -> Any:
    """``validate(raw, node, ctx, name)``, from the memo when this section was checked before (``share``:
    the memo's own object, which the caller must only read)."""
    tag = plain_tag(raw) if ENABLED else None
    if tag is None:
        return validate(raw, node, ctx, name)
    key = (name, id(ctx.tree), ctx.p, ctx.n_state, tag)
    hit = _MEMO.get(key)
    if hit is not None and hit[0] is ctx.tree:
        ctx.notices.extend(hit[3])
        if share:
            return hit[1]
        return plain_load(hit[2]) if hit[2] is not None else plain_copy(hit[1])
    before = len(ctx.notices)
    out = validate(raw, node, ctx, name)
    if len(_MEMO) >= MEMO_SIZE:
        _MEMO.clear()
    data = plain_pickle(out)
    _MEMO[key] = (ctx.tree, plain_load(data) if data is not None else plain_copy(out), data, list(ctx.notices[before:]))
    return out


def validate_config(tree: Any, keys: Mapping[str, Any], ctx: Context, shared: tuple[str, ...] = ()) -> dict[str, Any]:
    """:func:`~fuzzy_mujoco.config.validator.validate` of a whole config (``prefix`` empty), each top-level
    section through the memo. The sections named in ``shared`` may be the memo's own objects: the caller
    reads them and replaces them, never changes them (the loader does so with ``controller``, which
    :func:`~fuzzy_mujoco.config.plan_builder.resolve_controller` replaces by its own copy)."""
    return validate(tree, keys, ctx, section=lambda k, raw, node: _section(k, raw, node, ctx, k in shared))


def clear() -> None:
    """Forget every checked section (tests)."""
    _MEMO.clear()
