"""What the metrics are taken over (issue 16): the tail window over whole periods of the reference, the
step-response figures, and one finish path that gives the same verdict through every entry point."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.config.plan_builder import build_plan
from fuzzy_mujoco.io.metrics import MetricsPlan, commensurate_period, compute_metrics, whole_period_tail
from fuzzy_mujoco.io.step_response import StepSpec
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.sim.run_finish import reference_period

TWO_PI = 2.0 * math.pi


# ---- the fundamental and the window, in closed form ------------------------------------------------------
@pytest.mark.parametrize(
    ("freqs", "period"),
    [([1.0], TWO_PI), ([2.0, 3.0], TWO_PI), ([1.0, 1.5], 2 * TWO_PI), ([0.5, 0.75, 1.25], 4 * TWO_PI),
     ([0.0, 2.0], math.pi), ([], None), ([0.0], None), ([1.0, math.sqrt(2.0)], None), ([1.0, math.pi], None)],
)
def test_the_fundamental_is_2pi_over_the_gcd_of_commensurate_frequencies(freqs, period):
    got = commensurate_period(freqs)
    assert got == pytest.approx(period, rel=1e-12) if period is not None else got is None


def test_the_window_is_the_fewest_whole_periods_covering_the_last_quarter():
    # sin t over 20 s: one period (5 s < 2π); over 40 s: two (10 s > 2π); over 4 s: no whole period fits
    assert whole_period_tail(20000, 1e-3, TWO_PI) == 20000 - round(TWO_PI / 1e-3)
    assert whole_period_tail(40000, 1e-3, TWO_PI) == 40000 - round(2 * TWO_PI / 1e-3)
    assert whole_period_tail(4000, 1e-3, TWO_PI) == 3000
    assert whole_period_tail(20000, 1e-3, None) == 15000
    assert whole_period_tail(10000, 1e-3, 1.0) == 7000  # 2.5 s of tail → 3 whole periods of 1 s


@pytest.mark.parametrize(
    ("sets", "period"),
    [(["reference.frequency=[1.0, 2.0]"], TWO_PI), (["reference.amplitude=[1.0, 0.0]", "reference.frequency=[1.0, 0.3]"], TWO_PI),
     (["reference.type=multisine", "reference.terms=[{amplitude: 1, frequency: 2}, {amplitude: 0.5, frequency: 3}]"], TWO_PI),
     (["reference.type=multisine", "reference.terms=[{amplitude: 1, frequency: 1}, {amplitude: 0.5, frequency: 1.4142135}]"], None),
     (["reference.type=step", "reference.steps=[{t: 1.0, value: 0.5}]"], None)],
)
def test_the_fundamental_is_read_from_the_run_s_reference_stage(sets, period):
    cfg = fm.load_config(None, sets)
    got = reference_period(build_plan(cfg).reference.params)
    assert got == pytest.approx(period, rel=1e-12) if period is not None else got is None


def _pure_sine_error(n, dt, w, amp, phase):
    t = np.arange(n) * dt
    e = amp[None, :] * np.sin(w * t[:, None] + phase[None, :])
    return {"t": t, "e": e, "u": np.zeros_like(e)}


def test_a_sinusoidal_error_over_whole_periods_has_rms_amplitude_over_root_2():
    amp, phase = np.array([0.3, 2.0]), np.array([0.4, -1.1])
    # 1 s period, 1 ms: whole periods are whole numbers of samples, Σ sin² = N/2 to rounding
    s = _pure_sine_error(10000, 1e-3, TWO_PI, amp, phase)
    m = compute_metrics(s, 1e-3, status="completed", t_end=10.0, plan=MetricsPlan.make(1e-3, 10000, 1.0))
    np.testing.assert_allclose(m["rms_error_tail"], amp / math.sqrt(2), rtol=1e-12)
    assert m["tail_window"] == pytest.approx([7.0, 10.0], abs=1e-12)
    # sin t over 20 s at 1 ms: one period of 6283.19 samples, read within 1e-4
    s = _pure_sine_error(20000, 1e-3, 1.0, amp, phase)
    whole = compute_metrics(s, 1e-3, status="completed", t_end=20.0, plan=MetricsPlan.make(1e-3, 20000, TWO_PI))
    np.testing.assert_allclose(whole["rms_error_tail"], amp / math.sqrt(2), rtol=1e-4)
    # the old window, 15-20 s, is 0.80 of a period: it misreads the same error by % (by phase: up to ~10 %)
    quarter = compute_metrics(s, 1e-3, status="completed", t_end=20.0)
    assert quarter["tail_window"] == pytest.approx([15.0, 20.0])
    assert np.max(np.abs(np.array(quarter["rms_error_tail"]) / (amp / math.sqrt(2)) - 1)) > 0.03


def test_the_engine_takes_the_tail_over_the_reference_s_whole_periods_and_records_it():
    cfg = fm.load_config(None, ["sim.duration=8", "reference.frequency=[2.0, 3.0]"])  # fundamental 2π
    res = run(cfg)
    assert reference_period(build_plan(cfg).reference.params) == pytest.approx(TWO_PI)
    k0 = 8000 - round(TWO_PI / 1e-3)
    assert res.metrics["tail_window"] == pytest.approx([k0 * 1e-3, 8.0])
    e = np.asarray(res.series["e"])
    np.testing.assert_allclose(res.metrics["rms_error_tail"], np.sqrt(np.mean(e[k0:] ** 2, axis=0)), rtol=1e-12)
    np.testing.assert_allclose(res.metrics["max_abs_error_tail"], np.max(np.abs(e[k0:]), axis=0), rtol=0)


# ---- computed torque's floor: 0.0700·h over whole periods, first order in h ---------------------------
CT = ["controller.type=computed_torque", "disturbance.type=none", "sim.duration=20"]


@pytest.fixture(scope="module")
def ct_floor():
    return {dt: np.array(run(fm.load_config(None, [*CT, f"sim.timestep={dt}"])).metrics["rms_error_tail"])
            for dt in (2e-3, 1e-3)}


def test_computed_torque_on_the_nominal_arm_reads_the_euler_floor_over_whole_periods(ct_floor):
    """Semi-implicit Euler with u held over the step leaves a periodic error of RMS 0.0700·h rad on
    y_d = sin t (issue 16: 7.00e-5 at 1 ms over whole periods; the 15-20 s window read 6.29e-5)."""
    np.testing.assert_allclose(ct_floor[1e-3], 0.0700 * 1e-3, rtol=0.02)
    np.testing.assert_allclose(ct_floor[2e-3] / ct_floor[1e-3], 2.0, rtol=0.05)


# ---- step response --------------------------------------------------------------------------------------
def _erlang3(x):
    return np.where(x > 0, 1 - np.exp(-x) * (1 + x + x * x / 2), 0.0)


def _root(f, lo, hi):
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        lo, hi = (mid, hi) if f(mid) < 0 else (lo, mid)
    return 0.5 * (lo + hi)


def _step_metrics(y, t, spec, dt):
    s = {"t": t, "e": np.zeros_like(y), "u": np.zeros_like(y), "y": y}
    plan = MetricsPlan.make(dt, len(t), None, step=spec)
    return compute_metrics(s, dt, status="completed", t_end=len(t) * dt, plan=plan)


def test_step_figures_of_the_smoothed_step_are_the_erlang_cdf_s():
    """y = the reference's own step (a/(s+a))³: no overshoot, rise (x₉₀ − x₁₀)/a, 2 % settling x₉₈/a."""
    dt, a, ts = 1e-4, 10.0, 0.5
    t = np.arange(30000) * dt
    before, after = np.array([0.2, 0.0]), np.array([0.7, -1.0])
    y = before + (after - before) * _erlang3(a * (t[:, None] - ts))
    spec = StepSpec.first_steps(before, np.array([ts]), (after - before)[None, :])
    m = _step_metrics(y, t, spec, dt)
    x10, x90, x98 = (_root(lambda x, p=p: float(_erlang3(np.array(x))) - p, 0, 20) for p in (0.1, 0.9, 0.98))
    np.testing.assert_allclose(m["step_rise_time"], (x90 - x10) / a, atol=2 * dt)
    np.testing.assert_allclose(m["step_settling_time"], x98 / a, atol=2 * dt)
    assert m["step_overshoot_pct"] == [0.0, 0.0]
    assert (x90 - x10) / a == pytest.approx(0.422, abs=1e-3)  # the figure the module docstring quotes


def test_step_overshoot_of_a_second_order_response_is_its_closed_form():
    """y = 1 − e^{−ζωt}(cos ω_d t + ζ/√(1−ζ²) sin ω_d t): overshoot 100·exp(−πζ/√(1−ζ²)) %."""
    dt, z, w = 1e-4, 0.5, 4.0
    t = np.arange(60000) * dt
    wd = w * math.sqrt(1 - z * z)
    y = (1 - np.exp(-z * w * t) * (np.cos(wd * t) + z / math.sqrt(1 - z * z) * np.sin(wd * t)))[:, None]
    m = _step_metrics(y, t, StepSpec.first_steps(np.zeros(1), np.zeros(1), np.ones((1, 1))), dt)
    assert m["step_overshoot_pct"][0] == pytest.approx(100 * math.exp(-math.pi * z / math.sqrt(1 - z * z)), abs=1e-3)
    last_out = t[np.abs(y[:, 0] - 1) > 0.02][-1]
    assert m["step_settling_time"][0] == pytest.approx(last_out + dt, abs=1e-12)


def test_an_unsettled_step_has_no_settling_time_and_an_output_without_a_step_has_none_at_all():
    dt = 1e-3
    t = np.arange(1000) * dt
    y = np.stack([np.minimum(t, 0.95), np.zeros_like(t)], axis=1)  # output 1 ends at 95 % of its step
    spec = StepSpec.first_steps(np.zeros(2), np.array([0.0]), np.array([[1.0, 0.0]]))
    m = _step_metrics(y, t, spec, dt)
    assert m["step_rise_time"][0] == pytest.approx(0.8, abs=2 * dt) and math.isnan(m["step_settling_time"][0])
    assert all(math.isnan(m[k][1]) for k in ("step_rise_time", "step_settling_time", "step_overshoot_pct"))


def test_a_step_run_reports_the_step_figures_through_the_engine():
    """Computed torque follows the smoothed step closely: its rise time is the reference's own 0.42 s."""
    cfg = fm.load_config(None, [*CT[:2], "plant.x0=[0, 0, 0, 0]", "sim.duration=4", "reference.type=step",
                                "reference.steps=[{t: 1.0, value: [0.5, -0.3]}]"])
    m = run(cfg).metrics
    np.testing.assert_allclose(m["step_rise_time"], 0.422, rtol=0.01)
    assert all(0 <= v < 0.1 for v in m["step_overshoot_pct"])
    assert all(0.6 < v < 1.0 for v in m["step_settling_time"])  # x₉₈/a = 0.75 s
    assert m["tail_window"] == pytest.approx([3.0, 4.0])  # a step is not periodic: the last 25 %


# ---- one finish path: the same verdict and tolerance through every entry point ---------------------------
TOL = ["sim.duration=1.0", "metrics.tracking_tolerance=10"]  # at 0.05 this run does not track


def test_the_cli_fm_run_and_a_sweep_give_the_same_verdict_and_tolerance(tmp_path):
    from fuzzy_mujoco.cli.main import main

    assert not fm.run(None, TOL[:1]).metrics["tracking"]  # the default tolerance says no
    api = fm.run(None, TOL).metrics
    assert main(["run", *sum((["--set", s] for s in TOL), []), "--out", str(tmp_path / "cli")]) == 0
    cli = json.loads((tmp_path / "cli" / "metrics.json").read_text())
    spec = {"base": None, "overrides": TOL, "grid": {"sim.seed": [0]}, "per_run_folders": True}
    fm.sweep(spec, out=tmp_path / "api_sweep", workers=1)
    (tmp_path / "spec.yaml").write_text(json.dumps({**spec, "grid": {"sim.seed": [0, 1]}}))
    assert main(["sweep", str(tmp_path / "spec.yaml"), "--out", str(tmp_path / "cli_sweep"), "--workers", "2"]) == 0
    rows = [r for d in ("api_sweep", "cli_sweep") for r in csv.DictReader((tmp_path / d / "results.csv").read_text().splitlines())]
    folder = json.loads((tmp_path / "api_sweep" / "runs" / "000000" / "metrics.json").read_text())
    for m in (api, cli, folder):
        assert (m["tracking"], m["tracking_tolerance"]) == (True, 10.0)
        assert m["rms_error_tail"] == api["rms_error_tail"] and m["tail_window"] == api["tail_window"]
    for r in rows:
        assert (r["tracking"], float(r["tracking_tolerance"])) == ("true", 10.0)
        assert [float(r["tail_window.1"]), float(r["tail_window.2"])] == api["tail_window"]
        assert float(r["rms_error_tail.1"]) == api["rms_error_tail"][0]


def test_a_sweep_run_keeps_mujoco_s_warnings_like_a_cli_run(tmp_path):
    spec = {"base": None, "per_run_folders": True, "grid": {"sim.seed": [0]},
            "overrides": ["plant.type=academic", "plant.control_direction=-1", "sim.duration=1",
                          "sim.divergence_bound=1e300"]}
    fm.sweep(spec, out=tmp_path / "s", workers=1)
    m = json.loads((tmp_path / "s" / "runs" / "000000" / "metrics.json").read_text())
    assert m["status"] == "diverged" and any("Nan, Inf or huge value" in w for w in m["mujoco_warnings"])
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()


def test_mujoco_warnings_go_to_the_capture_of_the_thread_that_caused_them():
    """MuJoCo's handler is process-global: with two runs in two threads (a sweep's thread workers), each
    run's capture gets its own warnings, and the handler before comes back when the last capture closes,
    in whatever order they close."""
    import threading

    import mujoco

    from fuzzy_mujoco.io.mujoco_warnings import capture_mujoco_warnings

    original = mujoco.get_mju_user_warning()
    opened, go = threading.Barrier(2), threading.Barrier(2)
    logs: dict[str, list[str]] = {}

    def worker(name, close_first):
        with capture_mujoco_warnings() as log:
            opened.wait()  # both captures open: the handler installed is the same for both threads
            mujoco.get_mju_user_warning()(f"from {name}")
            if not close_first:
                go.wait()
        if close_first:
            go.wait()
        logs[name] = log.messages

    threads = [threading.Thread(target=worker, args=("a", True)), threading.Thread(target=worker, args=("b", False))]
    for t in threads:
        t.start()
    for t in threads:
        t.join(10)
    assert logs == {"a": ["from a"], "b": ["from b"]}
    assert mujoco.get_mju_user_warning() is original


@pytest.mark.parametrize("shape", [(7,), (9, 2), (5, 3, 2), (0, 2), (1, 3), (6, 0)])
@pytest.mark.parametrize("nan", [None, "middle", "first", "last"])
def test_the_theta_norm_max_is_numpys_max_over_rows_nan_included(shape, nan):
    from fuzzy_mujoco.io.metrics import MetricsPlan, OnlineMetrics

    a = np.random.default_rng(1).normal(size=shape)
    if a.size and nan:
        a.reshape(-1)[{"middle": a.size // 2, "first": 0, "last": -1}[nan]] = np.nan
    n = shape[0]
    acc = OnlineMetrics(MetricsPlan.make(0.01, max(n, 1)))
    chunk = {"t": 0.01 * np.arange(n), "e": np.zeros((n, 1)), "u": np.zeros((n, 1)), "theta_norm": a}
    acc.update(chunk, 0)
    if n == 0:
        assert "theta_norm" not in acc.maxes
        return
    np.testing.assert_array_equal(acc.maxes["theta_norm"], np.max(a, axis=0))
    if a.ndim == 2:  # a strided view (another diagnostic beside it) and a second chunk: the same
        wide = np.concatenate([a, np.ones_like(a)], axis=1)[:, : a.shape[1]]
        acc2 = OnlineMetrics(MetricsPlan.make(0.01, 2 * n))
        acc2.update(dict(chunk, theta_norm=wide), 0)
        acc2.update(dict(chunk, t=chunk["t"] + 0.01 * n, theta_norm=-wide), n)
        np.testing.assert_array_equal(acc2.maxes["theta_norm"], np.maximum(np.max(a, axis=0), np.max(-a, axis=0)))


@pytest.mark.parametrize(
    "a", [np.float64(1.5), np.array(2.0), np.array([1, 2]), np.array([0.1, -0.0, np.nan, np.inf]), [3, 4.5], np.array([True])]
)
def test_per_output_is_one_python_float_per_output(a):
    from fuzzy_mujoco.io.metrics import _per_output

    got, want = _per_output(a), [float(v) for v in np.atleast_1d(a)]
    assert [type(v) for v in got] == [float] * len(want)
    np.testing.assert_array_equal(got, want)
    assert [math.copysign(1.0, v) for v in got] == [math.copysign(1.0, v) for v in want]


def test_the_online_metrics_take_theta_norm_as_any_array_like():
    from fuzzy_mujoco.io.metrics import MetricsPlan, OnlineMetrics

    class Rows:  # only `in` and [], as the engine's views promise
        def __init__(self, d):
            self.d = d

        def __contains__(self, k):
            return k in self.d

        def __getitem__(self, k):
            return self.d[k]

    acc = OnlineMetrics(MetricsPlan.make(0.01, 3))
    acc.update(Rows({"t": 0.01 * np.arange(3), "e": np.zeros((3, 1)), "u": np.zeros((3, 1)), "theta_norm": [[1, 5], [3, 2], [2, 4]]}), 0)
    np.testing.assert_array_equal(acc.maxes["theta_norm"], [3.0, 5.0])


def test_the_online_metrics_call_one_kernel_signature_with_or_without_theta_norm():
    from fuzzy_mujoco.io.metrics import MetricsPlan, OnlineMetrics, chunk_moments

    rows = {"t": 0.01 * np.arange(4), "e": np.ones((4, 2)), "u": np.ones((4, 2))}
    OnlineMetrics(MetricsPlan.make(0.01, 4)).update(dict(rows, theta_norm=np.ones((4, 2))), 0)
    with_theta = list(chunk_moments.signatures)
    OnlineMetrics(MetricsPlan.make(0.01, 4)).update(rows, 0)
    assert chunk_moments.signatures == with_theta  # no second compile for a controller without θ
