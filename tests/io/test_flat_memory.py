"""Flat memory (issue 10): series spooled to disk, metrics and the sign report taken online,
``output.timeseries`` / ``output.compress``, and the sweep worker's model reuse."""

from __future__ import annotations

import itertools
import os
import subprocess
import sys
import tempfile
import zipfile

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.config.plan_builder import build_plan
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.io.metrics import TAIL_FRACTION, MetricsPlan, OnlineMetrics, compute_metrics
from fuzzy_mujoco.io.series_store import (
    DiskSeries,
    SeriesSpool,
    parse_stride,
    write_npz,
)
from fuzzy_mujoco.io.sign_report import (
    SignSampler,
    gain_sign_report,
    report_from_samples,
)
from fuzzy_mujoco.plants.plant import build_plant
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.study.driver import load_spec, run_sweep
from fuzzy_mujoco.study.expand import Plan
from fuzzy_mujoco.study.worker import Context, Runner

EX3 = "paper/ex1_controller3"  # has θ, ζ and N(ζ): every online metric has something to take


def _cfg(name=EX3, *sets):
    return fm.load_config(name, list(sets))


@pytest.fixture(scope="module")
def ex3():
    """A 1 s controller-3 run with a torque limit (saturated_fraction, u_cmd), held in memory."""
    cfg = _cfg(EX3, "sim.duration=1.0", "sim.torque_limit=20")
    res = run(cfg)
    return cfg, res, {k: np.asarray(res.series[k]) for k in res.series}


def test_online_metrics_are_the_whole_series_metrics_whatever_the_chunks(ex3):
    cfg, res, series = ex3
    dt = cfg["sim"]["timestep"]
    n = len(series["t"])
    whole = compute_metrics(series, dt, status="completed", t_end=n * dt, torque_limit=np.array([20.0, 20.0]))
    acc = OnlineMetrics(MetricsPlan.make(dt, n, None, torque_limit=np.array([20.0, 20.0])))
    cuts = [0, 1, 7, 1000, 1001, 2500, 4999, n]  # a one-row chunk, the tail edge inside a chunk
    for lo, hi in itertools.pairwise(cuts):
        acc.update({k: v[lo:hi] for k, v in series.items()}, lo)
    online = acc.result("completed", n * dt)
    for key, want in whole.items():
        if key in ("tracking", "tracking_tolerance"):
            continue
        got = online[key]
        if isinstance(want, list):
            np.testing.assert_allclose(got, want, rtol=1e-12, err_msg=key)
        elif isinstance(want, float):
            assert got == pytest.approx(want, rel=1e-12), key
        else:
            assert got == want, key
    for key in ("saturated_fraction", "zeta_final", "nussbaum_max_abs", "theta_norm_final", "rms_error_tail"):
        assert key in online
    # and what the engine reports (taken chunk by chunk) is the same figure
    np.testing.assert_allclose(res.metrics["rms_error_tail"], whole["rms_error_tail"], rtol=1e-12)
    np.testing.assert_allclose(res.metrics["saturated_fraction"], whole["saturated_fraction"], rtol=1e-12)


def test_a_run_stopped_before_the_tail_window_has_its_last_row_as_tail():
    # divergence bound 0.3 rad: the arm leaves it early in the run (x(0) = 0.25)
    cfg = _cfg("paper/ex1_controller1", "sim.duration=2.0", "sim.divergence_bound=0.3")
    res = run(cfg)
    assert res.status == "diverged"
    e = np.asarray(res.series["e"])
    t_last = float(np.asarray(res.series["t"])[-1])
    assert t_last < (1 - TAIL_FRACTION) * 2.0
    np.testing.assert_allclose(res.metrics["rms_error_tail"], np.abs(e[-1]), rtol=1e-15)
    np.testing.assert_allclose(res.metrics["max_abs_error_tail"], np.abs(e[-1]), rtol=1e-15)
    np.testing.assert_allclose(res.metrics["rms_error"], np.sqrt(np.mean(e**2, axis=0)), rtol=1e-12)


def test_a_run_stopped_inside_the_tail_window_keeps_the_planned_window():
    cfg = _cfg("paper/ex1_controller1", "sim.duration=1.0")
    from fuzzy_mujoco.sim.engine import StopFlag

    class StopAt:  # stops the run at the first chunk boundary after 0.9 s
        def __init__(self, flag):
            self.flag = flag

        def __call__(self, frac):
            if frac >= 0.9:
                self.flag()

    flag = StopFlag()
    res = run(cfg, stop=flag, progress=StopAt(flag), chunk=100)
    assert res.status == "interrupted"
    t, e = np.asarray(res.series["t"]), np.asarray(res.series["e"])
    tail = t >= 0.75 * 1.0  # the planned window, not 75 % of the time reached
    np.testing.assert_allclose(res.metrics["rms_error_tail"], np.sqrt(np.mean(e[tail] ** 2, axis=0)), rtol=1e-12)


def test_the_online_sign_report_samples_the_rows_of_the_whole_series_report(ex3):
    cfg, res, series = ex3
    plant = build_plant(build_plan(cfg))
    want = gain_sign_report(plant.gain_matrix, series["x"])
    assert res.metrics["min_abs_leading_minor"] == want["min_abs_leading_minor"]
    assert (res.metrics["true_D"], res.metrics["G_definite"]) == (want["true_D"], want["definite"])
    s = SignSampler(len(series["x"]), 4)
    for lo in range(0, len(series["x"]), 333):
        s.update(series["x"][lo: lo + 333], lo)
    got = report_from_samples(plant.gain_matrix, s.samples(), plant.gain_matrices)
    assert got == want


def test_a_stopped_run_s_samples_end_with_its_last_row():
    xs = np.arange(40.0).reshape(20, 2)
    s = SignSampler(100, 2, max_samples=10)  # planned rows 0, 11, 22, ...
    s.update(xs, 0)
    got = s.samples()
    np.testing.assert_array_equal(got[:-1], xs[[0, 11]])
    np.testing.assert_array_equal(got[-1], xs[-1])


@pytest.mark.parametrize("plant", ["arm", "academic"])
def test_the_batched_gain_is_the_per_state_gain(plant):
    cfg = _cfg(None if plant == "arm" else "paper/ex2_controller1", "plant.control_direction=-1")
    p = build_plant(build_plan(cfg))
    xs = np.random.default_rng(3).uniform(-3, 3, (50, 4))
    np.testing.assert_allclose(p.gain_matrices(xs), np.array([p.gain_matrix(x) for x in xs]), rtol=1e-13, atol=1e-15)


def test_every_k_keeps_every_kth_step_and_off_none_with_the_same_metrics(ex3):
    _, res, series = ex3
    sets = ["sim.duration=1.0", "sim.torque_limit=20"]
    every = run(_cfg(EX3, *sets, "output.timeseries=every:7"))
    off = run(_cfg(EX3, *sets, "output.timeseries=off"))
    for key, v in series.items():
        np.testing.assert_array_equal(every.series[key], v[::7], err_msg=key)
    assert len(off.series) == 0
    for m in (every.metrics, off.metrics):
        assert {k: v for k, v in m.items() if k != "wall_time_s"} == \
            {k: v for k, v in res.metrics.items() if k != "wall_time_s"}


@pytest.mark.parametrize("value, stride", [("full", 1), ("off", 0), ("every:1", 1), ("every:25", 25)])
def test_timeseries_values(value, stride):
    assert parse_stride(value) == stride
    assert fm.load_config(None, [f"output.timeseries={value}"])["output"]["timeseries"] == value


@pytest.mark.parametrize("value", ["every:0", "every:x", "every:", "sometimes", "3", "null"])
def test_bad_timeseries_values_are_one_line_errors(value):
    with pytest.raises(ConfigError, match=r"output\.timeseries: expected full, off or every:K"):
        fm.load_config(None, [f"output.timeseries={value}"])


def test_compressed_npz_is_read_by_numpy_and_load_run(tmp_path, ex3):
    series = ex3[2]
    plain = fm.run(EX3, ["sim.duration=1.0", "sim.torque_limit=20"], out=tmp_path / "a")
    packed = fm.run(EX3, ["sim.duration=1.0", "sim.torque_limit=20", "output.compress=true"], out=tmp_path / "b")
    a, b = tmp_path / "a" / "timeseries.npz", tmp_path / "b" / "timeseries.npz"
    with zipfile.ZipFile(b) as z:
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_DEFLATED}
    with zipfile.ZipFile(a) as z:
        assert {i.compress_type for i in z.infolist()} == {zipfile.ZIP_STORED}
    assert b.stat().st_size < a.stat().st_size
    loaded = fm.load_run(tmp_path / "b")
    with np.load(a) as za, np.load(b) as zb:
        assert za.files == zb.files == list(series)
        for key, v in series.items():
            np.testing.assert_array_equal(za[key], v)
            np.testing.assert_array_equal(zb[key], v)
            np.testing.assert_array_equal(loaded.series[key], v)
    assert plain.metrics["rms_error"] == packed.metrics["rms_error"]


def test_the_spool_leaves_no_file_behind_and_reads_back(tmp_path):
    spool = SeriesSpool({"t": (), "e": (2,)}, stride=3, folder=tmp_path)
    t = np.arange(10.0)
    e = np.stack([t, -t], axis=1)
    spool.append({"t": t[:4], "e": e[:4]}, 0)
    spool.append({"t": t[4:], "e": e[4:]}, 4)
    assert list(tmp_path.iterdir()) == []  # anonymous files
    ds = spool.finish()
    assert isinstance(ds, DiskSeries) and ds.shape("e") == (4, 2) and len(ds) == 2
    np.testing.assert_array_equal(ds["t"], t[::3])
    np.testing.assert_array_equal(ds["e"], e[::3])
    write_npz(tmp_path / "x.npz", ds)
    with np.load(tmp_path / "x.npz") as z:
        np.testing.assert_array_equal(z["e"], e[::3])
    del ds["t"]
    ds["extra"] = np.ones(4)
    assert list(ds) == ["e", "extra"]
    ds.close()
    np.testing.assert_array_equal(ds["extra"], np.ones(4))


@pytest.mark.skipif(not os.path.isdir("/proc/self/fd"), reason="Linux's /proc")
def test_a_result_holds_one_file_descriptor_and_gives_it_back():
    before = len(os.listdir("/proc/self/fd"))
    results = [run(_cfg("paper/ex1_controller1", "sim.duration=0.05")) for _ in range(5)]
    assert len(os.listdir("/proc/self/fd")) - before == 5
    assert all(len(r.series) >= 11 for r in results)
    del results
    import gc

    gc.collect()
    assert len(os.listdir("/proc/self/fd")) == before


_CHILD = """
import sys, os, tempfile
import fuzzy_mujoco as fm
with tempfile.TemporaryDirectory() as tmp:
    r = fm.run("paper/ex1_controller1", ["sim.duration=" + sys.argv[1], "output.timeseries=" + sys.argv[2]],
               out=os.path.join(tmp, "r"))
    assert r.status == "completed"
    del r
print(next(int(l.split()[1]) for l in open("/proc/self/status") if l.startswith("VmHWM")))
"""


@pytest.mark.skipif(not os.path.exists("/proc/self/status"), reason="VmHWM is Linux's")
@pytest.mark.parametrize("timeseries", ["full", "every:10"])
def test_peak_memory_does_not_grow_with_the_run(timeseries):
    """200 s (200 000 steps, ~45 MB of series) against 20 s: the old in-memory recorder plus the npz built in
    memory held ~90 MB more; the spool and the streamed npz hold a bounded amount."""
    def peak(duration):
        out = subprocess.run([sys.executable, "-c", _CHILD, str(duration), timeseries], capture_output=True,
                             text=True, check=True, env={**os.environ, "OPENBLAS_NUM_THREADS": "1"})
        return int(out.stdout.split()[-1])

    short, long = peak(20), peak(200)
    assert long <= 1.1 * short, (short, long)


def _plan(key, values):
    return Plan(load_spec({"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.05"],
                           "grid": {key: values}}))


def test_the_worker_reuses_its_model_and_gives_the_fresh_run_s_figures():
    plan = _plan("plant.x0[0]", [0.1, 0.2, 0.1])
    runner = Runner(Context(plan, tempfile.gettempdir()))
    plants, rows = [], []
    for i in range(3):
        cfg = plan.config(i)
        exp = runner.experiment(cfg)
        plants.append(exp.plant)
        rows.append(run(cfg, experiment=exp).metrics)
    assert plants[0] is plants[1] is plants[2]
    fresh = [run(plan.config(i)).metrics for i in range(3)]
    for got, want in zip(rows, fresh):
        assert {k: v for k, v in got.items() if k != "wall_time_s"} == {k: v for k, v in want.items() if k != "wall_time_s"}
    assert rows[0]["rms_error"] == rows[2]["rms_error"] != rows[1]["rms_error"]


def test_a_physical_parameter_change_builds_a_new_model():
    plan = _plan("plant.params.me", [1.0, 3.0, 1.0])
    runner = Runner(Context(plan, tempfile.gettempdir()))
    p = [runner.experiment(plan.config(i)).plant for i in range(3)]
    assert p[0] is not p[1] and p[2] is p[0]
    assert p[1].params.me == 3.0


def test_a_sweep_records_no_series_unless_asked(tmp_path):
    seen = []

    class Spy(Runner):
        def execute(self, plan):
            res = super().execute(plan)
            seen.append((plan.cfg["output"]["timeseries"], len(res.series)))
            return res

    spec = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.05"],
            "grid": {"output.timeseries": ["off", "every:5"]}}
    run_sweep(spec, out=tmp_path / "s", workers=1, runner=Spy)
    assert seen == [("off", 0), ("every:5", 11)]
    assert sorted(p.name for p in (tmp_path / "s" / "runs").iterdir()) == ["000001"]
    with np.load(tmp_path / "s" / "runs" / "000001" / "timeseries.npz") as z:
        assert z["t"].shape == (10,)
    seen.clear()
    run_sweep({**spec, "grid": {"controller.k0": [0.2]}}, out=tmp_path / "t", workers=1, runner=Spy)
    assert seen == [("off", 0)] and not (tmp_path / "t" / "runs").exists()
    rows = (tmp_path / "t" / "results.csv").read_text()
    assert "rms_error_tail.1" in rows  # the metrics are there without any series


def test_the_step_limit_bounds_recorded_rows_not_the_run():
    """A 1-hour controller-3 run at 0.2 ms (18 million steps) records too much in full, but runs with
    its series decimated or off (its memory no longer grows with its length)."""
    with pytest.raises(ConfigError, match=r"sim\.duration: .* steps; a run records every step"):
        fm.load_config(EX3, ["sim.duration=3600"])
    for ts in ("off", "every:2"):
        assert fm.load_config(EX3, ["sim.duration=3600", f"output.timeseries={ts}"])["sim"]["duration"] == 3600
    with pytest.raises(ConfigError, match=r"sim\.duration: .* steps; at most 1,000,000,000 are accepted"):
        fm.load_config(EX3, ["sim.duration=1e6", "output.timeseries=off"])
