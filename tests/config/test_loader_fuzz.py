"""Random overrides, documents and bytes given to the loader raise only ConfigError (Hypothesis)."""

from __future__ import annotations

import yaml
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.errors import ConfigError

KNOWN_KEYS = [
    "plant.type",
    "plant.control_direction",
    "plant.x0",
    "plant.params.m1",
    "plant.params.delta_e_deg",
    "sim.duration",
    "sim.timestep",
    "sim.integrator",
    "sim.divergence_bound",
    "reference.amplitude",
    "reference.frequency",
    "disturbance.type",
    "disturbance.period",
    "controller.type",
    "controller.k1",
    "controller.k0",
    "controller.lambda",
    "controller.robust.type",
    "controller.robust.k",
    "controller.adaptation.gamma0",
    "controller.adaptation.sigma",
    "controller.fuzzy.inputs",
    "controller.fuzzy.universe.lo",
    "controller.fuzzy.universe.n_sets",
    "controller.fuzzy.universes.q1",
    "controller.k0_adaptive.enabled",
    "output.rerun",
    "output.rerun_every",
]


scalars = st.one_of(
    st.none(),
    st.booleans(),
    st.integers(-(10**6), 10**6),
    st.floats(allow_nan=True, allow_infinity=True),
    st.text(max_size=12),
    st.sampled_from(["arm", "academic", "direct", "pd", "Euler", "RK4", "tanh", "q1", "save"]),
)


values = st.recursive(
    scalars,
    lambda inner: st.one_of(st.lists(inner, max_size=5), st.dictionaries(st.text(max_size=8), inner, max_size=4)),
    max_leaves=12,
)


keys = st.one_of(st.sampled_from(KNOWN_KEYS), st.text(alphabet="abcdefghijklmnopqrstuvwxyz._", min_size=1, max_size=20))


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(st.lists(st.tuples(keys, values), max_size=5))
def test_random_overrides_raise_only_config_errors(pairs):
    overrides = [
        f"{k}={yaml.safe_dump(v, default_flow_style=True).strip().removesuffix('...').strip()}" for k, v in pairs
    ]
    try:
        load_config(overrides=overrides)
    except ConfigError as exc:
        assert "\n" not in str(exc)


@settings(max_examples=300, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(
    st.dictionaries(
        st.sampled_from(["plant", "sim", "controller", "output", "reference", "disturbance", "x"]), values, max_size=4
    )
)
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
