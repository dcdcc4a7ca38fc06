"""The paper's membership functions called directly (not through a config) refuse a universe without
width by its own rule, lo < hi (eq. 22-23's sets need a width), and FuzzyBasis refuses what is not an
InputUniverse by naming the entry.

Through a config, ``InputUniverse.validate`` refuses lo >= hi first (tests/paper/test_universe_bounds.py);
these are the checks of the functions themselves, which a script or a plugin may call.
"""

from __future__ import annotations

import math

import pytest

from fuzzy_mujoco.paper.fuzzy_basis import (
    FuzzyBasis,
    gaussian_memberships,
    triangular_active,
    triangular_memberships,
)


@pytest.mark.parametrize("fn", [triangular_active, triangular_memberships, gaussian_memberships])
@pytest.mark.parametrize("lo, hi", [(1.0, 1.0), (2.0, -2.0), (0.0, math.inf), (math.nan, 1.0)])
def test_a_universe_without_a_finite_width_is_refused_by_the_lo_lt_hi_rule(fn, lo, hi):
    with pytest.raises(ValueError) as info:
        fn(0.5, lo, hi, 3)
    assert str(info.value) == f"universe [{lo!r}, {hi!r}]; expected finite lo < hi"


def test_the_narrowest_universe_is_accepted_with_eq22s_memberships():
    # x at the middle of three centres 0, 0.5e-3, 1e-3: set 1 fully (the compact form gives (1, 1.0))
    k, w = triangular_active(0.0005, 0.0, 1e-3, 3)
    assert (k, w) == (1, pytest.approx(1.0, abs=1e-12))
    assert triangular_memberships(0.0005, 0.0, 1e-3, 3).tolist() == pytest.approx([0.0, 1.0, 0.0], abs=1e-12)


def test_fuzzy_basis_names_the_entry_that_is_not_an_input_universe():
    with pytest.raises(TypeError) as info:
        FuzzyBasis([(-1.0, 1.0, 3)])
    assert str(info.value) == "universes[0] is tuple; expected InputUniverse"
