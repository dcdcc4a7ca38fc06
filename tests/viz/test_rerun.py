"""``--rerun save`` read back with rerun's own reader: rows, values, the blueprint and the 3D scene."""

from __future__ import annotations

import numpy as np
import pytest
import rerun  # noqa: E402,F401  (a core dependency)
from rerun.chunk import RrdReader  # noqa: E402

from fuzzy_mujoco.cli.main import main  # noqa: E402
from fuzzy_mujoco.config.loader import load_config  # noqa: E402
from fuzzy_mujoco.sim.engine import run as simulate  # noqa: E402
from fuzzy_mujoco.sim.experiment import Experiment  # noqa: E402
from fuzzy_mujoco.viz.rerun_log import FRAME_RATE, PLANT_RATE, STREAMS, RerunSink, SinkOptions  # noqa: E402

CORE = {"/errors/e": "e", "/errors/e_dot": "e_dot", "/control/u": "u", "/adaptation/theta_norm": "theta_norm"}
NUSSBAUM = {"/nussbaum/zeta": "zeta", "/nussbaum/N": "N"}


def read_entity(rrd, path: str, component: str = "Scalars:scalars") -> tuple[np.ndarray, np.ndarray, list]:
    """(steps, sim_time in ns, values per row) of the temporal chunks of one entity, sorted by step."""
    steps, times, values = [], [], []
    for chunk in RrdReader(rrd).stream().to_chunks():
        if chunk.entity_path != path or chunk.is_static:
            continue
        batch = chunk.to_record_batch()
        if component not in batch.schema.names:
            continue
        steps.append(np.asarray(batch.column("step").to_pylist(), dtype=np.int64))
        times.append(np.asarray(batch.column("sim_time").cast("int64").to_pylist(), dtype=np.int64))
        values += batch.column(component).to_pylist()
    if not steps:
        return np.empty(0, np.int64), np.empty(0, np.int64), []
    steps, times = np.concatenate(steps), np.concatenate(times)
    order = np.argsort(steps, kind="stable")
    return steps[order], times[order], [values[i] for i in order]


def rotate_z(q_xyzw) -> np.ndarray:
    """The unit z axis rotated by a quaternion in rerun's (x, y, z, w) order."""
    x, y, z, w = q_xyzw
    return np.array([2 * (x * z + w * y), 2 * (y * z - w * x), 1 - 2 * (x * x + y * y)])


def static_entities(rrd) -> set[str]:
    return {c.entity_path for c in RrdReader(rrd).stream().to_chunks() if c.is_static}


def run(tmp_path, name: str, *sets: str) -> tuple:
    out = tmp_path / name
    argv = ["run", "--quiet", "--rerun", "save", "--out", str(out)]
    for s in sets:
        argv += ["--set", s]
    assert main(argv) in (0, 3)  # completed, or diverged with every row kept
    with np.load(out / "timeseries.npz") as z:
        series = {k: z[k] for k in z.files}
    return out, series


@pytest.fixture(scope="module")
def nussbaum_run(tmp_path_factory):
    """Controller 3 on Example 1 for 1 s at 1 ms (not its recommended 0.2 ms), every step streamed."""
    return run(tmp_path_factory.mktemp("rr"), "c3", "controller.type=nussbaum", "sim.duration=1.0",
               "sim.timestep=0.001")


def test_every_core_stream_has_every_row_and_the_same_values(nussbaum_run):
    out, series = nussbaum_run
    n = series["t"].shape[0]
    assert n > 100
    for path, key in {**CORE, **NUSSBAUM}.items():
        steps, times, values = read_entity(out / "run.rrd", path)
        assert steps.tolist() == list(range(n)), path
        np.testing.assert_array_equal(times, np.round(series["t"] * 1e9).astype(np.int64), err_msg=path)
        expected = series[key].reshape(n, -1)
        np.testing.assert_array_equal(np.array(values, dtype=float), expected, err_msg=path)


def test_decimated_streams_keep_every_kth_step_while_the_npz_keeps_all(tmp_path):
    out, series = run(tmp_path, "dec", "sim.duration=0.5", "output.rerun_every=7")
    n = series["t"].shape[0]
    assert n == 500
    for path, key in CORE.items():
        steps, _, values = read_entity(out / "run.rrd", path)
        assert steps.tolist() == list(range(0, n, 7)), path
        np.testing.assert_array_equal(np.array(values, dtype=float), series[key][steps], err_msg=path)


def test_decimation_is_uniform_across_chunk_boundaries(tmp_path):
    cfg = load_config(None, ["sim.duration=0.2"])
    exp = Experiment.from_config(cfg)
    sink = RerunSink("save", path=tmp_path / "run.rrd", experiment=exp, options=SinkOptions(every=3, recording_id="chunks"))
    result = simulate(cfg, experiment=exp, sinks=(sink,), chunk=7)  # chunk edges are not multiples of 3
    sink.close()
    steps, _, values = read_entity(tmp_path / "run.rrd", "/errors/e")
    assert steps.tolist() == list(range(0, 200, 3))
    np.testing.assert_array_equal(np.array(values), result.series["e"][steps])
    frame_every = round(1 / (FRAME_RATE * 0.001))
    tf_steps, _, _ = read_entity(tmp_path / "run.rrd", "/scene/actual/link1/link1_visual", "Capsules3D:translations")
    assert tf_steps.tolist() == list(range(0, 200, frame_every))


def test_series_are_named_per_output(nussbaum_run):
    out, _ = nussbaum_run
    names = {}
    for chunk in RrdReader(out / "run.rrd").stream().to_chunks():
        batch = chunk.to_record_batch()
        if chunk.is_static and "SeriesLines:names" in batch.schema.names:
            names[chunk.entity_path] = batch.column("SeriesLines:names").to_pylist()[0]
    assert names["/errors/e"] == ["e1", "e2"]
    assert names["/errors/e_dot"] == ["ė1", "ė2"]
    assert names["/control/u"] == ["u1", "u2"]
    assert names["/nussbaum/N"] == ["N(ζ)"]
    assert names["/nussbaum/zeta_dot"] == ["ζ̇"]
    assert "/plant/x" not in names and "/errors/v" not in names  # in timeseries.npz only


def _readme_paths() -> list[str]:
    """Entity paths of docs/inspecting.md's rerun table (backticked, in the rows after "| path | signal |")."""
    import re
    from pathlib import Path

    text = (Path(__file__).resolve().parents[2] / "docs" / "inspecting.md").read_text(encoding="utf-8")
    table = text[text.index("| path | signal |"):]
    table = table[: table.index("\n\n")]
    return re.findall(r"`(/[^`]+)`", table)


def _documented(path: str, documented: list[str]) -> bool:
    for doc in documented:
        if "<" in doc or doc.endswith("..."):
            prefix = doc.split("<")[0].removesuffix("...")
            if path.startswith(prefix):
                return True
        elif path == doc:
            return True
    return False


def test_every_streamed_entity_is_in_the_readme_table(nussbaum_run):
    """The recording of controller 3 against the docs' table (not STREAMS against itself)."""
    out, _ = nussbaum_run
    documented = _readme_paths()
    assert len(documented) >= 15
    recorded = {c.entity_path for c in RrdReader(out / "run.rrd").stream().to_chunks()
                if not c.is_static and not c.entity_path.startswith("/scene/")}
    assert {"/errors/e", "/errors/e_dot", "/errors/S", "/outputs/y", "/outputs/yd", "/control/u", "/control/d",
            "/adaptation/theta_norm", "/nussbaum/zeta", "/nussbaum/N", "/nussbaum/zeta_dot", "/plant/D",
            "/plant/minors"} <= recorded
    undocumented = sorted(p for p in recorded if not _documented(p, documented))
    assert undocumented == []
    for key, (path, _) in STREAMS.items():  # every stream the sink can send is documented by name
        assert path in documented, key


def test_the_blueprint_is_stored_with_the_papers_panels(nussbaum_run):
    out, _ = nussbaum_run
    reader = RrdReader(out / "run.rrd")
    (blueprint,) = reader.blueprints()  # a separate blueprint store in the same file
    assert blueprint.application_id == reader.recordings()[0].application_id
    chunks = list(reader.stream(store=blueprint).to_chunks())
    paths = {c.entity_path for c in chunks}
    assert "/viewport" in paths
    names, classes, origins = [], [], []
    for c in chunks:
        batch = c.to_record_batch()
        cols = batch.schema.names
        for col, acc in (("ViewBlueprint:display_name", names), ("ViewBlueprint:class_identifier", classes),
                         ("ViewBlueprint:space_origin", origins)):
            if col in cols:
                acc += [v for v in batch.column(col).to_pylist() if v]
    names = [n[0] if isinstance(n, list) else n for n in names]
    classes = [n[0] if isinstance(n, list) else n for n in classes]
    for prefix in ("(a) e1 and ė1", "(b) e2 and ė2", "(c) control u", "(d) ‖θ‖", "(e) N(ζ)", "(f) ζ"):
        assert any(n.startswith(prefix) for n in names), (prefix, names)
    assert "3D" in classes and classes.count("TimeSeries") >= 6
    # panel (a) shows only the first series of /errors/e and /errors/e_dot
    vis = [c.to_record_batch() for c in chunks if c.entity_path.endswith("/overrides/errors/e/visualizers")
           or "/overrides/errors/e/visualizers/" in c.entity_path]
    flat = [v for b in vis if "SeriesLines:visible_series" in b.schema.names
            for v in b.column("SeriesLines:visible_series").to_pylist()]
    assert [True, False] in flat and [False, True] in flat


def test_the_3d_scene_has_links_joints_a_ghost_and_a_trail(nussbaum_run):
    out, series = nussbaum_run
    rrd = out / "run.rrd"
    static = static_entities(rrd)
    for which in ("actual", "desired"):
        assert {f"/scene/{which}/link1/link1_visual", f"/scene/{which}/link2/link2_visual",
                f"/scene/{which}/link1/joint_shoulder", f"/scene/{which}/link2/joint_elbow"} <= static
    n = series["t"].shape[0]
    frames = len(range(0, n, round(1 / (FRAME_RATE * 0.001))))
    for which, key in (("actual", "y"), ("desired", "yd")):
        # the elbow sits at l1·(cos q1, sin q1, 0), and link 2's capsule starts there
        steps, _, elbow = read_entity(rrd, f"/scene/{which}/link2/joint_elbow", "Points3D:positions")
        assert len(steps) == frames
        q1 = series[key][steps, 0]
        expected = np.c_[np.cos(q1), np.sin(q1), np.zeros_like(q1)]
        np.testing.assert_allclose(np.array(elbow).reshape(-1, 3), expected, atol=1e-9)
        # link 2's capsule (1 m, from the elbow to the end point): either end may be its start
        _, _, start = read_entity(rrd, f"/scene/{which}/link2/link2_visual", "Capsules3D:translations")
        _, _, quat = read_entity(rrd, f"/scene/{which}/link2/link2_visual", "Capsules3D:quaternions")
        a = np.array(start).reshape(-1, 3)
        b = a + np.array([rotate_z(qq[0]) for qq in quat])
        ends = np.c_[np.cos(q1) + np.cos(q1 + series[key][steps, 1]), np.sin(q1) + np.sin(q1 + series[key][steps, 1]),
                     np.zeros_like(q1)]
        straight = np.maximum(abs(a - expected).max(1), abs(b - ends).max(1))
        swapped = np.maximum(abs(a - ends).max(1), abs(b - expected).max(1))
        assert np.minimum(straight, swapped).max() < 1e-6
        # the trail: one segment per frame, from the previous frame's end point to this one's, where the end
        # point is l1·(cos q1, sin q1) + 1 m·(cos(q1+q2), sin(q1+q2)); z is lifted a little for drawing
        tsteps, _, strips = read_entity(rrd, f"/scene/trail/{which}", "LineStrips3D:strips")
        assert tsteps.tolist() == steps.tolist()
        seg = np.array([row[0] for row in strips])  # (frames, 2, 3)
        qq = series[key][steps]
        end = np.c_[np.cos(qq[:, 0]) + np.cos(qq.sum(1)), np.sin(qq[:, 0]) + np.sin(qq.sum(1))]
        np.testing.assert_allclose(seg[:, 1, :2], end, atol=1e-6)
        np.testing.assert_allclose(seg[1:, 0], seg[:-1, 1])  # the segments join up
    # D = I and positive minors for the arm (G = M⁻¹ is positive definite)
    _, _, D = read_entity(rrd, "/plant/D")
    _, _, minors = read_entity(rrd, "/plant/minors")
    samples = len(range(0, n, round(1 / (PLANT_RATE * 0.001))))
    assert len(D) == len(minors) == samples
    assert np.all(np.array(D) == 1.0) and np.all(np.array(minors) > 0)


def test_vectorised_minors_and_D_agree_with_lemma_2():
    from fuzzy_mujoco.paper.decomposition import leading_principal_minors, sign_pattern_D
    from fuzzy_mujoco.viz.rerun_log import minors_and_D

    rng = np.random.default_rng(5)
    G = rng.normal(size=(300, 3, 3))
    G[0] = np.diag([1.0, 0.0, 2.0])  # Δ2 = 0: D undefined from k = 2 on
    G[1] = -np.eye(3)  # D = diag(-1, 1, ... ) by the sign ratios
    minors, D = minors_and_D(G)
    for k in range(len(G)):
        np.testing.assert_allclose(minors[k], leading_principal_minors(G[k]), rtol=1e-12, atol=1e-15)
        try:
            expected = sign_pattern_D(G[k])
        except ValueError:
            assert np.isnan(D[k]).any()
        else:
            np.testing.assert_array_equal(D[k], expected)
    assert D[0, 0] == 1.0 and np.isnan(D[0, 1:]).all()
    np.testing.assert_array_equal(D[1], [-1.0, -1.0, -1.0])


def test_writes_are_coalesced_but_every_row_arrives(tmp_path):
    """A fast engine hands the sink many chunks quickly: they go out in a few batches, none lost."""
    cfg = load_config(None, ["sim.duration=0.3"])
    exp = Experiment.from_config(cfg)
    sink = RerunSink(
        "save", path=tmp_path / "run.rrd", experiment=exp, options=SinkOptions(recording_id="coalesced", flush_seconds=60)
    )
    sent = []
    real = sink._send
    sink._send = lambda buf, lo, hi: (sent.append((lo, hi)), real(buf, lo, hi))
    result = simulate(cfg, experiment=exp, sinks=(sink,), chunk=10)
    assert sent == [(0, 10)]  # the first chunk at once, the rest pending
    sink.close()
    assert sent == [(0, 10), (10, 300)]
    steps, _, values = read_entity(tmp_path / "run.rrd", "/errors/e_dot")
    assert steps.tolist() == list(range(300))
    np.testing.assert_array_equal(np.array(values), result.series["e_dot"])


def test_the_academic_plant_shows_its_sliding_bodies(tmp_path):
    out, series = run(tmp_path, "ac", "plant.type=academic", "sim.duration=0.3")
    rrd = out / "run.rrd"
    static = static_entities(rrd)
    assert {"/scene/actual/body_y1/y1_visual", "/scene/desired/body_y2/y2_visual", "/scene/world/rail_y1"} <= static
    steps, _, centers = read_entity(rrd, "/scene/actual/body_y1/y1_visual", "Boxes3D:centers")
    assert len(steps) > 5
    np.testing.assert_allclose(np.array(centers).reshape(-1, 3)[:, 0], series["y"][steps, 0], atol=1e-6)
    steps, _, centers = read_entity(rrd, "/scene/desired/body_y2/y2_visual", "Boxes3D:centers")
    np.testing.assert_allclose(np.array(centers).reshape(-1, 3)[:, 0], series["yd"][steps, 1], atol=1e-6)
    assert read_entity(rrd, "/scene/trail/actual", "LineStrips3D:strips")[0].size == 0  # no end_point site
