"""Properties of the loader (issue 13), over overrides generated from the schema itself.

1. resolve → dump → load → resolve gives the same config (the resolved config.yaml reruns the experiment);
2. every accepted ``--set`` round-trips: the value read back from the resolved config.yaml is the
   canonical form of the value given;
3. a config the validator accepts builds its experiment (plant, controller, reference) without error.
"""

from __future__ import annotations

import math

import yaml
from hypothesis import HealthCheck, example, given, settings
from hypothesis import strategies as st

from fuzzy_mujoco.config import schema
from fuzzy_mujoco.config.loader import dump_config, load_config, resolve_config
from fuzzy_mujoco.config.schema_table import builtin_plugins
from fuzzy_mujoco.errors import ConfigError

PLANTS, CTRLS = builtin_plugins()
numbers = st.one_of(st.sampled_from([0.0, -1.0, 1e-4, 0.5, 2.0, 30.0, 1e9]),
                    st.floats(-1e3, 1e3, allow_nan=False), st.integers(-5, 50))


def _values(key: schema.Key, p: int, n: int) -> st.SearchStrategy:
    """Values of the right kind (often in range, sometimes not), for one key."""
    kind = key.kind
    if isinstance(key.rule, tuple):
        choices = st.sampled_from(list(key.rule) + list(key.aliases))
        return st.one_of(choices, choices, st.text("abcxyz", max_size=3)) if kind == "string" else choices
    by_kind = {
        "number": numbers,
        "integer": st.integers(-2, 12),
        "bool": st.booleans(),
        "string": st.text("abc", max_size=3),
        "vec": st.one_of(numbers, st.lists(numbers, min_size=p, max_size=p), st.lists(numbers, max_size=3)),
        "state": st.lists(st.floats(-2, 2, allow_nan=False), min_size=n, max_size=n),
        "stride": st.one_of(st.just("auto"), st.integers(0, 20)),
        "url": st.sampled_from(["rerun+http://127.0.0.1:9876/proxy", "rerun+http://localhost:9/proxy"]),
    }
    out = by_kind.get(kind, st.none())
    return st.one_of(out, st.none()) if key.nullable else out


@st.composite
def configs(draw):
    plant = draw(st.sampled_from(sorted(PLANTS)))
    ctrl = draw(st.sampled_from(sorted(CTRLS)))
    keys = [k for k in schema.config_keys(PLANTS[plant], CTRLS[ctrl])
            if k.kind not in ("any", "mapping", "map_of") and k.path not in ("plant.type", "controller.type")]
    chosen = draw(st.lists(st.sampled_from(keys), max_size=4, unique_by=lambda k: k.path))
    p, n = PLANTS[plant].P, len(PLANTS[plant].STATE_NAMES)
    sets = {"plant.type": plant, "controller.type": ctrl, "sim.duration": 0.01}
    for k in chosen:
        sets[k.path] = draw(_values(k, p, n))
    if isinstance(sets["sim.duration"], (int, float)) and sets["sim.duration"] > 0:
        sets["sim.duration"] = min(sets["sim.duration"], 0.05)  # keeps property 3 cheap; <= 0 stays to be refused
    return sets


def _text(v) -> str:
    return yaml.safe_dump(v, default_flow_style=True).strip().removesuffix("...").strip()


def _get(cfg, path):
    for part in path.split("."):
        cfg = cfg[part]
    return cfg


def _canonical(v, key: schema.Key, p: int):
    if key.path == "reference.file" and isinstance(v, str):
        # a relative reference file is resolved against the config's folder (here: the working folder),
        # so the resolved config.yaml reruns from anywhere
        import os

        return os.path.abspath(v)
    if v is None:
        return {"stride": "auto"}.get(key.kind)
    if key.kind == "vec":
        return [float(x) for x in (v if isinstance(v, list) else [v] * p)]
    if key.kind in ("number", "state"):
        return [float(x) for x in v] if isinstance(v, list) else float(v)
    return key.aliases.get(v, v) if isinstance(v, str) else v


_SETTINGS = settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])


@_SETTINGS
@given(configs())
@example({"plant.type": "arm", "controller.type": "direct", "sim.duration": 0.01, "reference.file": ""})
def test_accepted_overrides_round_trip_through_config_yaml(tmp_path_factory, sets):
    overrides = [f"{k}={_text(v)}" for k, v in sets.items()]
    try:
        cfg = load_config(overrides=overrides, notices=[])
    except ConfigError:
        return
    path = tmp_path_factory.mktemp("rt") / "config.yaml"
    path.write_text(dump_config(cfg))
    again = load_config(path, notices=[])
    assert again == cfg  # property 1: resolve → dump → load → resolve is the identity
    assert resolve_config(cfg, notices=[]) == cfg
    plant_cls = PLANTS[cfg["plant"]["type"]]
    keys = {k.path: k for k in schema.config_keys(plant_cls, CTRLS[cfg["controller"]["type"]])}
    for k, v in sets.items():  # property 2: each --set value reads back as given (in canonical form)
        want = _canonical(v, keys[k], plant_cls.P)
        if want is not None:
            got = _get(again, k)
            assert got == want or (isinstance(want, float) and math.isclose(got, want)), (k, v, got)


@_SETTINGS
@given(configs())
def test_an_accepted_config_builds_its_experiment(sets):
    from fuzzy_mujoco.sim.experiment import Experiment

    overrides = [f"{k}={_text(v)}" for k, v in sets.items()]
    try:
        cfg = load_config(overrides=overrides, notices=[])
    except ConfigError:
        return
    Experiment.from_config(cfg)  # property 3: no late ConfigError, TypeError or ValueError
