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


def _naive_count(tree) -> int:
    """count_nodes' figure the slow way: every value, every key, the tree itself."""
    if isinstance(tree, dict):
        return 1 + sum(_naive_count(k) + _naive_count(v) for k, v in tree.items())
    if isinstance(tree, (list, tuple)):
        return 1 + sum(_naive_count(v) for v in tree)
    return 1


def test_count_nodes_counts_every_key_and_value_and_refuses_past_the_limit():
    import random

    from fuzzy_mujoco.config.validator import count_nodes

    rnd = random.Random(7)

    def tree(depth):
        r = rnd.random()
        if depth > 4 or r < 0.35:
            return rnd.choice([1, 2.5, "s", None, True, (1, (2, 3))])
        if r < 0.7:
            return {(f"k{i}" if rnd.random() < 0.9 else (i, "t")): tree(depth + 1) for i in range(rnd.randint(0, 5))}
        return [tree(depth + 1) for _ in range(rnd.randint(0, 5))]

    for _ in range(400):
        t = tree(0)
        n = _naive_count(t)
        assert count_nodes(t) == n
        assert count_nodes(t, limit=n) == n
        with pytest.raises(ConfigError, match=f"more than {n - 1} values"):
            count_nodes(t, limit=n - 1)
    shared = [1.0] * 10
    assert count_nodes({"a": shared, "b": shared}) == 1 + 2 + 2 * 11  # an alias counts each time it is met
    loop: list = []
    loop.append(loop)
    with pytest.raises(ConfigError, match="more than 1000 values"):
        count_nodes(loop, limit=1000)


def test_a_default_used_is_never_an_object_of_the_schema():
    """Defaults that can change (lists, mappings) are copies; scalar ones (a Vec included) are checked as
    they are, and every checked value of a full config is new or immutable."""
    from fuzzy_mujoco.config import schema
    from fuzzy_mujoco.config.loader import resolve_config

    cfg = resolve_config({})
    defaults = {id(k.default) for k in schema.BASE_KEYS if isinstance(k.default, (list, dict, schema.Vec))}
    seen = []

    def walk(v):
        seen.append(id(v))
        if isinstance(v, dict):
            [walk(x) for x in v.values()]
        elif isinstance(v, list):
            [walk(x) for x in v]

    walk(cfg)
    assert defaults and not defaults & set(seen)
    assert cfg["reference"]["phase"] == [0.0, 0.0] and all(type(v) is float for v in cfg["reference"]["phase"])
    cfg["sim"]["torque_limit"] = [1.0]
    cfg["plant"]["payload"]["offset"].append(9.0)
    assert resolve_config({}) == resolve_config({}) != cfg
