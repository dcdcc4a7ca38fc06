"""Fixtures of the sweep tests: ``plan``, the Plan of the three-run grid the results-table tests share
(tests/study/test_table_rules.py, test_resume_table.py), with its spec, swept keys and canonical header."""

from __future__ import annotations

import pytest

GRID = {"base": "paper/ex1_controller1", "grid": {"controller.k1": [0.1, 0.2, 0.3]}}
SWEPT = ["controller.k1"]
HEADER = ["run", "controller.k1", "status", "t_end", "rms_error.0", "wall_time_s", "message"]


@pytest.fixture(scope="module")
def plan():
    """The :class:`~fuzzy_mujoco.study.expand.Plan` of :data:`GRID`."""
    from fuzzy_mujoco.study.driver import load_spec
    from fuzzy_mujoco.study.expand import Plan

    return Plan(load_spec(GRID))
