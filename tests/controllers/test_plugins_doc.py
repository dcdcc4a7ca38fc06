"""The snippets of docs/plugins.md run as written (each with its own imports), and do what the text says."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import controller as registry
from fuzzy_mujoco.sim.engine import run

DOC = Path(__file__).resolve().parents[2] / "docs" / "plugins.md"
BLOCKS = re.findall(r"```python\n(.*?)```", DOC.read_text(encoding="utf-8"), flags=re.S)
NAMES = ("doc_pd", "doc_counter", "doc_pi", "doc_keys")


@pytest.fixture(scope="module")
def snippets():
    spaces = []
    for code in BLOCKS:
        ns: dict = {"__name__": "doc_snippet"}
        exec(compile(code, str(DOC), "exec"), ns)  # noqa: S102 - our own documentation
        spaces.append(ns)
    yield spaces
    for name in NAMES:
        registry._REGISTRY.pop(name, None)


def test_every_snippet_imports_what_it_uses_and_runs(snippets):
    assert len(BLOCKS) == 4
    for code in BLOCKS:
        assert "import" in code.split("\n\n")[0]  # imports first, in every snippet


def test_the_plain_pd_and_the_compiled_pi_compute_their_laws(snippets):
    res = run(load_config(overrides=["controller.type=doc_pd", "sim.duration=0.05"]))
    s = res.series
    np.testing.assert_allclose(s["u"], 100.0 * s["e"] + 20.0 * s["e_dot"], rtol=1e-12)
    cfg = load_config(overrides=["controller.type=doc_pi", "sim.duration=0.05"])
    res = run(cfg, engine="interpreted")
    s, dt = res.series, cfg["sim"]["timestep"]
    integral = np.vstack([np.zeros((1, 2)), np.cumsum(s["e"][:-1] * dt, axis=0)])
    np.testing.assert_allclose(s["integral"], integral, rtol=1e-12, atol=1e-15)
    np.testing.assert_allclose(s["u"], 100.0 * s["e"] + 10.0 * integral, rtol=1e-12, atol=1e-12)
