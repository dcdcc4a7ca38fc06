"""Build the reference stage's :class:`~fuzzy_mujoco.sim.trajectories.RefParams` from the config.

Keys (see docs/realism.md and the README key table): ``reference.type`` and, per type,

- ``sinusoid``: ``amplitude``, ``frequency`` (rad/s), ``phase`` (rad), ``offset`` (one number or one per
  output each);
- ``multisine``: ``terms: [{amplitude, frequency, phase}, ...]`` (each one number or one per output)
  and ``offset``;
- ``step``: ``initial`` (per output), ``steps: [{t, value}, ...]`` (absolute levels, times increasing),
  ``filter_order`` n ≥ 3, ``bandwidth`` a (rad/s);
- ``file``: ``file`` (a path, relative to the config's folder), ``smoothing`` α ≥ 0 (s³).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim.reference_file import reference_table
from fuzzy_mujoco.sim.trajectories import (
    REFERENCE_TYPES,
    RefParams,
    multisine_params,
    step_params,
    table_params,
)

MAX_TERMS = 64
MAX_STEPS = 10_000
MIN_FILTER_ORDER = 3  # r + 1 for r = 2: ÿ_d continuous


def _num(value: Any, key: str, positive: bool = False) -> float:
    if (
        isinstance(value, bool)
        or not isinstance(value, numbers.Real)
        or not math.isfinite(value)
        or (positive and not float(value) > 0)
    ):
        raise ConfigError(f"expected a finite number{' > 0' if positive else ''}, got {value!r}", key=key)
    return float(value)


def _vec(value: Any, p: int, key: str, positive: bool = False) -> np.ndarray:
    items = value if isinstance(value, (list, tuple)) else [value] * p
    if len(items) != p:
        raise ConfigError(f"expected one number or a list of {p}, got {len(items)} values", key=key)
    return np.array([_num(v, key, positive) for v in items])


def _list(value: Any, key: str, limit: int) -> list:
    if not isinstance(value, list) or not value or len(value) > limit:
        raise ConfigError(f"expected a list of 1 to {limit} entries, got {value!r}"[:200], key=key)
    for j, item in enumerate(value):
        if not isinstance(item, Mapping):
            raise ConfigError(f"expected a mapping, got {item!r}"[:200], key=f"{key}[{j}]")
    return value


def make_reference(
    section: Mapping[str, Any], p: int, duration: float | None = None, base_dir: str | Path | None = None
) -> RefParams:
    """RefParams of the ``reference`` section for ``p`` outputs over ``[0, duration]`` s."""
    kind = section.get("type", "sinusoid")
    if kind not in REFERENCE_TYPES:
        raise ConfigError(f"expected one of {', '.join(REFERENCE_TYPES)}, got {kind!r}", key="reference.type")
    if kind == "sinusoid":
        a, w, f = (
            _vec(section.get(k, d), p, f"reference.{k}")
            for k, d in (("amplitude", 1.0), ("frequency", 1.0), ("phase", 0.0))
        )
        return multisine_params(
            a[:, None], w[:, None], f[:, None], _vec(section.get("offset", 0.0), p, "reference.offset")
        )
    if kind == "multisine":
        terms = _list(section.get("terms"), "reference.terms", MAX_TERMS)
        cols = [
            [_vec(t.get(k, d), p, f"reference.terms[{j}].{k}") for j, t in enumerate(terms)]
            for k, d in (("amplitude", 1.0), ("frequency", 1.0), ("phase", 0.0))
        ]
        a, w, f = (np.stack(c, axis=1) for c in cols)
        return multisine_params(a, w, f, _vec(section.get("offset", 0.0), p, "reference.offset"))
    if kind == "step":
        steps = _list(section.get("steps"), "reference.steps", MAX_STEPS)
        times = np.array([_num(s.get("t"), f"reference.steps[{j}].t") for j, s in enumerate(steps)])
        if np.any(np.diff(times) <= 0):
            raise ConfigError("expected strictly increasing step times", key="reference.steps")
        levels = np.stack([_vec(s.get("value"), p, f"reference.steps[{j}].value") for j, s in enumerate(steps)])
        order = section.get("filter_order", MIN_FILTER_ORDER)
        if isinstance(order, bool) or not isinstance(order, int) or not MIN_FILTER_ORDER <= order <= 20:
            raise ConfigError(
                f"expected an integer in [{MIN_FILTER_ORDER}, 20] (n ≥ r + 1 so that ÿ_d is continuous), got {order!r}",
                key="reference.filter_order",
            )
        bandwidth = _num(section.get("bandwidth", 10.0), "reference.bandwidth", positive=True)
        return step_params(_vec(section.get("initial", 0.0), p, "reference.initial"), times, levels, order, bandwidth)
    name = section.get("file")
    if not isinstance(name, str) or not name:
        raise ConfigError(f"expected the path of a CSV file, got {name!r}", key="reference.file")
    path = Path(base_dir or ".") / name
    alpha = section.get("smoothing", 0.0)
    if (
        isinstance(alpha, bool)
        or not isinstance(alpha, numbers.Real)
        or not float(alpha) >= 0
        or not math.isfinite(alpha)
    ):
        raise ConfigError(f"expected a finite number >= 0 (s^3), got {alpha!r}", key="reference.smoothing")
    kind_code, knots, table = reference_table(path, p, float(alpha))
    if knots[0] > 0.0 or (duration is not None and knots[-1] < duration):
        raise ConfigError(
            f"expected samples covering [0, {duration}] s, got [{knots[0]}, {knots[-1]}]",
            key="reference.file",
            source=str(path),
        )
    return table_params(kind_code, knots, table)
