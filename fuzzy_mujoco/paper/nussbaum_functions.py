"""Nussbaum-type functions of Section 4.3, for the unknown control direction of controller 3 (eq. 67-68).

N(ζ) is a Nussbaum function if (1/s)∫_0^s N(ζ)dζ has lim sup +∞ and lim inf -∞ as s → +∞. The paper lists

    N1(ζ) = ζ² cos ζ          N2(ζ) = ζ cos √|ζ|
    N3(ζ) = cos(πζ/2) e^{ζ²}  (eq. 68, the paper's default: even, as Lemma 3 requires)
    N4(ζ) = ln(ζ+1) cos √ln(ζ+1)

and notes the cosine can be replaced by the sine (N1s..N4s here). All are scalar float → float on the
``math`` module, compiled by numba (``@helper``) and called by controller 3's torque stage through
:func:`nussbaum_value`; from Python they are ordinary functions.

Non-finite ζ (a run that has already diverged) gives nan; no function here ever raises or warns.
"""

from __future__ import annotations

import math
import sys
from typing import Callable

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import helper

ZETA_MAX_N3 = math.sqrt(math.log(sys.float_info.max))
"""≈ 26.64: beyond it e^{ζ²} exceeds the largest float64 and N3, N3s return ±inf."""

_HALF_PI = 0.5 * math.pi
_LN_MAX = math.log(sys.float_info.max)  # e^{ζ²} is finite iff ζ² <= this


@helper
def N1(zeta: float) -> float:
    """N1(ζ) = ζ² cos ζ (Section 4.3); even."""
    if not math.isfinite(zeta):
        return math.nan
    return zeta * zeta * math.cos(zeta)


@helper
def N1s(zeta: float) -> float:
    """N1s(ζ) = ζ² sin ζ, the sine variant of N1; odd."""
    if not math.isfinite(zeta):
        return math.nan
    return zeta * zeta * math.sin(zeta)


@helper
def N2(zeta: float) -> float:
    """N2(ζ) = ζ cos √|ζ| (Section 4.3); odd."""
    if not math.isfinite(zeta):
        return math.nan
    return zeta * math.cos(math.sqrt(abs(zeta)))


@helper
def N2s(zeta: float) -> float:
    """N2s(ζ) = ζ sin √|ζ|, the sine variant of N2; odd."""
    if not math.isfinite(zeta):
        return math.nan
    return zeta * math.sin(math.sqrt(abs(zeta)))


@helper
def _times_exp_sq(factor: float, zeta: float) -> float:
    """factor·e^{ζ²}, or ±inf (sign of factor, +inf for 0) where e^{ζ²} overflows float64."""
    if abs(zeta) <= ZETA_MAX_N3 and zeta * zeta <= _LN_MAX:
        ex = math.exp(zeta * zeta)
        if ex != math.inf:
            return factor * ex
    if factor != 0.0:
        return math.copysign(math.inf, factor)
    return math.inf


@helper
def N3(zeta: float) -> float:
    """N3(ζ) = cos(πζ/2)·e^{ζ²}, eq. 68 (the paper's default); even.

    For |ζ| > :data:`ZETA_MAX_N3` (≈ 26.64) e^{ζ²} overflows float64; N3 then returns ±inf, with the sign
    of cos(πζ/2), without raising or warning, so the caller can stop the run as diverged.
    """
    if not math.isfinite(zeta):
        return math.nan
    return _times_exp_sq(math.cos(_HALF_PI * zeta), zeta)


@helper
def N3s(zeta: float) -> float:
    """N3s(ζ) = sin(πζ/2)·e^{ζ²}, the sine variant of N3; odd. Overflow as :func:`N3`."""
    if not math.isfinite(zeta):
        return math.nan
    return _times_exp_sq(math.sin(_HALF_PI * zeta), zeta)


@helper
def N4(zeta: float) -> float:
    """N4(ζ) = ln(ζ+1)·cos √ln(ζ+1) for ζ >= 0, extended evenly: N4(ζ) = N4(|ζ|).

    The paper's formula is real only for ζ >= 0 (ln(ζ+1) < 0 under the root for -1 < ζ < 0, and ln is
    undefined for ζ <= -1). The Nussbaum property only concerns s → +∞, so any extension to ζ < 0 keeps it;
    we choose the even one rather than raising because (i) the adaptation law of ζ is sign-indefinite and
    ζ(0) = 0, so ζ < 0 is routine, not an error, (ii) it is continuous at 0 (N4(0) = 0), and (iii) it makes
    N4 even, which Lemma 3 asks of the Nussbaum function. Uses log1p for accuracy near 0.

    Its running mean (1/s)∫_0^s N4 ≈ ln(s+1)·cos √ln(s+1) swings only logarithmically: negative from
    s ≈ 22, its first minimum ≈ -11 is near s ≈ 1.6e6, and its next maximum ≈ +41 is near s ≈ 2e19.
    """
    if not math.isfinite(zeta):
        return math.nan
    u = math.log1p(abs(zeta))
    return u * math.cos(math.sqrt(u))


@helper
def N4s(zeta: float) -> float:
    """N4s(ζ) = ln(|ζ|+1)·sin √ln(|ζ|+1), the sine variant of N4 with the same even extension."""
    if not math.isfinite(zeta):
        return math.nan
    u = math.log1p(abs(zeta))
    return u * math.sin(math.sqrt(u))


NUSSBAUM_FUNCTIONS: dict[str, Callable[[float], float]] = {
    "N1": N1,
    "N2": N2,
    "N3": N3,
    "N4": N4,
    "N1s": N1s,
    "N2s": N2s,
    "N3s": N3s,
    "N4s": N4s,
}

NUSSBAUM_CODES: dict[str, int] = {name: k for k, name in enumerate(NUSSBAUM_FUNCTIONS)}
"""The code of each function in :func:`nussbaum_value`."""


@helper
def nussbaum_value(code: int, zeta: float) -> float:
    """N(ζ) of the function with code ``code`` (:data:`NUSSBAUM_CODES`), for controller 3's stage."""
    if code == 0:
        return N1(zeta)
    if code == 1:
        return N2(zeta)
    if code == 2:
        return N3(zeta)
    if code == 3:
        return N4(zeta)
    if code == 4:
        return N1s(zeta)
    if code == 5:
        return N2s(zeta)
    if code == 6:
        return N3s(zeta)
    return N4s(zeta)


EVEN_NUSSBAUM = frozenset({"N1", "N3", "N4", "N4s"})
"""Names of the even functions (Lemma 3 is stated for an even Nussbaum function)."""


def nussbaum(name: str) -> Callable[[float], float]:
    """The Nussbaum function registered as ``name`` ("N1".."N4", "N1s".."N4s"; the paper uses "N3").

    Raises
    ------
    ConfigError
        With key ``controller.nussbaum.function`` if the name is unknown; the message lists the valid names.
    """
    try:
        return NUSSBAUM_FUNCTIONS[name]
    except (KeyError, TypeError):
        raise ConfigError(
            f"unknown Nussbaum function {name!r}; expected one of {', '.join(NUSSBAUM_FUNCTIONS)}",
            key="controller.nussbaum.function",
        ) from None
