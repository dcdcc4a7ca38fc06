"""The one bounded run-folder reader (issue 18): load_run, compare and plot read a run folder through
fuzzy_mujoco.io.run_folder, which refuses what would cost more than a run could have written."""

from __future__ import annotations

import json
import zipfile

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io import run_folder as rf


def _folder(tmp_path, series=None, metrics=None):
    d = tmp_path / "r"
    d.mkdir()
    np.savez(d / "timeseries.npz", **(series or {"t": np.arange(3.0), "e": np.zeros((3, 2))}))
    (d / "metrics.json").write_text(json.dumps(metrics or {"status": "completed"}))
    (d / "config.yaml").write_text("sim: {timestep: 0.001}\n")
    return d


def test_a_deflated_series_that_expands_past_the_bound_is_refused_before_it_is_read(tmp_path, monkeypatch):
    d = _folder(tmp_path)
    big = np.zeros(2_000_000)  # 16 MB of zeros deflate to a few kB
    np.savez_compressed(d / "timeseries.npz", t=big, e=big)
    assert (d / "timeseries.npz").stat().st_size < 100_000
    monkeypatch.setattr(rf, "MAX_SERIES_BYTES", 10_000_000)
    loads = []
    monkeypatch.setattr(rf.np, "load", lambda *a, **k: loads.append(a) or pytest.fail("read"))
    with pytest.raises(FuzzyMujocoError, match=r"timeseries.npz: 2 arrays, .* GiB uncompressed; refusing"):
        rf.read_run(d)
    assert loads == []


def test_only_the_asked_series_count_and_are_read(tmp_path):
    d = _folder(tmp_path, {"t": np.arange(4.0), "e": np.ones((4, 2)), "x": np.zeros((4, 4))})
    metrics, series = rf.read_run(d, ("t", "e"))
    assert metrics == {"status": "completed"} and sorted(series) == ["e", "t"]
    assert sorted(rf.read_run(d)[1]) == ["e", "t", "x"]


def test_a_huge_or_malformed_metrics_or_config_file_is_one_line_error(tmp_path):
    d = _folder(tmp_path)
    (d / "metrics.json").write_text(" " * (rf.MAX_TEXT_BYTES + 1) + "{}")
    with pytest.raises(FuzzyMujocoError, match="metrics.json: larger than"):
        rf.read_metrics(d)
    (d / "metrics.json").write_text("[1, 2]")
    with pytest.raises(FuzzyMujocoError, match="expected a JSON object"):
        rf.read_metrics(d)
    (d / "config.yaml").write_text("!!python/object:os.system {}\n")
    with pytest.raises(FuzzyMujocoError, match="config.yaml: cannot read"):
        rf.read_config_tree(d)


def test_an_npz_with_pickled_objects_is_refused(tmp_path):
    d = _folder(tmp_path)
    with zipfile.ZipFile(d / "timeseries.npz", "w") as zf, zf.open("t.npy", "w") as f:
        np.lib.format.write_array(f, np.array([{"a": 1}], dtype=object), allow_pickle=True)
    with pytest.raises(FuzzyMujocoError, match="timeseries.npz: cannot read the series"):
        rf.read_run(d)


def test_load_run_compare_and_plot_read_through_the_same_bounded_reader(tmp_path, monkeypatch):
    from fuzzy_mujoco.study.compare import load_run as compare_load
    from fuzzy_mujoco.viz.plotting import read_series

    d = fm.run(None, ["sim.duration=0.01"], out=tmp_path / "real").run_dir
    seen = []
    real = rf.read_series_file
    monkeypatch.setattr(rf, "read_series_file", lambda *a, **k: seen.append(a[0]) or real(*a, **k))
    back = fm.load_run(d)
    assert back.metrics["tail_window"] == pytest.approx([0.008, 0.01]) and back.config["sim"]["duration"] == 0.01
    assert compare_load(d)["metrics"]["status"] == "completed"
    assert "theta_norm" in read_series(d / "timeseries.npz")
    assert [p.name for p in seen] == ["timeseries.npz"] * 3


@pytest.mark.parametrize(
    "sets", [[], ["controller.type=nussbaum", "plant.type=academic"], ["reference.amplitude=[0.5, 0.25]"]]
)
def test_config_yaml_is_pyyamls_safe_dump_whichever_emitter(sets):
    """libyaml's emitter (when PyYAML has it) writes the built-in configs' very text, and any config reads
    back equal (it folds long escaped non-ASCII strings at other places than PyYAML's own emitter)."""
    import yaml

    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.io.run_folder import _plain, dump_config

    cfg = load_config(None, sets)
    assert dump_config(cfg) == yaml.safe_dump(_plain(cfg), sort_keys=False, default_flow_style=None)
    odd = {**cfg, "note": "θ₀ = 0 — a long line " * 8, "rows": [[1e-300, float("inf"), -0.0]] * 3}
    assert yaml.safe_load(dump_config(odd)) == _plain(odd)
