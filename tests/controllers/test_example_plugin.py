"""The shipped example plugin package (examples/custom_controller), installed, runs compiled.

The package is installed with pip into a temporary directory (``--target``; nothing touches the test
environment), then found through its entry point, from the CLI and from ``fuzzy_mujoco.sim.engine.run``.
"""

from __future__ import annotations

import importlib
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import available_controllers
from fuzzy_mujoco.sim.engine import run
from tests.support.cli import child_env, cli

EXAMPLE = Path(__file__).resolve().parents[2] / "examples" / "custom_controller"


@pytest.fixture(scope="module")
def installed(tmp_path_factory):
    target = tmp_path_factory.mktemp("plugin")
    proc = subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", str(target),
                           str(EXAMPLE)], capture_output=True, text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert list(target.glob("fm_example_pid-*.dist-info"))
    sys.path.insert(0, str(target))
    importlib.invalidate_caches()
    yield target
    sys.path.remove(str(target))
    for name in [m for m in sys.modules if m.startswith("fm_example_pid")]:
        del sys.modules[name]
    from fuzzy_mujoco.controllers import controller as base

    base._REGISTRY.pop("example_pid", None)


def test_the_installed_plugin_runs_compiled_and_computes_its_law(installed):
    assert "example_pid" in available_controllers()
    cfg = load_config(overrides=["controller.type=example_pid", "controller.ki=5", "sim.duration=2"])
    notes = []
    res = run(cfg, notice=notes.append)
    assert res.extra["engine"] == "compiled" and res.status == "completed"
    assert not any("plain Python" in n for n in notes)
    s, dt = res.series, cfg["sim"]["timestep"]
    # ∫e by explicit Euler, once per step, and u = kp e + kd ė + ki ∫e on every recorded row
    integral = np.vstack([np.zeros((1, 2)), np.cumsum(s["e"][:-1] * dt, axis=0)])
    np.testing.assert_allclose(s["integral"], integral, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(s["u"], 100.0 * s["e"] + 20.0 * s["e_dot"] + 5.0 * integral, rtol=1e-12, atol=1e-12)
    b = run(cfg, engine="interpreted")
    assert all(np.array_equal(v, b.series[k]) for k, v in s.items())


def test_the_installed_plugin_from_the_cli(installed, tmp_path):
    env = child_env(installed)
    out = tmp_path / "run"
    proc = cli("run", "--set", "controller.type=example_pid", "--set", "sim.duration=0.5", "--out", str(out), env=env,
               timeout=300)
    assert proc.returncode == 0, proc.stderr
    assert '"engine": "compiled"' in (out / "metrics.json").read_text()
    assert "plain Python" not in proc.stderr
