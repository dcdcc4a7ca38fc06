"""The robust terms of eq. 39 and Remark 9(a) (paper/robust_terms.py): Sign, sat, arctan and ratio closed forms."""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_mujoco.paper.robust_terms import ROBUST_KINDS, robust_function


def test_sign_is_plus_minus_one_for_small_and_fractional_S():
    sign = robust_function("sign")  # mutants: s > 0.0 → s > 1.0, s < 0.0 → s < 1.0
    assert [sign(s) for s in (0.5, 1e-300, -0.5, -1e-300, 0.0)] == [1.0, 1.0, -1.0, -1.0, 0.0]


def test_sat_clips_at_both_ends():
    sat = robust_function("sat", k=2)  # mutants: the lower clip -1.0 → -2.0, the upper 1.0 → 2.0
    assert (sat(-1.0), sat(-0.25), sat(0.25), sat(1.0)) == (-1.0, -0.5, 0.5, 1.0)


def test_arctan_and_ratio_closed_forms_at_moderate_S():
    """(2/π) atan(kS) and S/(ε + |S|) away from the points where they coincide (kS = 1 gives both 0.5)."""
    assert robust_function("arctan", k=5)(0.1) == pytest.approx(2 / math.pi * math.atan(0.5), rel=1e-15)
    assert robust_function("arctan", k=5)(-0.3) == pytest.approx(-2 / math.pi * math.atan(1.5), rel=1e-15)
    assert robust_function("ratio", eps=0.1)(0.3) == pytest.approx(0.75, rel=1e-15)
    assert robust_function("ratio", eps=0.1)(-0.3) == pytest.approx(-0.75, rel=1e-15)
    assert robust_function("tanh", k=3)(-0.2) == pytest.approx(math.tanh(-0.6), rel=1e-15)


def test_robust_function_defaults_are_k_10_and_eps_0_01():
    assert robust_function("tanh")(0.05) == pytest.approx(math.tanh(0.5), rel=1e-15)
    assert robust_function("sat")(0.05) == pytest.approx(0.5, rel=1e-15)
    assert robust_function("ratio")(0.01) == pytest.approx(0.5, rel=1e-15)


def test_unknown_robust_kind_names_the_choices():
    with pytest.raises(ValueError) as info:
        robust_function("sgn")
    assert str(info.value) == f"unknown robust term 'sgn'; expected one of {', '.join(ROBUST_KINDS)}"
    assert "sign, tanh, sat, arctan, ratio" in str(info.value)
    assert np.isfinite(robust_function("sign")(1.0))
