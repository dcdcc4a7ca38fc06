"""Shared fixtures: short runs of the paper's configs (the full 20 s run is shared across tests), and the
Hypothesis profiles.

Hypothesis profiles (docs/testing.md): with ``CI`` set (any value but "", "0", "false", "no"), ``ci``: a
fixed seed (``derandomize``: the examples are a function of the test alone) and no example database, so
a run's verdict depends only on the code, never on an earlier run's failures or on chance. Otherwise
``dev``: Hypothesis's random search with its local database (``.hypothesis/``), which replays a failure
found earlier until it is fixed. ``HYPOTHESIS_PROFILE=ci|dev`` chooses explicitly. A test's own
``@settings(max_examples=...)`` keeps its example count under both.
"""

from __future__ import annotations

import os

import pytest
from hypothesis import settings

# Hypothesis's own "ci" profile (loaded by it when it sees CI in the environment, whatever its value) made
# explicit, so .ci/run, a developer's CI=1 and a CI service get the same settings
settings.register_profile("ci", settings.get_profile("ci"), derandomize=True, database=None, print_blob=True)
settings.register_profile("dev", settings.get_profile("default"))  # not the default of the moment: CI may have loaded "ci"


def hypothesis_profile(env: dict[str, str]) -> str:
    """``ci`` or ``dev`` for the environment ``env`` (see the module docstring)."""
    if env.get("HYPOTHESIS_PROFILE"):
        return env["HYPOTHESIS_PROFILE"]
    return "ci" if env.get("CI", "").strip().lower() not in ("", "0", "false", "no") else "dev"


settings.load_profile(hypothesis_profile(dict(os.environ)))

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim.engine import run as simulate


@pytest.fixture(scope="session")
def default_run():
    """`fuzzy-mujoco run` on the built-in defaults (Example 1, controller 1, 20 s)."""
    cfg = load_config()
    return cfg, simulate(cfg)


MAX_WORKERS = 4
"""``-n auto`` (pyproject's addopts) runs one worker per core up to this: every worker compiles or loads the
numba chains it meets, so more workers than cores only adds memory and start-up."""


def pytest_xdist_auto_num_workers(config: pytest.Config) -> int:
    """The number of workers ``-n auto`` starts (pytest-xdist's hook)."""
    return max(1, min(MAX_WORKERS, os.cpu_count() or 1))


SLOW = (
    "tests/controllers/test_controller3_sensing.py::test_it_holds_300_s_and_the_paper_law_does_not",
    "tests/controllers/test_nussbaum_long.py::test_paper_law_drifts_and_diverges_dead_zone_holds",
    "tests/viz/test_screenshot.py::",
    "tests/study/test_sweep_run.py::test_a_local_ray_instance_gives_the_same_table",
    "tests/study/test_sweep_crash.py::test_on_ray_",
    "tests/study/test_sweep_crash.py::test_killing_the_driver_with_sigkill_takes_its_workers_with_it",
    "tests/cli/test_warmup.py::",
    "tests/controllers/test_example_plugin.py::",
    "tests/plants/test_plant_plugin.py::test_the_installed_plant_is_listed_and_runs_three_outputs",
    "tests/io/test_flat_memory.py::test_peak_memory_does_not_grow_with_the_run",
    "tests/cli/test_main.py::test_console_script_and_module_agree",
    "tests/cli/test_main.py::test_installed_package_finds_its_asset_and_default_experiment",
    "tests/sim/test_chain.py::test_compiled_equals_interpreted[",
    "tests/test_hypothesis_profile.py::",
    "tests/cli/test_interrupt.py::test_signal_during_a_run_keeps_partial_outputs",
)
"""The slow tier (``-m slow``; the fast tier is ``-m "not slow"``), by node id prefix, in one place: long
horizons, the real-viewer screenshot, sweeps on Ray and killed drivers, installs of the example packages,
memory probes in subprocesses, the compiled-vs-interpreted runs of every controller and Hypothesis's
profile probes. CI runs both tiers (the README's test command)."""


def pytest_collection_modifyitems(config: pytest.Config, items: list[pytest.Item]) -> None:
    """Mark the :data:`SLOW` tests ``slow``."""
    for item in items:
        if item.nodeid.startswith(SLOW):
            item.add_marker(pytest.mark.slow)
