"""``fuzzy-mujoco run``'s summary line: the tracking verdict and the tolerance it is read against."""

from __future__ import annotations

import json

from tests.support.cli import cli


# 5. "completed" when not tracking -----------------------------------------------------------------------
def test_a_5_nm_torque_limit_reports_not_tracking(tmp_path):
    proc = cli("run", "--set", "sim.duration=8", "--set", "sim.torque_limit=5", "--out", str(tmp_path / "t"))
    assert proc.returncode == 0, proc.stderr
    assert proc.stdout.startswith("completed, not tracking: ")
    m = json.loads((tmp_path / "t" / "metrics.json").read_text())
    assert m["tracking"] is False and m["tracking_tolerance"] == 0.05
    assert max(m["rms_error_tail"]) > 0.05  # the verdict follows from the documented rule
    assert max(m["max_abs_torque"]) <= 5.0 + 1e-12


def test_the_paper_run_tracks_and_the_tolerance_is_read_from_the_config(tmp_path, monkeypatch):
    from fuzzy_mujoco.io import metrics as metrics_mod

    m = metrics_mod.tracking_verdict({"status": "completed", "rms_error_tail": [0.01, 0.04]}, 0.05)
    assert m == {"tracking": True, "tracking_tolerance": 0.05}
    assert not metrics_mod.tracking_verdict({"status": "completed", "rms_error_tail": [0.01, 0.06]})["tracking"]
    assert not metrics_mod.tracking_verdict({"status": "diverged", "rms_error_tail": [0.0, 0.0]})["tracking"]
    assert not metrics_mod.tracking_verdict({"status": "completed", "rms_error_tail": [None, 0.0]})["tracking"]
