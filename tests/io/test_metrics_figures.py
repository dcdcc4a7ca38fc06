"""Every figure of ``compute_metrics`` (io/metrics.py) by hand on a few rows: the sums and peaks, the tail
over the last quarter, θ, ζ and N, the saturated fraction, k0, the status, message and verdict passed
through; a one-output run counts its tail rows too; a one-row run has no peak after its first step; and
the 1e-9 relative tolerance of commensurate frequencies scales with the ratio.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from fuzzy_mujoco.io.metrics import MetricsPlan, OnlineMetrics, commensurate_period, compute_metrics

DT = 0.5
E = np.array([[0.5, -1.0], [0.25, 0.5], [-0.5, 0.25], [0.125, -0.25],
              [0.0, 0.5], [0.25, -0.125], [0.02, -0.03], [-0.01, 0.04]])
U = np.array([[9.0, -8.0], [1.0, 2.0], [-3.0, 1.5], [2.0, -2.5], [0.5, 0.5], [-1.0, 1.0], [0.25, -0.5],
              [0.5, 0.75]])
THETA = np.array([[1.0, 2.0], [3.0, 1.0], [2.0, 5.0], [4.0, 4.0], [1.0, 1.0], [0.5, 6.0], [2.0, 2.0],
                  [1.5, 2.5]])


def _series(**extra):
    n = len(E)
    return {"t": DT * np.arange(n), "e": E, "u": U, **extra}


def test_every_figure_of_a_two_output_run_by_hand():
    zeta = np.array([0.0, 0.1, 0.3, 0.2, 0.5, 0.4, 0.45, 0.6])
    N = np.array([0.0, -2.0, 1.0, 3.5, -1.0, 0.5, -3.0, 0.25])
    k0 = np.array([[1.0], [1.1], [1.2], [1.3], [1.4], [1.5], [1.6], [1.75]])
    u_cmd = U * 1.5
    plan = MetricsPlan.make(DT, 8, None, 0.05, np.array([4.0, 3.0]))
    assert plan.tail_start == 6  # the last 25 % of 8 rows
    m = compute_metrics(_series(theta_norm=THETA, zeta=zeta, N=N, k0=k0, u_cmd=u_cmd), DT, status="completed",
                        t_end=4.0, message="all good", plan=plan)
    tail = E[6:]
    expected = {
        "status": "completed", "message": "all good", "t_end": 4.0, "tail_window": [3.0, 4.0],
        "rms_error": list(np.sqrt((E**2).mean(axis=0))),
        "rms_error_tail": list(np.sqrt((tail**2).mean(axis=0))),
        "max_abs_error_tail": [0.02, 0.04],
        "iae": list(np.abs(E).sum(axis=0) * DT), "ise": list((E**2).sum(axis=0) * DT),
        "max_abs_torque": [9.0, 8.0], "max_abs_torque_after_first_step": [3.0, 2.5],
        "control_energy": list((U**2).sum(axis=0) * DT),
        "theta_norm_max": [4.0, 6.0], "theta_norm_final": [1.5, 2.5],
        "zeta_final": 0.6, "nussbaum_max_abs": 3.5,
        "saturated_fraction": [2 / 8, 2 / 8],  # |1.5 u| > (4, 3): rows 0, 2 and 0, 3
        "k0_final": [1.75],
        "tracking": True, "tracking_tolerance": 0.05,
    }
    assert m.keys() == expected.keys()
    for key, value in expected.items():
        assert m[key] == (value if isinstance(value, str) else pytest.approx(value, rel=1e-15, abs=0)), key


def test_a_run_that_misses_the_tolerance_or_did_not_complete_does_not_track():
    plan = MetricsPlan.make(DT, 8, None, 0.01)
    assert compute_metrics(_series(), DT, status="completed", t_end=4.0, plan=plan)["tracking"] is False
    m = compute_metrics(_series(), DT, status="diverged", t_end=4.0, message="diverged at t = 4",
                        tracking_tolerance=1.0)
    assert (m["status"], m["message"], m["tracking"], m["tracking_tolerance"]) == (
        "diverged", "diverged at t = 4", False, 1.0)


def test_a_one_output_run_takes_its_tail_over_the_last_quarter():
    e = E[:, :1]
    m = compute_metrics({"t": DT * np.arange(8), "e": e, "u": U[:, :1]}, DT, status="completed", t_end=4.0)
    assert m["tail_window"] == [3.0, 4.0]
    assert m["rms_error_tail"] == pytest.approx([math.sqrt((0.02**2 + 0.01**2) / 2)], rel=1e-15)
    assert m["max_abs_error_tail"] == [0.02]
    acc = OnlineMetrics(MetricsPlan.make(DT, 8))
    acc.update({"t": DT * np.arange(8), "e": e, "u": U[:, :1]}, 0)
    assert acc.n_tail == 2


def test_a_one_row_run_has_no_peak_after_its_first_step():
    m = compute_metrics({"t": np.zeros(1), "e": E[:1], "u": U[:1]}, DT, status="diverged", t_end=0.5)
    assert m["max_abs_torque"] == [9.0, 8.0] and m["max_abs_torque_after_first_step"] is None
    assert m["rms_error_tail"] == [0.5, 1.0]  # its one step is its tail
    assert m["tail_window"] == [0.0, 0.5] and m["message"] == ""


def test_commensurate_ratios_are_checked_to_1e9_of_the_ratio():
    assert commensurate_period([1.0, 1000.0 * (1 + 5e-10)]) == pytest.approx(2 * math.pi, rel=1e-12)
    assert commensurate_period([1.0, 1000.0 * (1 + 2e-9)]) is None
    assert commensurate_period([2.0, 3.0 * (1 + 5e-10)]) == pytest.approx(2 * math.pi, rel=1e-9)


@pytest.mark.parametrize(
    ("n_steps", "dt", "period", "start"),
    [
        (12, 0.1, 0.3, 9),  # a quarter of 1.2 s is one 0.3 s period (1.0000000000000002 in floats): one, not two
        (30, 0.1, 0.75, 22),  # exactly one period in the quarter: round(7.5) = 8 rows
        (100, 0.1, 10.0 * (1 + 1e-13), 0),  # the period is the run, to rounding: the whole run
        (100, 0.1, 10.0 * (1 + 1e-11), 75),  # longer than the run: the last quarter
        (100, 0.1, 0.6, 70),  # 2.5 s of tail → five periods of 0.6 s (3 s)
        (100, 0.1, 0.0, 75),  # no period
        (4, 0.1, None, 3),  # a quarter of 4 rows: 1
        (1, 0.1, None, 0),  # at least one row
    ],
)
def test_the_tail_window_at_its_edges(n_steps, dt, period, start):
    from fuzzy_mujoco.io.metrics import whole_period_tail

    assert whole_period_tail(n_steps, dt, period) == start


def test_chunks_give_the_figures_of_the_whole_run_with_the_peak_at_a_chunk_start():
    plan = MetricsPlan.make(DT, 8, None, 0.05, np.array([4.0, 3.0]))
    u = U.copy()
    u[3] = [7.0, -6.0]  # the peak after the first step is the first row of the second chunk
    series = _series(theta_norm=THETA, u_cmd=1.5 * u) | {"u": u}
    whole = compute_metrics(series, DT, status="completed", t_end=4.0, plan=plan)
    acc = OnlineMetrics(plan)
    for lo, hi in ((0, 3), (3, 7), (7, 8)):
        acc.update({k: v[lo:hi] for k, v in series.items()}, lo)
    chunked = acc.result("completed", 4.0)
    assert chunked["message"] == "" and whole["message"] == ""
    assert chunked["max_abs_torque_after_first_step"] == [7.0, 6.0]
    assert chunked.keys() == whole.keys()
    for key in whole:
        assert chunked[key] == (whole[key] if isinstance(whole[key], str) else pytest.approx(whole[key], rel=1e-14))


def test_a_run_stopped_before_its_tail_reads_its_last_row():
    plan = MetricsPlan.make(DT, 8)
    acc = OnlineMetrics(plan)
    acc.update({"t": DT * np.arange(3), "e": E[:3], "u": U[:3]}, 0)
    m = acc.result("diverged", 1.5, "diverged at t = 1.5")
    assert m["tail_window"] == [1.0, 1.0] and m["rms_error_tail"] == [0.5, 0.25]
    assert m["max_abs_error_tail"] == [0.5, 0.25] and m["message"] == "diverged at t = 1.5"


def test_a_plan_built_without_a_tolerance_judges_at_the_documented_default():
    plan = MetricsPlan(DT, 8, 6)
    acc = OnlineMetrics(plan)
    acc.update(_series(), 0)
    assert plan.tolerance == 0.05
    assert acc.result("completed", 4.0)["tracking_tolerance"] == 0.05
