"""The validator's checks of values: fuzzy universes, and the number of steps a run can record."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.errors import ConfigError


@pytest.mark.parametrize(
    "override, key, fragment",
    [
        ("controller.fuzzy.universes.q1.lo=[1]", "controller.fuzzy.universes.q1.lo", "expected a finite number"),
        ("controller.fuzzy.universes.q1.lo=abc", "controller.fuzzy.universes.q1.lo", "expected a finite number"),
        ("controller.fuzzy.universes.q1.n_sets=2.5", "controller.fuzzy.universes.q1.n_sets", "expected an integer"),
        ("controller.fuzzy.universes.q1.n_sets=1", "controller.fuzzy.universes.q1.n_sets", ">= 2"),
        ("controller.fuzzy.universes.q1.kind=boxy", "controller.fuzzy.universes.q1.kind", "triangular"),
        ("controller.fuzzy.universes.q1.nsets=3", "controller.fuzzy.universes.q1", "did you mean 'n_sets'"),
        ("controller.fuzzy.universes.q1=3", "controller.fuzzy.universes.q1", "expected a mapping"),
        ("controller.fuzzy.universe.n_sets=2.5", "controller.fuzzy.universe.n_sets", "expected an integer"),
    ],
)
def test_bad_universe_values_are_config_errors(override, key, fragment):
    with pytest.raises(ConfigError) as info:
        load_config(overrides=[override])
    assert info.value.key == key and fragment in str(info.value), str(info.value)
    assert str(info.value).startswith("--set: ")


def test_a_run_of_more_steps_than_can_be_recorded_is_refused_at_validation():
    from fuzzy_mujoco.config.schema import MAX_STEPS

    with pytest.raises(ConfigError, match=r"sim\.duration: .* steps; a run records every step"):
        load_config(overrides=["sim.duration=1e9"])
    assert load_config(overrides=[f"sim.duration={MAX_STEPS * 1e-3:g}"])["sim"]["duration"] == MAX_STEPS * 1e-3
