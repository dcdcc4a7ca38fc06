"""The academic MIMO plant of Section 5.2, eq. (79) (from eq. 78): ÿ = F(x) + G(x) u + d(t), once.

    F(x) = [x21 − 0.3 sin(x11 x12) + x12²,  x22² + x11 + x12²]
    G(x) = [[3 + cos x11, 1 + x21²], [−1, 1 + x21²]]

with x = [x11, x12, x21, x22] and y = [x11, x21]. Every user calls these helpers: the plant's forces stage
and its sign report (:mod:`fuzzy_mujoco.plants.academic`) and the model-based baselines on this plant
(``computed_torque``, ``smc``). ``G_eq79`` uses ``np.cos`` so its interpreted twin also takes the rows of
many states at once (``x`` of shape (4, n)); compiled, ``np.cos`` of a float is ``math.cos``.
"""

from __future__ import annotations

import math

import numpy as np

from fuzzy_mujoco.jit import helper


@helper
def F_eq79(x):
    """Drift F(x) of eq. (79) (from eq. 78): (x21 - 0.3 sin(x11 x12) + x12², x22² + x11 + x12²)."""
    x11, x12, x21, x22 = x[0], x[1], x[2], x[3]
    return x21 - 0.3 * math.sin(x11 * x12) + x12 * x12, x22 * x22 + x11 + x12 * x12


@helper
def G_eq79(x):
    """Control gain G(x) of eq. (79), row-major: ((3 + cos x11, 1 + x21²), (-1, 1 + x21²)).

    Not symmetric; leading principal minors 3 + cos x11 >= 2 and (1 + x21²)(4 + cos x11) >= 3, so D = I
    in eq. (57).
    """
    b = 1.0 + x[2] * x[2]
    return 3.0 + np.cos(x[0]), b, -1.0, b  # np.cos: the interpreted twin also takes rows of states
