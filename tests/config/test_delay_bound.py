"""``actuator.delay`` is bounded by the run's length: its ring buffer holds one command per step of delay.

Hypothesis found ``actuator.delay: 1e9`` (a multiple of the step, so accepted), whose buffer of 1e12
commands made the loader ask numpy for 14.6 TiB (a MemoryError, reported as an internal error). A
delay longer than the run never delivers a command, so such a config is refused by its key.
"""

from __future__ import annotations

import pytest

from fuzzy_mujoco.api.configs import load_plan
from fuzzy_mujoco.errors import ConfigError
from tests.support.cli import cli, one_error_line


def test_a_delay_beyond_the_run_is_refused_by_its_key_before_anything_is_allocated() -> None:
    with pytest.raises(ConfigError, match=r"actuator\.delay.*at most the run's length, sim\.duration = 0\.5 s"):
        load_plan("paper/ex1_controller1", ["sim.duration=0.5", "actuator.delay=1e9"])


def test_a_delay_of_the_whole_run_is_accepted_and_one_step_more_is_not() -> None:
    plan, _ = load_plan("paper/ex1_controller1", ["sim.duration=0.5", "actuator.delay=0.5"])
    assert plan.actuator.params.delay == plan.sim.n_steps == 500
    with pytest.raises(ConfigError, match=r"actuator\.delay"):
        load_plan("paper/ex1_controller1", ["sim.duration=0.5", "actuator.delay=0.501"])


def test_the_cli_refuses_it_in_one_line_with_exit_2() -> None:
    proc = cli("validate", "paper/ex1_controller1", "--set", "actuator.delay=1e9")
    assert proc.returncode == 2
    assert "actuator.delay" in one_error_line(proc) and "internal error" not in proc.stderr
