"""Nussbaum functions of Section 4.3 and eq. 68: closed forms, symmetry, the Nussbaum property, overflow."""

from __future__ import annotations

import math
import sys
import warnings

import numpy as np
import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.paper.nussbaum_functions import EVEN_NUSSBAUM, N3, NUSSBAUM_FUNCTIONS, ZETA_MAX_N3, N3s, nussbaum

CLOSED_FORMS = {
    "N1": lambda z: z**2 * np.cos(z),
    "N2": lambda z: z * np.cos(np.sqrt(abs(z))),
    "N3": lambda z: np.cos(np.pi * z / 2) * np.exp(z**2),
    "N4": lambda z: np.log(abs(z) + 1) * np.cos(np.sqrt(np.log(abs(z) + 1))),
    "N1s": lambda z: z**2 * np.sin(z),
    "N2s": lambda z: z * np.sin(np.sqrt(abs(z))),
    "N3s": lambda z: np.sin(np.pi * z / 2) * np.exp(z**2),
    "N4s": lambda z: np.log(abs(z) + 1) * np.sin(np.sqrt(np.log(abs(z) + 1))),
}
POINTS = (0.0, 0.3, 1.0, 1.7, 2.5, 4.0, 7.3, 12.0, 25.0, -0.4, -1.5, -3.9, -20.0)
ODD = {"N2", "N1s", "N2s", "N3s"}


def running_mean(f, s_max: float, n: int) -> tuple[np.ndarray, np.ndarray]:
    """(s, (1/s)∫_0^s f) on a uniform grid by the trapezoid rule (s = 0 dropped)."""
    z = np.linspace(0.0, s_max, n)
    y = np.array([f(float(v)) for v in z])
    integral = np.concatenate([[0.0], np.cumsum(0.5 * (y[1:] + y[:-1]) * (z[1] - z[0]))])
    return z[1:], integral[1:] / z[1:]


def test_registry_names():
    assert set(NUSSBAUM_FUNCTIONS) == {"N1", "N2", "N3", "N4", "N1s", "N2s", "N3s", "N4s"}
    assert set(CLOSED_FORMS) == set(NUSSBAUM_FUNCTIONS)
    assert set(NUSSBAUM_FUNCTIONS) == EVEN_NUSSBAUM | ODD and not EVEN_NUSSBAUM & ODD
    for name, f in NUSSBAUM_FUNCTIONS.items():
        assert nussbaum(name) is f


@pytest.mark.parametrize("name", sorted(NUSSBAUM_FUNCTIONS))
def test_closed_forms(name):
    f = nussbaum(name)
    for z in POINTS:
        value = f(z)
        assert isinstance(value, float)
        assert value == pytest.approx(CLOSED_FORMS[name](z), rel=1e-12, abs=1e-300)


def test_paper_default_values():
    assert N3(0.0) == 1.0
    assert N3(1.0) == pytest.approx(0.0, abs=1e-15)  # cos(π/2)
    assert N3(2.0) == pytest.approx(-math.exp(4.0), rel=1e-14)
    assert nussbaum("N4")(math.e - 1.0) == pytest.approx(math.cos(1.0), rel=1e-14)  # ln(ζ+1) = 1


@pytest.mark.parametrize("name", sorted(NUSSBAUM_FUNCTIONS))
def test_even_or_odd(name):
    f = nussbaum(name)
    sign = 1.0 if name in EVEN_NUSSBAUM else -1.0
    for z in (0.2, 0.9, 2.3, 5.5, 11.0, 26.0):
        assert f(-z) == pytest.approx(sign * f(z), rel=1e-14, abs=1e-300)
        assert f(z) != 0.0


def test_n4_even_extension_is_continuous_at_zero():
    for name in ("N4", "N4s"):
        f = nussbaum(name)
        assert f(0.0) == 0.0
        assert abs(f(1e-9)) < 1e-4 and abs(f(-1e-9)) < 1e-4


@pytest.mark.parametrize("name, s_max, n, bound", [
    ("N1", 30.0, 30001, 20.0),
    ("N1s", 30.0, 30001, 20.0),
    ("N2", 2500.0, 250001, 50.0),
    ("N3", 8.0, 80001, 1e6),   # e^{64} is far below overflow (ZETA_MAX_N3 ≈ 26.6)
    ("N3s", 8.0, 80001, 1e6),
])
def test_nussbaum_property(name, s_max, n, bound):
    s, mean = running_mean(nussbaum(name), s_max, n)
    assert mean.max() > bound and mean.min() < -bound
    # it keeps growing: the second half reaches further in both directions than the first
    first, second = mean[: len(s) // 2], mean[len(s) // 2:]
    assert second.max() > 1.3 * max(first.max(), 1.0) and second.min() < 1.3 * min(first.min(), -1.0)


def test_nussbaum_property_n4_logarithmic():
    # substitute ζ = e^u - 1: ∫_0^s N4 dζ = ∫_0^{ln(s+1)} N4(e^u - 1) e^u du; reaches s ≈ 3e19 cheaply
    f = nussbaum("N4")
    u = np.linspace(0.0, 45.0, 90001)
    y = np.array([f(float(v)) for v in np.expm1(u)]) * np.exp(u)
    integral = np.cumsum(0.5 * (y[1:] + y[:-1]) * (u[1] - u[0]))
    mean = integral / np.expm1(u[1:])
    assert mean.min() < -10.0 and mean.max() > 35.0


def test_n3_overflow_returns_inf_without_warning():
    assert 26.6 < ZETA_MAX_N3 < 26.7
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert math.isfinite(N3(26.6)) and math.isfinite(N3(-26.6))
        value = N3(ZETA_MAX_N3)  # right at the edge: e^{ζ²} = e^{ln(max float)} is still finite
        # cos(πζ/2)·e^{ζ²} with e^{ζ²} ≈ the largest float (to the rounding of exp(log(max))): ≈ -9.59e307
        assert math.isfinite(value)
        assert value == pytest.approx(math.cos(math.pi * ZETA_MAX_N3 / 2) * sys.float_info.max, rel=1e-12)
        for z in (ZETA_MAX_N3 * (1 + 1e-12), 26.7, 30.0, 32.0, 1e3, 1e300, -27.5, -1e300):
            assert math.isinf(N3(z)) and math.isinf(N3s(z))
            assert math.copysign(1.0, N3(z)) == math.copysign(1.0, math.cos(math.pi * z / 2))
        assert N3(32.0) == math.inf and N3(30.0) == -math.inf  # cos(16π) = 1, cos(15π) = -1
        for f in NUSSBAUM_FUNCTIONS.values():
            assert math.isnan(f(math.nan)) and math.isnan(f(math.inf)) and math.isnan(f(-math.inf))
            f(1e300)  # no exception for huge finite arguments


@pytest.mark.parametrize("bad", ["N5", "n3", "", None, 3])
def test_unknown_name(bad):
    with pytest.raises(ConfigError) as info:
        nussbaum(bad)
    assert info.value.key == "controller.nussbaum.function"
    assert "N1, N2, N3, N4, N1s, N2s, N3s, N4s" in str(info.value)


def test_nussbaum_value_dispatches_every_code_to_its_function():
    from fuzzy_mujoco.paper.nussbaum_functions import NUSSBAUM_CODES, NUSSBAUM_FUNCTIONS, nussbaum_value

    assert len(NUSSBAUM_CODES) == len(NUSSBAUM_FUNCTIONS) == 8
    for name, code in NUSSBAUM_CODES.items():
        f = NUSSBAUM_FUNCTIONS[name]
        for z in (0.3, 1.7, -2.4, 5.5):
            assert nussbaum_value.py_func(code, z) == f(z), (name, z)
            assert nussbaum_value(code, z) == f(z), (name, z)
