"""RunPlan.fresh's copy of stage parameters (fuzzy_mujoco.sim.run_plan.fresh_copy): a run's own arrays,
the same values, the same types."""

from __future__ import annotations

import copy
from collections import namedtuple

import numpy as np

from fuzzy_mujoco.sim.run_plan import fresh_copy

Inner = namedtuple("Inner", "buf k name")
Outer = namedtuple("Outer", "inner gain flag scale items none plain")


class Sub(np.ndarray):
    pass


def _params():
    inner = Inner(np.arange(3.0), 2, "n")
    return Outer(inner, np.ones((2, 2)), True, np.float64(0.5), [np.zeros(1)], None, (np.zeros(2), 1.5))


def test_every_array_is_copied_and_every_tuple_rebuilt_with_its_class():
    src = _params()
    out = fresh_copy(src)
    assert type(out) is Outer and type(out.inner) is Inner and type(out.plain) is tuple
    for a, b in ((src.inner.buf, out.inner.buf), (src.gain, out.gain), (src.plain[0], out.plain[0])):
        assert b is not a and not np.shares_memory(a, b)
        np.testing.assert_array_equal(a, b)
    assert out.items is not src.items and out.items[0] is not src.items[0]  # anything else: deep-copied
    assert (out.inner.k, out.inner.name, out.flag, out.scale, out.none) == (2, "n", True, 0.5, None)
    out.inner.buf[0] = 99.0
    assert src.inner.buf[0] == 0.0  # the plan's blueprint is untouched by a run


def test_it_equals_deepcopy_field_for_field():
    src = _params()
    a, b = fresh_copy(src), copy.deepcopy(src)
    assert repr(a) == repr(b)
    assert type(fresh_copy(np.zeros(2).view(Sub))) is Sub  # a subclass keeps its class
    assert type(fresh_copy(np.int64(3))) is np.int64
