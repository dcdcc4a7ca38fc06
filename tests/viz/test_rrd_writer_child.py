"""The ``run.rrd`` writer child stays light: it gets the run's facts from its parent, never rebuilds the
experiment (no numba, no stages, no config loader), gets the 3D frames posed (no MuJoCo), and still writes
the plant's D and leading minors, and the same recording as a sink in the simulating process."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.cli.main import main
from fuzzy_mujoco.viz import rrd_writer

HEAVY = (
    "mujoco",  # the parent poses the frames (viz/rrd_batch.py)
    "yaml",
    "numba",
    "pandas",
    "fuzzy_mujoco.sim",
    "fuzzy_mujoco.config",
    "fuzzy_mujoco.controllers",
    "fuzzy_mujoco.plants",
)


@pytest.fixture(scope="module")
def child_run(tmp_path_factory):
    """Controller 3 on Example 1 for 1 s at 1 ms with --rerun save, the child's modules listed."""
    tmp = tmp_path_factory.mktemp("child")
    listing = tmp / "modules.txt"
    with pytest.MonkeyPatch.context() as mp:
        mp.setenv(rrd_writer.MODULES_HOOK, str(listing))
        out = tmp / "c3"
        argv = ["run", "--quiet", "--rerun", "save", "--out", str(out)]
        for s in ("controller.type=nussbaum", "sim.duration=1.0", "sim.timestep=0.001"):
            argv += ["--set", s]
        assert main(argv) in (0, 3)
    return out, set(listing.read_text().split())


def test_the_writer_child_imports_neither_mujoco_nor_numba_nor_the_stages(child_run):
    """Nor pandas, which pyarrow would import (~0.7 s) to ask whether an array is a DataFrame."""
    _, modules = child_run
    assert "rerun" in modules and "numpy" in modules  # the hook saw the child's real imports
    heavy = sorted(m for m in modules if any(m == h or m.startswith(h + ".") for h in HEAVY))
    assert heavy == []


def test_the_childs_plant_diagnostics_are_the_plants_true_D_and_minors(child_run):
    from rerun.chunk import RrdReader

    from fuzzy_mujoco.config.loader import load_plan
    from fuzzy_mujoco.sim.experiment import Experiment
    from fuzzy_mujoco.viz.rerun_log import PLANT_RATE, minors_and_D

    out, _ = child_run
    plan = load_plan(out / "config.yaml")
    plant = Experiment.from_config(plan).plant
    with np.load(out / "timeseries.npz") as z:
        x = z["x"]
    every = int(round(1.0 / (PLANT_RATE * plan.sim.timestep)))
    rows = np.arange(0, len(x), every)
    minors, D = minors_and_D(np.stack([plant.gain_matrix(x[k]) for k in rows]))

    def read(path):
        steps, vals = [], []
        for chunk in RrdReader(out / "run.rrd").stream().to_chunks():
            if chunk.entity_path == path and not chunk.is_static:
                batch = chunk.to_record_batch()
                steps += batch.column("step").to_pylist()
                vals += batch.column("Scalars:scalars").to_pylist()
        order = np.argsort(steps)
        return np.asarray(steps)[order], np.asarray(vals, float)[order]

    steps_D, got_D = read("/plant/D")
    steps_m, got_m = read("/plant/minors")
    assert steps_D.tolist() == rows.tolist() == steps_m.tolist()
    np.testing.assert_array_equal(got_D, D)
    np.testing.assert_allclose(got_m, minors, rtol=1e-9)  # gain_matrices: the same G to round-off


def _fingerprint(rrd) -> dict[str, list[str]]:
    """Every row of every entity (its timelines and components, no row ids), sorted: what a viewer shows."""
    import json

    from rerun.chunk import RrdReader

    out: dict[str, list[str]] = {}
    for chunk in RrdReader(rrd).stream().to_chunks():
        if chunk.entity_path == "/__properties":  # the recording's start time
            continue
        cols = chunk.to_record_batch().to_pydict()
        cols = {k: v for k, v in cols.items() if "RowId" not in k}
        n = len(next(iter(cols.values())))
        rows = out.setdefault(f"{chunk.entity_path} static={chunk.is_static}", [])
        rows += [json.dumps({k: v[i] for k, v in cols.items()}, sort_keys=True, default=str) for i in range(n)]
    return {k: sorted(v) for k, v in out.items()}


def test_the_childs_recording_is_the_one_a_sink_in_the_simulating_process_writes(child_run, tmp_path):
    """The parent's row choice and posing (rrd_batch) against RerunSink's own, with the model, in one process."""
    from fuzzy_mujoco.config.loader import load_plan
    from fuzzy_mujoco.sim.engine import run as simulate
    from fuzzy_mujoco.sim.experiment import Experiment
    from fuzzy_mujoco.viz.rerun_log import RerunSink, SinkOptions

    out, _ = child_run
    plan = load_plan(out / "config.yaml")
    exp = Experiment.from_config(plan)
    here = tmp_path / "here.rrd"
    sink = RerunSink("save", path=here, experiment=exp, options=SinkOptions.of(plan, recording_id=out.name))
    simulate(plan, experiment=exp, sinks=(sink,))
    sink.close()
    child, ours = _fingerprint(out / "run.rrd"), _fingerprint(here)
    assert any(k.startswith("/scene/actual/link2/") for k in child) and "/plant/D static=False" in child
    assert child.keys() == ours.keys()
    for k in ours:
        assert child[k] == ours[k], k


def test_the_childs_blueprint_keeps_the_legend_corner(child_run):
    """pyarrow's check for pandas once failed in the child (``sys.modules["pandas"] = None``), and rerun
    dropped the first value it was converting, with a warning: the plot legends' corner."""
    from rerun.chunk import RrdReader

    out, _ = child_run
    reader = RrdReader(out / "run.rrd")
    corners = []
    for chunk in reader.stream(store=reader.blueprints()[0]).to_chunks():
        batch = chunk.to_record_batch()
        if "PlotLegend:corner" in batch.schema.names:
            corners += batch.column("PlotLegend:corner").to_pylist()
    assert corners and all(c for c in corners)  # each panel's legend has its corner (RightTop)
