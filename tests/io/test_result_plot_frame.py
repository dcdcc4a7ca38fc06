"""``RunResult.plot`` and ``to_pandas`` at their edges (io/result.py): plot needs a saved run and hands its
folder and the chosen output folder to the plotter; a result with no rows is an empty frame indexed by t."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io.result import RunResult


def test_plot_before_save_says_to_save_first():
    with pytest.raises(FuzzyMujocoError) as info:
        RunResult("completed", "", {}, {}).plot()
    assert str(info.value) == "plot needs a run folder: call .save(path) first"


@pytest.mark.parametrize("out", [None, "figs"])
def test_plot_draws_the_run_folder_into_the_folder_asked_for(tmp_path, monkeypatch, out):
    import fuzzy_mujoco.viz.plotting as plotting

    calls = []

    def fake_plot_run(run_dir, out_dir=None):
        calls.append((run_dir, out_dir))
        return [str(Path(out_dir or run_dir) / "figure.png")]

    monkeypatch.setattr(plotting, "plot_run", fake_plot_run)
    result = RunResult("completed", "", {}, {}, run_dir=tmp_path / "run")
    target = None if out is None else tmp_path / out
    assert result.plot(target) == [(target or tmp_path / "run") / "figure.png"]
    assert calls == [(tmp_path / "run", target)]


def test_a_result_without_rows_is_an_empty_frame_indexed_by_t():
    pytest.importorskip("pandas")
    df = RunResult("interrupted", "stopped", {}, {}).to_pandas()
    assert len(df) == 0 and list(df.columns) == [] and df.index.name == "t"
    df = RunResult("completed", "", {"t": np.array([0.0, 0.5]), "e": np.zeros((2, 2))}, {}).to_pandas()
    assert df.index.tolist() == [0.0, 0.5] and list(df.columns) == ["e1", "e2"]
