"""MuJoCo's warnings are caught (io/mujoco_warnings.py): a diverging run leaves no MUJOCO_LOG.TXT behind."""

from __future__ import annotations

import json

import pytest

from tests.support.cli import cli


# 7. MuJoCo's warnings: no MUJOCO_LOG.TXT, the message in the run's log -----------------------------------
@pytest.mark.parametrize("engine", ["reference", "compiled"])
def test_a_diverging_academic_run_drops_no_mujoco_log(tmp_path, engine):
    proc = cli(
        "run",
        "--set",
        "plant.type=academic",
        "--set",
        "plant.control_direction=-1",
        "--set",
        "sim.duration=1",
        "--set",
        "sim.divergence_bound=1e300",
        "--engine",
        engine,
        "--out",
        "d",
        cwd=tmp_path,
    )
    assert proc.returncode == 3, proc.stderr
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d"]  # no MUJOCO_LOG.TXT
    assert "WARNING" not in proc.stdout and "Traceback" not in proc.stderr
    m = json.loads((tmp_path / "d" / "metrics.json").read_text())
    assert m["status"] == "diverged" and any("Nan, Inf or huge value" in w for w in m["mujoco_warnings"])
    assert "fuzzy-mujoco: MuJoCo: Nan, Inf or huge value" in proc.stderr
    # the academic plant's own units, not the arm's rad
    assert " rad" not in proc.stdout and "N·m" not in proc.stdout and "a.u." in proc.stdout
