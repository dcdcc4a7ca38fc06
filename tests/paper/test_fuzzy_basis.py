"""The fuzzy basis of eq. 22-23: memberships, partition of unity, rule order, compact active form."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.paper.fuzzy_basis import (
    FuzzyBasis,
    InputUniverse,
    gaussian_memberships,
    triangular_active,
    triangular_memberships,
)

KINDS = ("triangular", "gaussian")
EXTREMES = (-1e12, 1e12, -2.0, 2.0, -3.0, 3.0, 1e300, -1e300, 0.0, 5e-324)


def paper_basis(kind: str = "triangular") -> FuzzyBasis:
    """Controller 1/2 of Section 5: 3 sets on [-2, 2] for q, q̇ and [-25, 25] for u2."""
    return FuzzyBasis([InputUniverse(-2.0, 2.0, 3, kind)] * 4 + [InputUniverse(-25.0, 25.0, 3, kind)])


# --- memberships: closed forms -------------------------------------------------------------------------


@pytest.mark.parametrize("j", range(5))
def test_triangular_unit_vector_at_each_centre(j):
    c = np.linspace(-1.0, 1.0, 5)  # -1, -0.5, 0, 0.5, 1
    np.testing.assert_array_equal(triangular_memberships(c[j], -1.0, 1.0, 5), np.eye(5)[j])
    k, w = triangular_active(c[j], -1.0, 1.0, 5)
    assert (k, w) == ((j, 1.0) if j < 4 else (3, 0.0))


def test_triangle_closed_form_on_a_grid():
    lo, hi, n = -2.0, 3.0, 6
    c = np.linspace(lo, hi, n)
    h = c[1] - c[0]
    for x in np.linspace(-5.0, 6.0, 457):
        mu = triangular_memberships(x, lo, hi, n)
        xc = min(max(x, lo), hi)
        expected = np.maximum(0.0, 1.0 - np.abs(xc - c) / h)
        np.testing.assert_allclose(mu, expected, atol=1e-14)


def test_triangular_hand_value_between_centres():
    # centres -2, 0, 2; x = 0.5 is a quarter of the way from 0 to 2
    np.testing.assert_allclose(triangular_memberships(0.5, -2.0, 2.0, 3), [0.0, 0.75, 0.25], atol=1e-15)
    assert triangular_active(0.5, -2.0, 2.0, 3) == (1, 0.75)


def test_triangular_shoulders():
    np.testing.assert_array_equal(triangular_memberships(-7.0, -2.0, 2.0, 3), [1.0, 0.0, 0.0])
    np.testing.assert_array_equal(triangular_memberships(1e12, -2.0, 2.0, 3), [0.0, 0.0, 1.0])
    assert triangular_active(2.0, -2.0, 2.0, 3) == (1, 0.0)
    assert triangular_active(-2.0, -2.0, 2.0, 3) == (0, 1.0)
    assert triangular_active(-1e12, -2.0, 2.0, 4) == (0, 1.0)


def test_gaussian_closed_form_and_half_crossing():
    lo, hi, n = -1.0, 2.0, 4
    c = np.linspace(lo, hi, n)
    sigma = (c[1] - c[0]) / (2.0 * math.sqrt(2.0 * math.log(2.0)))
    for x in (-1.0, -0.3, 0.0, 0.77, 2.0):
        expected = np.exp(-((x - c) ** 2) / (2 * sigma**2))
        np.testing.assert_allclose(gaussian_memberships(x, lo, hi, n), expected, rtol=1e-13)
    mid = gaussian_memberships(0.5 * (c[1] + c[2]), lo, hi, n)
    np.testing.assert_allclose(mid[1:3], [0.5, 0.5], rtol=1e-13)


def test_gaussian_clips_outside_the_universe():
    at_hi, at_lo = gaussian_memberships(2.0, -2.0, 2.0, 3), gaussian_memberships(-2.0, -2.0, 2.0, 3)
    np.testing.assert_array_equal(gaussian_memberships(1e12, -2.0, 2.0, 3), at_hi)
    np.testing.assert_array_equal(gaussian_memberships(-50.0, -2.0, 2.0, 3), at_lo)
    assert gaussian_memberships(1e12, -2.0, 2.0, 3).max() == 1.0


@pytest.mark.parametrize("fn", [triangular_memberships, gaussian_memberships, triangular_active])
@pytest.mark.parametrize("x, lo, hi, n", [
    (math.nan, -1.0, 1.0, 3), (math.inf, -1.0, 1.0, 3), (0.0, 1.0, 1.0, 3), (0.0, 1.0, -1.0, 3),
    (0.0, -1.0, 1.0, 1), (0.0, -math.inf, 1.0, 3), (0.0, -1e308, 1e308, 3),
])
def test_membership_functions_reject_bad_arguments(fn, x, lo, hi, n):
    with pytest.raises(ValueError):
        fn(x, lo, hi, n)


# --- the basis psi (eq. 23) ----------------------------------------------------------------------------


@pytest.mark.parametrize("kind", KINDS)
def test_partition_of_unity_random_and_extreme(kind):
    basis = paper_basis(kind)
    rng = np.random.default_rng(0)
    zs = list(rng.normal(scale=[2, 2, 2, 2, 25], size=(200, 5)))
    zs += [np.full(5, x) for x in EXTREMES]
    zs += [rng.choice(EXTREMES, size=5) for _ in range(50)]
    for z in zs:
        psi = basis.psi(z)
        assert psi.shape == (basis.n_rules,) == (243,)
        assert np.all(psi >= 0.0)
        assert abs(psi.sum() - 1.0) <= 1e-12


def test_psi_is_unit_vector_at_rule_centres():
    basis = FuzzyBasis([InputUniverse(-2.0, 2.0, 3), InputUniverse(0.0, 1.0, 4), InputUniverse(-5.0, 5.0, 2)])
    centres = basis.rule_centres()
    assert centres.shape == (24, 3)
    for r, z in enumerate(centres):
        np.testing.assert_array_equal(basis.psi(z), np.eye(24)[r])


def test_kron_order_first_input_slowest():
    u = [InputUniverse(-1.0, 1.0, 2), InputUniverse(10.0, 30.0, 3)]
    basis = FuzzyBasis(u)
    expected_centres = [[-1, 10], [-1, 20], [-1, 30], [1, 10], [1, 20], [1, 30]]
    np.testing.assert_array_equal(basis.rule_centres(), expected_centres)
    z = np.array([-0.5, 12.0])  # memberships (0.75, 0.25) and (0.8, 0.2, 0)
    np.testing.assert_allclose(basis.psi(z), [0.6, 0.15, 0.0, 0.2, 0.05, 0.0], atol=1e-15)
    np.testing.assert_allclose(basis.psi(z), np.kron([0.75, 0.25], [0.8, 0.2, 0.0]), atol=1e-15)


def test_gaussian_psi_matches_eq23_products():
    universes = [InputUniverse(-2.0, 2.0, 3, "gaussian"), InputUniverse(-1.0, 3.0, 4, "gaussian")]
    basis = FuzzyBasis(universes)
    z = np.array([0.3, 2.2])
    m1 = gaussian_memberships(z[0], -2.0, 2.0, 3)
    m2 = gaussian_memberships(z[1], -1.0, 3.0, 4)
    products = np.array([a * b for a in m1 for b in m2])  # eq. 23 rule by rule, first input slowest
    np.testing.assert_allclose(basis.psi(z), products / products.sum(), rtol=1e-13)


def test_mixed_kinds():
    basis = FuzzyBasis([InputUniverse(-2.0, 2.0, 3, "gaussian"), InputUniverse(-2.0, 2.0, 3)])
    psi = basis.psi(np.array([0.1, 1.0]))
    assert abs(psi.sum() - 1.0) <= 1e-12
    assert np.count_nonzero(psi) == 6  # 3 gaussian sets x 2 triangular sets


@pytest.mark.parametrize("kind", KINDS)
def test_active_rules_match_psi(kind):
    basis = FuzzyBasis([InputUniverse(-2.0, 2.0, 3), InputUniverse(-1.0, 1.0, 5), InputUniverse(0.0, 9.0, 4)])
    rng = np.random.default_rng(1)
    zs = list(rng.uniform(-3.0, 10.0, size=(300, 3))) + [basis.rule_centres()[r] for r in (0, 17, 59)]
    zs += [np.array([1e12, -1e12, 9.0])]
    for z in zs:
        idx, vals = basis.active_rules(z)
        psi = basis.psi(z)
        assert idx.shape == vals.shape == (8,)
        assert np.all(np.diff(idx) > 0)
        np.testing.assert_allclose(psi[idx], vals, atol=1e-15)
        rest = np.delete(psi, idx)
        assert np.all(rest == 0.0)


def test_active_rules_rejects_gaussian():
    basis = FuzzyBasis([InputUniverse(-2.0, 2.0), InputUniverse(-2.0, 2.0, 3, "gaussian")])
    with pytest.raises(ValueError, match="input 1"):
        basis.active_rules(np.zeros(2))


@pytest.mark.parametrize("method", ["psi", "active_rules"])
def test_bad_inputs_raise_naming_the_index(method):
    basis = paper_basis()
    f = getattr(basis, method)
    with pytest.raises(ValueError, match=r"z\[2\]"):
        f(np.array([0.0, 0.0, np.nan, 0.0, 0.0]))
    with pytest.raises(ValueError, match=r"z\[4\]"):
        f(np.array([0.0, 0.0, 0.0, 0.0, -np.inf]))
    with pytest.raises(ValueError, match=r"expected \(5,\)"):
        f(np.zeros(4))
    with pytest.raises(ValueError, match=r"expected \(5,\)"):
        f(np.zeros((5, 1)))


def test_basis_sizes():
    basis = paper_basis()
    assert basis.n_inputs == 5
    assert basis.n_rules == 243
    assert FuzzyBasis([InputUniverse(0.0, 1.0, 2), InputUniverse(0.0, 1.0, 7)]).n_rules == 14
    with pytest.raises(ValueError):
        FuzzyBasis([])


# --- InputUniverse.validate ----------------------------------------------------------------------------


def test_centres():
    np.testing.assert_array_equal(InputUniverse(-2.0, 2.0).centres, [-2.0, 0.0, 2.0])
    InputUniverse(-25.0, 25.0, 7, "gaussian").validate("x")  # no error


@pytest.mark.parametrize("universe, field", [
    (InputUniverse(math.nan, 1.0), "lo"),
    (InputUniverse(0.0, math.inf), "hi"),
    (InputUniverse("0", 1.0), "lo"),
    (InputUniverse(1.0, 1.0), "hi"),
    (InputUniverse(2.0, -2.0), "hi"),
    (InputUniverse(-1.0, 1.0, 1), "n_sets"),
    (InputUniverse(-1.0, 1.0, 2.5), "n_sets"),
    (InputUniverse(-1.0, 1.0, True), "n_sets"),
    (InputUniverse(-1.0, 1.0, 3, "trapezoid"), "kind"),
    (InputUniverse(-1e308, 1e308), "hi"),
    (InputUniverse(0.0, 5e-324), "hi"),
])
def test_validate_errors(universe, field):
    with pytest.raises(ConfigError) as info:
        universe.validate("fuzzy.inputs[3]")
    assert info.value.key == f"fuzzy.inputs[3].{field}"
    with pytest.raises(ConfigError):
        FuzzyBasis([InputUniverse(0.0, 1.0), universe])


# --- properties ----------------------------------------------------------------------------------------

finite = st.floats(allow_nan=False, allow_infinity=False)


@st.composite
def universes(draw, kind=None):
    lo = draw(st.floats(-1e6, 1e6))
    width = draw(st.floats(1e-3, 1e6))
    n = draw(st.integers(2, 7))
    return InputUniverse(lo, lo + width, n, kind or draw(st.sampled_from(KINDS)))


@settings(max_examples=200, deadline=None)
@given(data=st.data(), n_inputs=st.integers(1, 4))
def test_property_partition_of_unity(data, n_inputs):
    us = [data.draw(universes()) for _ in range(n_inputs)]
    basis = FuzzyBasis(us)
    z = np.array([data.draw(finite) for _ in range(n_inputs)])
    psi = basis.psi(z)
    assert psi.shape == (basis.n_rules,)
    assert np.all(psi >= 0.0)
    assert abs(psi.sum() - 1.0) <= 1e-12


@settings(max_examples=200, deadline=None)
@given(data=st.data(), n_inputs=st.integers(1, 4))
def test_property_triangular_sparsity(data, n_inputs):
    basis = FuzzyBasis([data.draw(universes("triangular")) for _ in range(n_inputs)])
    z = np.array([data.draw(finite) for _ in range(n_inputs)])
    psi = basis.psi(z)
    assert np.count_nonzero(psi) <= 2**n_inputs
    assert abs(psi.sum() - 1.0) <= 1e-12
    idx, vals = basis.active_rules(z)
    np.testing.assert_allclose(psi[idx], vals, atol=1e-15)
    assert abs(vals.sum() - 1.0) <= 1e-12


def test_two_fuzzy_sets_are_a_valid_universe():
    from fuzzy_mujoco.paper.fuzzy_basis import InputUniverse

    u = InputUniverse(-1.0, 3.0, 2)  # mutant: n < 2 → n < 3
    np.testing.assert_array_equal(u.centres, [-1.0, 3.0])


def test_many_sets_take_the_bisection_path_and_match_the_closed_form():
    """n > 16 triangular sets use the bisection branch: (k, w) still the two sets around x."""
    from fuzzy_mujoco.paper.fuzzy_basis import FuzzyBasis, InputUniverse

    u = InputUniverse(0.0, 20.0, 21)  # centres 0, 1, ..., 20
    basis = FuzzyBasis([u])
    for x, k, w in ((3.25, 3, 0.75), (0.0, 0, 1.0), (19.5, 19, 0.5), (-5.0, 0, 1.0), (25.0, 19, 0.0)):
        psi = basis.psi(np.array([x]))
        want = np.zeros(21)
        want[k], want[k + 1] = w, 1.0 - w
        np.testing.assert_allclose(psi, want, atol=1e-15, err_msg=f"x = {x}")


def test_too_wide_a_universe_says_how_to_fix_it():
    from fuzzy_mujoco.errors import ConfigError
    from fuzzy_mujoco.paper.fuzzy_basis import InputUniverse

    with pytest.raises(ConfigError, match="choose bounds of moderate size and spread"):
        InputUniverse(-1e308, 1e308, 5).validate("controller.fuzzy.universes.q1")
