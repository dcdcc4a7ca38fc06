"""The robust term K0·Sign(S) of eq. 39/63/67 and Remark 9(a)'s smooth replacements."""

from __future__ import annotations

import math
from typing import Callable

from fuzzy_mujoco.jit import helper, interpreted

ROBUST_KINDS = ("sign", "tanh", "sat", "arctan", "ratio")
"""Config names; the index of a name is its code in :func:`robust_value`."""
ROBUST_SIGN, ROBUST_TANH, ROBUST_SAT, ROBUST_ARCTAN, ROBUST_RATIO = range(5)


@helper
def robust_value(kind, s, k, eps):
    """The scalar function that multiplies k0i in the control law (eq. 39, Remark 9(a)).

    Parameters
    ----------
    kind
        Code of :data:`ROBUST_KINDS`: ``sign``: Sign(S) (the paper's choice; Sign(0) = 0); ``tanh``:
        tanh(k S); ``sat``: clip(k S, -1, 1); ``arctan``: (2/π) arctan(k S), scaled to Sign's ±1 range;
        ``ratio``: S / (ε + |S|).
    s
        S_i (output units).
    k
        Slope k_ri (1/output units) for tanh, sat and arctan.
    eps
        ε_ri (output units) for ratio.
    """
    if kind == ROBUST_SIGN:
        return 1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0)
    if kind == ROBUST_TANH:
        return math.tanh(k * s)
    if kind == ROBUST_SAT:
        return max(-1.0, min(1.0, k * s))
    if kind == ROBUST_ARCTAN:
        return (2.0 / math.pi) * math.atan(k * s)
    return s / (eps + abs(s))


def robust_function(kind: str, k: float = 10.0, eps: float = 0.01) -> Callable[[float], float]:
    """:func:`robust_value` of the named kind as a Python function of S (for tests and plots).

    Raises
    ------
    ValueError
        For a name that is not in :data:`ROBUST_KINDS`.
    """
    if kind not in ROBUST_KINDS:
        raise ValueError(f"unknown robust term {kind!r}; expected one of {', '.join(ROBUST_KINDS)}")
    code, f = ROBUST_KINDS.index(kind), interpreted(robust_value)
    return lambda s: f(code, float(s), float(k), float(eps))
