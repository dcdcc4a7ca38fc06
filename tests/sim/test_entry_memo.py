"""The entry-point memo's key (fuzzy_mujoco.sim.entry_memo._fingerprint): every fact numba's typeof of a
chain's arguments depends on changes it, and nothing else does."""

from __future__ import annotations

from collections import namedtuple

import numpy as np
import pytest
from numba import njit, typeof

from fuzzy_mujoco.sim.entry_memo import _fingerprint

A = namedtuple("A", "x y")
B = namedtuple("B", "x y")


@njit
def _one(a):
    return a


@njit
def _two(a):
    return a


class _Sub(np.ndarray):
    pass


def _readonly(a):
    a.setflags(write=False)
    return a


def _unaligned():
    raw = np.zeros(8 * 3 + 1, np.uint8)
    return raw[1:].view(np.float64)


BASE = np.zeros((4, 2))
VARIANTS = {  # each differs from BASE in one fact numba types (dtype, ndim, layout, writeable, aligned)
    "dtype": np.zeros((4, 2), np.int64),
    "ndim": np.zeros(8),
    "layout F": np.asfortranarray(np.zeros((4, 2))),
    "layout A": np.zeros((4, 4))[:, ::2],
    "readonly": _readonly(np.zeros((4, 2))),
}


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_each_array_fact_numba_types_changes_the_key(name):
    other = VARIANTS[name]
    assert typeof(other) != typeof(BASE)  # the premise: numba types them apart
    assert _fingerprint((BASE, 1)) != _fingerprint((other, 1))


def test_alignment_changes_the_key():
    u = _unaligned()  # numba's Array type has an `aligned` field; a finer key than typeof only costs a miss
    assert not u.flags.aligned
    assert _fingerprint((u,)) != _fingerprint((np.zeros(3),))


def test_values_and_ownership_do_not_change_the_key():
    owner = np.arange(8.0).reshape(4, 2)
    view = np.zeros((8, 2))[:4]  # a view (OWNDATA unset), C-contiguous like the owner
    assert typeof(owner) == typeof(view)
    assert _fingerprint((owner, 1, 2.0, True)) == _fingerprint((view, 7, -3.5, False))


def test_tuple_classes_nesting_scalars_and_dispatchers_change_the_key():
    a = np.zeros(2)
    base = _fingerprint((A(a, a), 1))
    assert base != _fingerprint((B(a, a), 1))  # another named tuple class
    assert base != _fingerprint(((a, a), 1))  # a plain tuple
    assert base != _fingerprint((A(a, (a,)), 1))  # nested one level deeper
    assert _fingerprint(((a,), a)) != _fingerprint((a, (a,)))  # the flat form keeps where each tuple ends
    assert base != _fingerprint((A(a, a), 1.0)) != _fingerprint((A(a, a), True))
    assert _fingerprint((_one,)) != _fingerprint((_two,)) and _fingerprint((_one,)) == _fingerprint((_one,))


def test_kinds_numba_types_by_value_are_not_fingerprinted():
    for value in (np.float32(1.0), "text", None, [1.0], np.zeros(2).view(_Sub), 2**63):  # 2**63: uint64
        with pytest.raises(TypeError):
            _fingerprint((np.zeros(2), value))
