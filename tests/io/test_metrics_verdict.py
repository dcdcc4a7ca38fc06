"""Two figures of a run's metrics: the tracking verdict (completed, and every output's tail RMS error
finite and within the tolerance) and ``k0_final``, Remark 9(b)'s adapted k0 at the end of the run."""

from __future__ import annotations

import math

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.io.metrics import tracking_verdict


@pytest.mark.parametrize(
    "status, tail, tracks",
    [
        ("completed", [0.01, 0.02], True),
        ("completed", [0.01, 0.05], True),  # at the tolerance: tracks
        ("completed", [0.01, 0.0500001], False),
        ("completed", [0.01, None], False),  # no figure for an output (a metrics.json read back): no verdict
        ("completed", [None, 0.01], False),
        ("completed", [0.01, math.nan], False),
        ("completed", [0.01, math.inf], False),
        ("completed", [], False),
        ("completed", None, False),
        ("diverged", [0.01, 0.02], False),
        ("interrupted", [0.01, 0.02], False),
    ],
)
def test_a_run_tracks_when_it_completed_with_every_tail_error_finite_and_within_tolerance(status, tail, tracks):
    verdict = tracking_verdict({"status": status, "rms_error_tail": tail}, 0.05)
    assert verdict == {"tracking": tracks, "tracking_tolerance": 0.05}


def test_k0_final_is_the_last_adapted_k0_of_remark_9b():
    r = fm.run(
        None,
        {
            "sim.duration": 0.05,
            "sim.engine": "interpreted",  # no compile: the figure is the same either way
            "controller.k0_adaptive.enabled": True,
            "controller.k0_adaptive.gamma2": [3.0, 0.5],
            "plant.x0": [0.25, 2.0, 0.25, 0.0],
        },
    )
    k0 = r.series["k0"]
    assert k0[-1].tolist() != k0[0].tolist()  # it adapted
    np.testing.assert_array_equal(r.metrics["k0_final"], k0[-1])
    assert "k0_final" not in fm.run(None, {"sim.duration": 0.01, "sim.engine": "interpreted"}).metrics  # only when k0 adapts
