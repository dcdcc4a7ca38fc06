"""The validator, section by section, each distinct section checked once per process.

A sweep's runs share their base config and differ in a few swept keys (``plant.params.me``, a gain): their
``controller``, ``reference``, ``sensor``, ... sections are the very same raw data run after run.
:func:`validate_config` is :func:`~fuzzy_mujoco.config.validator.validate` of a whole config (same result,
same errors in the same order, same notices), but a top-level section met before, with the same raw value,
the same key tree and the same plant shape, is not walked again: its checked value is copied from the memo
and the notices it gave are given again.

Why it is the same result: checking one section is a pure function of its raw value, its key subtree and
the context's plant shape (``p``, ``n_state``) and key tree (for ``map_of`` templates); it reads nothing
else and writes only its notices. The memo's key holds all of them: the raw value as its ``repr``, taken only
for plain data (dicts with string keys, lists, tuples, strings, numbers, booleans, None; ``repr`` tells
``1`` from ``1.0`` from ``True`` and a list from a tuple) of bounded size, and the key tree by identity
(the tree object itself is kept in the entry, so a new tree never matches an old entry). A section that
raises is never kept, so every error comes from a real walk. tests/config/test_section_memo.py holds it.
"""

from __future__ import annotations

import copy
from collections.abc import Mapping
from typing import Any

from fuzzy_mujoco.config.validator import Context, validate

ENABLED = True  # False: every section walked every time (the reference the tests and the bench compare with)
MEMO_SIZE = 256  # checked sections kept per process
MAX_TAG = 20_000  # characters of a section's repr worth keeping; a larger section is checked every time
MAX_DEPTH = 64  # levels plain_copy rebuilds itself; deeper, copy.deepcopy
_PLAIN = (str, int, float, bool, type(None))
_MEMO: dict[tuple[Any, ...], tuple[Any, Any, list[str]]] = {}  # key → (key tree, checked value, notices)


def plain_copy(value: Any, memo: dict[int, Any] | None = None, depth: int = 0) -> Any:
    """``copy.deepcopy(value)``, several times faster for plain data: dicts, lists and tuples rebuilt (an
    object met twice copied once, so shared parts stay shared, as deepcopy keeps them), strings, numbers,
    booleans and None kept (they are immutable); anything else, and anything nested deeper than
    :data:`MAX_DEPTH`, by ``copy.deepcopy`` with the same memo."""
    t = type(value)
    if t in _PLAIN:
        return value
    if memo is None:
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


def plain_tag(value: Any, budget: int = MAX_TAG) -> str | None:
    """``repr(value)`` if ``value`` is plain data (see the module docstring) of at most ``budget``
    characters, else None."""
    stack, seen = [value], 0
    while stack:
        v = stack.pop()
        seen += 1
        if seen > budget:
            return None
        if isinstance(v, dict):
            if not all(type(k) is str for k in v):
                return None
            stack.extend(v.values())
        elif type(v) in (list, tuple):
            stack.extend(v)
        elif type(v) not in _PLAIN:  # subclasses (numpy scalars, enums) may repr alike: not plain
            return None
    text = repr(value)
    return text if len(text) <= budget else None


def _section(name: str, raw: Any, node: Mapping[str, Any], ctx: Context, share: bool = False) -> Any:
    """``validate(raw, node, ctx, name)``, from the memo when this section was checked before (``share``:
    the memo's own object, which the caller must only read)."""
    tag = plain_tag(raw) if ENABLED else None
    if tag is None:
        return validate(raw, node, ctx, name)
    key = (name, id(ctx.tree), ctx.p, ctx.n_state, tag)
    hit = _MEMO.get(key)
    if hit is not None and hit[0] is ctx.tree:
        ctx.notices.extend(hit[2])
        return hit[1] if share else plain_copy(hit[1])
    before = len(ctx.notices)
    out = validate(raw, node, ctx, name)
    if len(_MEMO) >= MEMO_SIZE:
        _MEMO.clear()
    _MEMO[key] = (ctx.tree, plain_copy(out), list(ctx.notices[before:]))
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
