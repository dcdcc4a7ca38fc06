"""Bad input never shows a traceback; interruptions keep what was computed."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time

import numpy as np
import pytest
import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzzy_mujoco.config.loader import load_config, rerun_stride
from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError

KNOWN_KEYS = [
    "plant.type", "plant.control_direction", "plant.x0", "plant.params.m1", "plant.params.delta_e_deg",
    "sim.duration", "sim.timestep", "sim.integrator", "sim.divergence_bound",
    "reference.amplitude", "reference.frequency", "disturbance.type", "disturbance.period",
    "controller.type", "controller.k1", "controller.k0", "controller.lambda", "controller.robust.type",
    "controller.robust.k", "controller.adaptation.gamma0", "controller.adaptation.sigma",
    "controller.fuzzy.inputs", "controller.fuzzy.universe.lo", "controller.fuzzy.universe.n_sets",
    "controller.fuzzy.universes.q1", "controller.k0_adaptive.enabled", "output.rerun", "output.rerun_every",
]

scalars = st.one_of(
    st.none(), st.booleans(), st.integers(-10**6, 10**6), st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12), st.sampled_from(["arm", "academic", "direct", "pd", "Euler", "RK4", "tanh", "q1", "save"]),
)
values = st.recursive(scalars, lambda inner: st.one_of(st.lists(inner, max_size=5),
                                                       st.dictionaries(st.text(max_size=8), inner, max_size=4)),
                      max_leaves=12)
keys = st.one_of(st.sampled_from(KNOWN_KEYS), st.text(alphabet="abcdefghijklmnopqrstuvwxyz._", min_size=1, max_size=20))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(keys, values), max_size=5))
def test_random_overrides_raise_only_config_errors(pairs):
    overrides = [f"{k}={yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()}"
                 for k, v in pairs]
    try:
        load_config(overrides=overrides)
    except ConfigError as exc:
        assert "\n" not in str(exc)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.dictionaries(st.sampled_from(["plant", "sim", "controller", "output", "reference", "disturbance", "x"]),
                       values, max_size=4))
def test_random_documents_raise_only_config_errors(tmp_path_factory, doc):
    p = tmp_path_factory.mktemp("docs") / "c.yaml"
    p.write_text(yaml.safe_dump(doc))
    try:
        load_config(p)
    except ConfigError as exc:
        assert str(p) in str(exc) and "\n" not in str(exc)


@settings(max_examples=200, deadline=None)
@given(st.binary(max_size=200))
def test_random_bytes_as_a_config_file(tmp_path_factory, data):
    p = tmp_path_factory.mktemp("bytes") / "c.yaml"
    p.write_bytes(data)
    try:
        load_config(p)
    except ConfigError:
        pass


def test_broken_mjcf_is_a_one_line_error(tmp_path, monkeypatch):
    import fuzzy_mujoco.plants.arm as plant_mod

    broken = tmp_path / "two_link_arm.xml"
    broken.write_text("<mujoco><worldbody><body name='link1'></worldbody></mujoco>")
    monkeypatch.setattr(plant_mod, "asset_path", lambda name: broken)
    from fuzzy_mujoco.sim.experiment import Experiment

    with pytest.raises(FuzzyMujocoError) as info:
        Experiment.from_config(load_config())
    assert "\n" not in str(info.value)


def test_runs_root_that_is_a_file(tmp_path):
    root = tmp_path / "runs"
    root.write_text("not a folder")
    proc = subprocess.run([sys.executable, "-m", "fuzzy_mujoco", "run", "--set", "sim.duration=0.01",
                           "--runs-root", str(root)], capture_output=True, text=True, timeout=120)
    assert proc.returncode == 2 and "is a file" in proc.stderr and "Traceback" not in proc.stderr


@pytest.mark.parametrize("sig, name, engine, duration", [
    (signal.SIGINT, "SIGINT", "reference", 3000),  # ~100 µs/step: 300,000 steps take far longer than the wait
    (signal.SIGTERM, "SIGTERM", "compiled", 20000),  # ~3 µs/step: 4,000,000 steps
])
def test_signal_during_a_run_keeps_partial_outputs(tmp_path, sig, name, engine, duration):
    out = tmp_path / "run"
    dt = 0.01 if engine == "reference" else 0.005
    proc = subprocess.Popen(
        [sys.executable, "-m", "fuzzy_mujoco", "run", "--set", f"sim.duration={duration}", "--set", f"sim.timestep={dt}",
         "--engine", engine, "--rerun", "save", "--out", str(out)],
        stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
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

    rows = sum(c.to_record_batch().num_rows for c in RrdReader(out / "run.rrd").stream().to_chunks()
               if c.entity_path == "/errors/e" and not c.is_static)
    assert rows == len(range(0, n, rerun_stride(load_config(out / "config.yaml"))))
    assert stdout.startswith("interrupted")
