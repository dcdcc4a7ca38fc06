"""What a run produced: :class:`RunResult`, the object :func:`fuzzy_mujoco.run` returns."""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np


@dataclass
class RunResult:
    """What a run produced: status, message, the time series and the metrics."""

    status: str
    message: str
    series: dict[str, np.ndarray]
    metrics: dict[str, Any]
    wall_time: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)
