"""A fuzzy input universe [lo, hi] must have lo < hi strictly (eq. 22's sets need a width).

With lo == hi every centre of ``linspace(lo, hi, n_sets)`` is the same point, so the triangular sets have
zero width and ψ (eq. 23) is undefined; the config is refused at load, naming the first input's ``hi``.
"""

from __future__ import annotations

import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.errors import ConfigError


@pytest.mark.parametrize("lo, hi", [(1.0, 1.0), (0.0, 0.0), (2.0, -2.0)])
def test_a_universe_without_width_is_refused_naming_hi(lo, hi):
    sets = {"controller.fuzzy.universe.lo": lo, "controller.fuzzy.universe.hi": hi, "sim.duration": 0.002}
    with pytest.raises(ConfigError, match=r"controller\.fuzzy\.universes\.q1\.hi: must be greater than lo"):
        fm.run(None, sets)


def test_the_narrowest_universe_is_accepted():
    sets = {"controller.fuzzy.universe.lo": 0.0, "controller.fuzzy.universe.hi": 1e-3, "sim.duration": 0.002}
    assert fm.run(None, {**sets, "sim.engine": "interpreted"}).status == "completed"
