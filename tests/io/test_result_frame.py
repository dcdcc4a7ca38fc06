"""``RunResult`` as a plain record: built from its four required fields it has an empty ``extra`` of its
own, and ``to_pandas`` gives one column per output, a one-column series (ζ) under its own name."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.io.result import RunResult


def test_a_result_built_from_its_required_fields_has_its_own_empty_extra():
    a = RunResult("completed", "", {}, {})
    b = RunResult("completed", "", {}, {})
    assert a.extra == {} and a.config is None and a.run_dir is None and a.wall_time == 0.0
    a.extra["note"] = 1
    assert b.extra == {}  # not one dict shared by every result


def test_to_pandas_has_a_column_per_output_and_one_for_a_single_column_series():
    pytest.importorskip("pandas")
    t = np.array([0.0, 0.001, 0.002])
    e = np.array([[0.1, -0.2], [0.3, -0.4], [0.5, -0.6]])
    zeta = np.array([0.0, 0.25, 0.5])
    df = RunResult("completed", "", {"t": t, "e": e, "zeta": zeta, "zeta2": zeta[:, None]}, {}).to_pandas()
    assert list(df.columns) == ["e1", "e2", "zeta", "zeta2"] and df.index.name == "t"
    np.testing.assert_array_equal(df.index.to_numpy(), t)
    np.testing.assert_array_equal(df["e2"].to_numpy(), e[:, 1])
    np.testing.assert_array_equal(df["zeta"].to_numpy(), zeta)
    np.testing.assert_array_equal(df["zeta2"].to_numpy(), zeta)  # an (n, 1) series is one column too
