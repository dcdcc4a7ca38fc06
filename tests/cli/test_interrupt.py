"""A signal during ``fuzzy-mujoco run`` keeps the outputs computed so far, marked as interrupted."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config, rerun_stride


@pytest.mark.parametrize(
    "sig, name, engine, duration",
    [
        (signal.SIGINT, "SIGINT", "reference", 3000),  # ~100 µs/step: 300,000 steps take far longer than the wait
        (signal.SIGTERM, "SIGTERM", "compiled", 20000),  # ~3 µs/step: 4,000,000 steps
    ],
)
def test_signal_during_a_run_keeps_partial_outputs(tmp_path, sig, name, engine, duration):
    out = tmp_path / "run"
    dt = 0.01 if engine == "reference" else 0.005
    proc = subprocess.Popen(
        [
            sys.executable,
            "-m",
            "fuzzy_mujoco",
            "run",
            "--set",
            f"sim.duration={duration}",
            "--set",
            f"sim.timestep={dt}",
            "--engine",
            engine,
            "--rerun",
            "save",
            "--out",
            str(out),
        ],
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    deadline = time.time() + 60
    # the run is made in a hidden staging folder (.run.partial-PID) and moved to --out when it ends
    while not list(tmp_path.glob(".run.partial-*/run.rrd")) and time.time() < deadline:
        time.sleep(0.1)
    assert not out.exists()
    time.sleep(1.5)  # let it simulate a while
    proc.send_signal(sig)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 4, stderr
    assert "Traceback" not in stderr
    m = json.loads((out / "metrics.json").read_text())
    assert m["status"] == "interrupted" and m["message"].startswith(name)
    assert 0 < m["t_end"] < duration
    with np.load(out / "timeseries.npz") as z:
        n = z["t"].shape[0]
        assert n > 0 and all(z[k].shape[0] == n for k in z.files)
    from rerun.chunk import RrdReader

    rows = sum(
        c.to_record_batch().num_rows
        for c in RrdReader(out / "run.rrd").stream().to_chunks()
        if c.entity_path == "/errors/e" and not c.is_static
    )
    assert rows == len(range(0, n, rerun_stride(load_config(out / "config.yaml"))))
    assert stdout.startswith("interrupted")
