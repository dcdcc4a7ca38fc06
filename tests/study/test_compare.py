"""``compare``: metrics tables, overlay figures and a side-by-side recording of runs; plots of sweeps."""

from __future__ import annotations

import csv
import json

import numpy as np
import pytest

from fuzzy_mujoco.study.compare import compare, entity, labels
from fuzzy_mujoco.study.driver import run_sweep

SPEC = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.5"],
        "grid": {"controller.adaptation.sigma": [0.005, 0.05], "controller.k0": [0.1, 0.2]},
        "samples": {"n": 2, "seed": 3, "plant.params.me": {"uniform": [1.0, 4.0]}}, "per_run_folders": True}


@pytest.fixture(scope="module")
def swept(tmp_path_factory):
    out = tmp_path_factory.mktemp("cmp") / "s"
    run_sweep(SPEC, out=out, workers=1)
    return out


def test_runs_are_labelled_by_what_differs(swept):
    from fuzzy_mujoco.study.compare import load_run

    runs = [load_run(swept / "runs" / f"{i:06d}") for i in (0, 2)]
    assert labels(runs, None) == ["direct, controller.k0=0.1", "direct, controller.k0=0.2"]
    assert labels(runs, "plant.params.me")[0].startswith("plant.params.me=")
    assert entity("controller.k0=[0.1, 0.1]", 3) == "/run_03_controller.k0_0.1_0.1"


def test_compare_runs_writes_table_overlay_and_one_rrd(swept, tmp_path):
    pytest.importorskip("matplotlib")
    dirs = [swept / "runs" / f"{i:06d}" for i in (0, 2, 4)]
    written = compare(dirs, out=tmp_path / "c", rerun="save")
    names = sorted(p.name for p in written)
    assert names == ["compare.rrd", "overlay.png", "runs.csv", "runs.md"]
    with open(tmp_path / "c" / "runs.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    for d, r in zip(dirs, rows):
        m = json.loads((d / "metrics.json").read_text())
        assert float(r["rms_error_tail.1"]) == m["rms_error_tail"][0] and r["status"] == m["status"]
    md = (tmp_path / "c" / "runs.md").read_text().splitlines()
    assert len(md) == 2 + 3 and md[0].startswith("| run | folder | status | t_end | rms_error.1")
    from rerun.chunk import RrdReader

    paths = {str(c.entity_path) for c in RrdReader(str(tmp_path / "c" / "compare.rrd")).stream().to_chunks()}
    for i in range(3):
        assert any(p.startswith(f"/run_{i:02d}_") and p.endswith("/e") for p in paths), paths
        assert any(p.startswith(f"/run_{i:02d}_") and p.endswith("/theta_norm") for p in paths)


def test_compare_sweep_writes_per_point_table_and_plots(swept, tmp_path):
    pytest.importorskip("matplotlib")
    import shutil

    table_only = tmp_path / "s"  # the sweep without its run folders: no overlay, only the sweep's plots
    table_only.mkdir()
    for name in ("results.csv", "sweep.yaml"):
        shutil.copy(swept / name, table_only / name)
    written = compare([table_only], out=tmp_path / "c", metric="rms_error_tail.2")
    names = {p.name for p in written}
    assert names == {"s_points.csv", "s_points.md", "s_rms_error_tail.2_heatmap.png", "s_rms_error_tail.2_box.png",
                     "s_rms_error_tail.2_vs_controller.adaptation.sigma.png", "s_rms_error_tail.2_vs_controller.k0.png",
                     "s_rms_error_tail.2_vs_plant.params.me.png"}
    with open(tmp_path / "c" / "s_points.csv", newline="") as f:
        points = list(csv.DictReader(f))
    with open(swept / "results.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(points) == 4 and all(p["runs"] == "2" for p in points)
    first = [float(r["rms_error_tail.2"]) for r in rows[:2]]  # point 0 = runs 0 and 1
    assert float(points[0]["mean rms_error_tail.2"]) == pytest.approx(np.mean(first), rel=1e-12)
    assert float(points[0]["max rms_error_tail.2"]) == max(first)
    from fuzzy_mujoco.study.compare import point_rows
    from fuzzy_mujoco.study.results import read_table

    by_k0 = point_rows(read_table(swept), ["controller.k0"], "rms_error_tail.1")  # what --by controller.k0 tabulates
    assert [(p["controller.k0"], p["runs"]) for p in by_k0] == [(0.1, 4), (0.2, 4)]


def test_compare_errors_are_one_line(swept, tmp_path):
    from fuzzy_mujoco.errors import FuzzyMujocoError

    with pytest.raises(FuzzyMujocoError, match="no such run or sweep folder"):
        compare([tmp_path / "nope"], out=tmp_path / "c")
    with pytest.raises(FuzzyMujocoError, match="no column 'nope.1'"):
        compare([swept], out=tmp_path / "c", metric="nope.1")
