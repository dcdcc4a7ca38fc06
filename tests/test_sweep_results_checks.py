"""The sweep table's readers and checks, one rule at a time (the rules of study/results.py, study/resume.py).

Each case states the rule from the module's docstring and checks it on a row or a file built in the test.
"""

from __future__ import annotations

import math

import pytest

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.study.results import parse_cell, read_table


@pytest.mark.parametrize(
    "text, value",
    [
        ("", None),
        ("true", True),
        ("false", False),
        ("0", 0),
        ("-12", -12),
        ("1.5", 1.5),
        ("1e-3", 1e-3),
        ("inf", math.inf),
        ("True", "True"),
        ("nan-ish", "nan-ish"),
        ("G_definite", "G_definite"),
    ],
)
def test_a_cell_reads_back_as_the_value_the_worker_wrote(text, value):
    got = parse_cell(text)
    assert got == value and type(got) is type(value)


def test_a_folder_without_results_csv_is_not_a_sweep(tmp_path):
    with pytest.raises(FuzzyMujocoError, match=r": no results\.csv; not a sweep folder$"):
        read_table(tmp_path)
