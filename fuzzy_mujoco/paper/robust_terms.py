"""The robust term K0·Sign(S) of eq. 39/63/67 and Remark 9(a)'s smooth replacements."""

from __future__ import annotations

import math
from typing import Callable

ROBUST_KINDS = ("sign", "tanh", "sat", "arctan", "ratio")


def robust_function(kind: str, k: float = 10.0, eps: float = 0.01) -> Callable[[float], float]:
    """The scalar function that multiplies k0i in the control law.

    Parameters
    ----------
    kind
        ``sign``: Sign(S) (the paper's choice, eq. 39; Sign(0) = 0); Remark 9(a)'s smooth
        replacements ``tanh``: tanh(k S); ``sat``: sat(k S) = clip(k S, -1, 1);
        ``arctan``: (2/π) arctan(k S), scaled to the same ±1 range as Sign;
        ``ratio``: S / (ε + |S|).
    k
        Slope k_ri (1/output units) for tanh, sat and arctan.
    eps
        ε_ri (output units) for ratio.
    """
    if kind == "sign":
        return lambda s: (s > 0.0) - (s < 0.0)
    if kind == "tanh":
        return lambda s: math.tanh(k * s)
    if kind == "sat":
        return lambda s: max(-1.0, min(1.0, k * s))
    if kind == "arctan":
        return lambda s: (2.0 / math.pi) * math.atan(k * s)
    if kind == "ratio":
        return lambda s: s / (eps + abs(s))
    raise ValueError(f"unknown robust term {kind!r}; expected one of {', '.join(ROBUST_KINDS)}")
