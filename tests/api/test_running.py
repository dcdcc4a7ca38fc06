"""The public Python API (issue 9): fm.run, RunResult.save/plot/to_pandas, fm.load_run, the catalog."""

from __future__ import annotations

import json
import subprocess
import sys

import numpy as np
import pytest
import yaml

import fuzzy_mujoco as fm
from fuzzy_mujoco.config.loader import load_config as load_file
from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError
from fuzzy_mujoco.io.resources import config_path

SHORT = ["sim.duration=0.05"]


@pytest.fixture(scope="module")
def short_run():
    return fm.run("paper/ex1_controller1", overrides=SHORT)


def test_run_by_packaged_name_matches_the_file(short_run):
    r = short_run
    assert r.status == "completed" and r.message == ""
    assert r.config == load_file(config_path("paper/ex1_controller1.yaml"), SHORT)
    assert r.series["e"].shape == (50, 2) and r.series["t"][0] == 0.0
    np.testing.assert_allclose(r.metrics["rms_error_tail"],
                               np.sqrt(np.mean(r.series["e"][r.series["t"] >= 0.75 * 0.05] ** 2, axis=0)))
    assert r.run_dir is None  # no folder unless asked


def test_run_accepts_a_path_a_dict_a_loaded_config_and_dict_overrides(short_run, tmp_path):
    by_path = fm.run(config_path("paper/ex1_controller1.yaml"), overrides={"sim.duration": 0.05})
    loaded = fm.load_config("paper/ex1_controller1.yaml", SHORT)
    by_loaded = fm.run(loaded)
    raw = yaml.safe_load(config_path("paper/ex1_controller1.yaml").read_text())
    by_dict = fm.run(raw, overrides={"sim.duration": 0.05})
    for r in (by_path, by_loaded, by_dict):
        assert r.config == short_run.config
        np.testing.assert_array_equal(r.series["u"], short_run.series["u"])


def test_dict_overrides_keep_their_types():
    cfg = fm.load_config(overrides={"sim.duration": 0.05, "output.rerun": "off", "controller.k1": np.float64(0.2)})
    assert cfg["sim"]["duration"] == 0.05 and cfg["controller"]["k1"] == [0.2, 0.2]


@pytest.mark.parametrize("overrides, fragment", [
    ("sim.duration=5", "expected a list of KEY=VALUE strings or a dict of dotted keys, got the string"),
    ([5], "the item 5 is not a string"),
    ({1: 2}, "the key 1 is not a dotted key"),
    (["sim.duration"], "expected KEY=VALUE, got 'sim.duration' (no '=')"),
    (42, "got int"),
    ({"sim.duration": object()}, "sim.duration: expected a YAML value"),
])
def test_bad_overrides_are_one_line_config_errors(overrides, fragment):
    with pytest.raises(ConfigError) as info:
        fm.run(overrides=overrides)
    assert fragment in str(info.value) and "\n" not in str(info.value)


def test_unknown_name_is_a_config_error_listing_the_packaged_ones():
    with pytest.raises(ConfigError) as info:
        fm.run("paper/ex9_controller9")
    msg = str(info.value)
    assert msg.startswith("paper/ex9_controller9: file not found, and not a packaged experiment")
    assert "paper/ex1_controller3" in msg
    with pytest.raises(ConfigError, match="expected a path, a packaged experiment name, a dict"):
        fm.run(3.5)  # type: ignore[arg-type]


def test_save_and_load_run_round_trip(short_run, tmp_path):
    folder = short_run.save(tmp_path / "my-run")
    assert folder == tmp_path / "my-run" == short_run.run_dir
    assert sorted(p.name for p in folder.iterdir()) == ["config.yaml", "metrics.json", "timeseries.npz"]
    back = fm.load_run(folder)
    assert back.config == short_run.config and back.status == "completed"
    assert back.metrics == json.loads(json.dumps(short_run.metrics))
    assert set(back.series) == set(short_run.series)
    for k, v in short_run.series.items():
        np.testing.assert_array_equal(back.series[k], v)
    with pytest.raises(FuzzyMujocoError, match="already exists"):
        short_run.save(folder)
    assert not list(tmp_path.glob(".*partial*"))


def test_run_with_out_writes_what_the_cli_writes(tmp_path):
    r = fm.run(overrides=SHORT, out=tmp_path / "api")
    from fuzzy_mujoco.cli.main import main

    assert main(["run", "--quiet", "--set", SHORT[0], "--out", str(tmp_path / "cli")]) == 0
    api, cli = fm.load_run(tmp_path / "api"), fm.load_run(tmp_path / "cli")
    assert api.config == cli.config == r.config
    drop = {"wall_time_s"}
    assert {k: v for k, v in api.metrics.items() if k not in drop} == {k: v for k, v in cli.metrics.items()
                                                                        if k not in drop}
    np.testing.assert_array_equal(api.series["e"], cli.series["e"])


def test_metrics_carry_the_tracking_verdict_and_the_peak_after_the_first_step(short_run):
    m = short_run.metrics
    tail = m["rms_error_tail"]
    assert m["tracking_tolerance"] == 0.05
    assert m["tracking"] is (max(tail) <= 0.05)
    u = np.abs(short_run.series["u"])
    assert m["max_abs_torque_after_first_step"] == pytest.approx(u[1:].max(axis=0).tolist())
    assert m["max_abs_torque"] == pytest.approx(u.max(axis=0).tolist())


def test_to_pandas_has_one_column_per_output(short_run):
    pd = pytest.importorskip("pandas")
    df = short_run.to_pandas()
    assert isinstance(df, pd.DataFrame) and df.index.name == "t"
    np.testing.assert_array_equal(df["e2"].to_numpy(), short_run.series["e"][:, 1])
    np.testing.assert_array_equal(df.index.to_numpy(), short_run.series["t"])
    assert {"u1", "u2", "theta_norm1", "theta_norm2"} <= set(df.columns) and "t" not in df.columns


def test_to_pandas_without_pandas_names_the_install(short_run, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    with pytest.raises(FuzzyMujocoError, match="^to_pandas needs pandas: pip install pandas$"):
        short_run.to_pandas()


def test_plot_calls_plot_run_on_the_saved_folder(short_run, tmp_path, monkeypatch):
    import fuzzy_mujoco.viz.plotting as plotting

    calls = []
    monkeypatch.setattr(plotting, "plot_run", lambda run_dir, out=None: calls.append((run_dir, out)) or ["f.png"])
    with pytest.raises(FuzzyMujocoError, match="save"):
        fm.run(overrides=SHORT).plot()
    folder = short_run.save(tmp_path / "p")
    assert [str(p) for p in short_run.plot()] == ["f.png"] and calls == [(folder, None)]


def test_catalog_lists_the_packaged_experiments_from_their_files():
    infos = fm.list_configs()
    names = [c.name for c in infos]
    assert names == sorted(names)
    assert [n for n in names if n.startswith("paper/")] == [f"paper/ex{i}_controller{j}" for i in (1, 2) for j in (1, 2, 3)]
    assert not [n for n in names if n.startswith("studies/")]  # sweep specs are not experiments
    for c in infos:
        data = yaml.safe_load(c.path.read_text())
        assert (c.plant, c.controller, c.timestep) == (data["plant"]["type"], data["controller"]["type"],
                                                        data["sim"]["timestep"])
    fig = {c.name: c.figure for c in infos}
    assert fig["paper/ex1_controller3"] == "Example 1, Section 5.1(c), Fig. 4"
    assert fig["paper/ex2_controller1"] == "Example 2, Section 5.2(a), Fig. 5"
    assert {"direct", "indirect", "nussbaum", "pd"} <= {c.name for c in fm.list_controllers()}
    assert {"arm", "academic"} <= {p.name for p in fm.list_plants()}


def test_public_names_are_exported_and_typed():
    for name in fm.__all__:
        assert getattr(fm, name) is not None, name
    import inspect

    sig = inspect.signature(fm.run)
    assert all(p.annotation is not inspect.Parameter.empty for p in sig.parameters.values())
    assert sig.return_annotation is not inspect.Signature.empty
    with pytest.raises(AttributeError):
        fm.no_such_thing  # noqa: B018


def test_import_is_cheap():
    code = ("import sys, fuzzy_mujoco; heavy = [m for m in ('numba', 'rerun', 'mujoco', 'matplotlib', 'numpy') "
            "if m in sys.modules]; print(heavy)")
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=60)
    assert proc.returncode == 0 and proc.stdout.strip() == "[]", proc.stdout + proc.stderr


def test_an_unknown_key_in_dict_overrides_names_the_nearest_one():
    with pytest.raises(ConfigError, match=r"sim\.timestepp: unknown key \(did you mean 'timestep'\?\)"):
        fm.run(overrides={"sim.timestepp": 0.001})
