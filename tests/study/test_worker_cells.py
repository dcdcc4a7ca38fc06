"""A row's cells (study/worker.py cell, metric_cells): the format, whatever the value's type."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest

from fuzzy_mujoco.errors import one_line
from fuzzy_mujoco.study.worker import cell, metric_cells


def _cell(value):
    """The cell format, written out plainly: the specification the fast paths keep."""
    if value is None:
        return ""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        if math.isfinite(value):
            return repr(value)
        return "nan" if math.isnan(value) else ("inf" if value > 0 else "-inf")
    if isinstance(value, int):
        return str(value)
    if isinstance(value, (list, tuple, dict)):
        return json.dumps(value, separators=(",", ":"))
    return one_line(str(value))


VALUES = [
    None, True, False, 0.0, -0.0, 0.1, 1e300, 5e-324, math.inf, -math.inf, math.nan, 3, -7, 2**70,
    np.float64(0.25), np.float64(math.nan), np.float32(0.1), np.int64(4), [1.0, 2], (3,), {"a": [1, 2.5]},
    "positive", "", "two\nlines\x00", "tab\there", "ünïcode ✓",
]  # fmt: skip


@pytest.mark.parametrize("value", VALUES, ids=[repr(v)[:20] for v in VALUES])
def test_cell_is_its_format(value):
    assert cell(value) == _cell(value)


def test_metric_cells_one_cell_per_scalar_and_per_output():
    metrics = {
        "status": "completed", "message": "", "t_end": 1.0, "wall_time_s": 0.1,
        "rms_error": [0.5, np.float64(0.25)], "n_steps": 20, "flags": [True, 1], "D": [1, 2],
        "tracking": False, "G_definite": "positive", "worst": None, "nested": [[1.0]], "arr": np.zeros(2),
        "x_nan": [math.nan, -math.inf], "engine": "compiled",
    }  # fmt: skip
    assert metric_cells(metrics) == {
        "rms_error.1": "0.5", "rms_error.2": "0.25", "n_steps": "20", "flags.1": "true", "flags.2": "1.0",
        "D.1": "1.0", "D.2": "2.0", "tracking": "false", "G_definite": "positive", "worst": "",
        "x_nan.1": "nan", "x_nan.2": "-inf", "engine": "compiled",
    }  # fmt: skip
