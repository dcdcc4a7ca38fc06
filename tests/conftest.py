"""Shared fixtures: short runs of the paper's configs (the full 20 s run is shared across tests)."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import run as simulate


@pytest.fixture(scope="session")
def default_run():
    """`fuzzy-mujoco run` on the built-in defaults (Example 1, controller 1, 20 s)."""
    cfg = load_config()
    return cfg, simulate(cfg)
