"""The one schema: every key declared once, documented, in docs/config.md, and read by the validator."""

from __future__ import annotations

from pathlib import Path
from typing import ClassVar

import pytest

from fuzzy_mujoco.config import schema
from fuzzy_mujoco.config.loader import config_warnings, dump_config, load_config
from fuzzy_mujoco.config.schema_table import builtin_plugins, markdown, readme_table
from fuzzy_mujoco.controllers import Controller
from fuzzy_mujoco.errors import ConfigError

README = Path(__file__).resolve().parents[2] / "docs" / "config.md"  # the page that carries the key table
MJCF_ARM = Path(__file__).resolve().parents[2] / "examples" / "mjcf_arm" / "six_joint_arm.xml"


def _leaves(tree, prefix=""):
    for k, v in tree.items():
        path = f"{prefix}.{k}" if prefix else k
        if isinstance(v, dict) and v and k != "universes":
            yield from _leaves(v, path)
        else:
            yield path


def test_readme_key_table_is_the_generated_one():
    table = readme_table(README.read_text(encoding="utf-8"))
    assert table is not None, "docs/config.md lost its schema-table markers"
    assert table == markdown(), "run: python -m fuzzy_mujoco.config.schema_table --write docs/config.md"


@pytest.mark.parametrize("ctrl", sorted(builtin_plugins()[1]))
@pytest.mark.parametrize("plant", sorted(builtin_plugins()[0]))
def test_every_resolved_key_is_in_the_table_with_a_doc(plant, ctrl):
    table = markdown()
    extra = [f"plant.model={MJCF_ARM}"] if plant == "mjcf" else []  # an mjcf plant is shaped by its model
    cfg = load_config(overrides=[f"plant.type={plant}", f"controller.type={ctrl}", *extra])
    for path in _leaves(cfg):
        shown = path + ".NAME" if path.endswith("universes") else path
        if path == "plant.params" and not cfg["plant"]["params"]:
            continue  # a plant without parameters (its table row is that of the plant that has them)
        assert f"| `{shown}` |" in table, path
    keys = schema.config_keys(*_classes(plant, ctrl))
    assert all(k.doc for k in keys), [k.path for k in keys if not k.doc]


def _classes(plant, ctrl):
    plants, ctrls = builtin_plugins()
    return plants[plant], ctrls[ctrl]


def test_table_covers_the_keys_it_used_to_miss():
    table = markdown()
    for key in ("reference.type", "output.rerun_url", "sim.seed", "metrics.tracking_tolerance"):
        assert f"| `{key}` |" in table


def test_each_key_is_declared_once():
    paths = [k.path for k in schema.BASE_KEYS]
    assert len(paths) == len(set(paths))
    for plant_cls in builtin_plugins()[0].values():
        for ctrl_cls in builtin_plugins()[1].values():
            paths = [k.path for k in schema.config_keys(plant_cls, ctrl_cls)]
            assert len(paths) == len(set(paths))


def test_validator_reads_the_schema(monkeypatch):
    """Changing a rule in the schema changes what the loader accepts: there is no second copy."""
    i = next(i for i, k in enumerate(schema.BASE_KEYS) if k.path == "sim.integrator")
    keys = list(schema.BASE_KEYS)
    keys[i] = schema.Key("sim.integrator", "RK4", "test", rule=("RK4",))
    monkeypatch.setattr(schema, "BASE_KEYS", tuple(keys))
    assert load_config()["sim"]["integrator"] == "RK4"
    with pytest.raises(ConfigError, match="expected one of RK4"):
        load_config(overrides=["sim.integrator=Euler"])


class _Plugin(Controller):
    name = "schema_test_plugin"
    DEFAULTS: ClassVar[dict] = {"gain": schema.Vec(3.0), "mode": "a", "inner": {"steps": 4}}
    CONSTRAINTS: ClassVar[dict] = {"gain": "positive", "mode": ("a", "b"), "inner.steps": "int>=1"}
    DOCS: ClassVar[dict] = {"gain": "the plugin's gain", "mode": "a or b", "inner.steps": "how many"}
    UNITS: ClassVar[dict] = {"gain": "N·m/rad"}


@pytest.fixture
def plugin(monkeypatch):
    from fuzzy_mujoco.controllers import controller

    monkeypatch.setitem(controller._REGISTRY, _Plugin.name, _Plugin)
    return _Plugin


def test_a_plugin_declares_its_keys_through_the_schema(plugin):
    keys = {k.path: k for k in schema.controller_keys(plugin)}
    assert keys["controller.gain"].kind == "vec" and keys["controller.gain"].unit == "N·m/rad"
    assert keys["controller.inner.steps"].rule == "int>=1" and keys["controller.mode"].doc == "a or b"
    cfg = load_config(overrides=[f"controller.type={plugin.name}", "controller.gain=[1, 2]"])
    # controller.period is the chain's (every controller has it), and so is lambda (eq. 7, 27: S and v are
    # computed for every controller) when the plugin does not declare it; the rest the plugin's own
    assert cfg["controller"] == {"type": plugin.name, "period": None, "lambda": [1.0, 1.0], "gain": [1.0, 2.0],
                                 "mode": "a", "inner": {"steps": 4}}


@pytest.mark.parametrize("override, fragment", [
    ("controller.gian=1", "did you mean 'gain'"),
    ("controller.gain=-1", "positive"),
    ("controller.mode=c", "expected one of a, b"),
    ("controller.inner.steps=1.5", "expected an integer"),
    ("controller.inner.step=2", "did you mean 'steps'"),
])
def test_a_plugin_gets_the_same_one_line_errors(plugin, override, fragment):
    with pytest.raises(ConfigError) as info:
        load_config(overrides=[f"controller.type={plugin.name}", override])
    msg = str(info.value)
    assert msg.startswith("--set: controller.") and fragment in msg and "\n" not in msg


def test_a_key_of_another_controller_type_says_which():
    with pytest.raises(ConfigError) as info:
        load_config(overrides=["controller.nussbaum.function=N1"])
    msg = str(info.value)
    assert "belongs to controller.type nussbaum" in msg and "controller.type direct" in msg
    with pytest.raises(ConfigError, match="belongs to controller.type indirect"):
        load_config(overrides=["controller.D=[1, -1]"])


@pytest.mark.parametrize("typo, meant", [("controller.kl", "k1"), ("controller.kO", "k0"), ("sim.sed", "seed")])
def test_short_key_typos_get_a_suggestion(typo, meant):
    with pytest.raises(ConfigError, match=f"did you mean '{meant}'"):
        load_config(overrides=[f"{typo}=1"])


def test_new_keys_have_their_defaults_and_rules():
    cfg = load_config()
    assert cfg["sim"]["seed"] is None and cfg["metrics"]["tracking_tolerance"] == 0.05
    assert load_config(overrides=["sim.seed=7"])["sim"]["seed"] == 7
    for bad, key in (("sim.seed=-1", "sim.seed"), ("sim.seed=1.5", "sim.seed"),
                     ("metrics.tracking_tolerance=0", "metrics.tracking_tolerance")):
        with pytest.raises(ConfigError) as info:
            load_config(overrides=[bad])
        assert info.value.key == key


def test_timestep_null_is_the_controllers_recommended_step(monkeypatch):
    from fuzzy_mujoco.controllers import get_controller_class

    assert load_config()["sim"]["timestep"] == schema.FALLBACK_TIMESTEP  # no recommendation: 1 ms
    cls = get_controller_class("nussbaum")
    monkeypatch.setattr(cls, "RECOMMENDED_TIMESTEP", {"arm": 2e-4}, raising=False)
    monkeypatch.setattr(cls, "MAX_STABLE_TIMESTEP", {"arm": 2.5e-4}, raising=False)
    cfg = load_config(overrides=["controller.type=nussbaum"])
    assert cfg["sim"]["timestep"] == 2e-4  # the resolved config records the step used
    assert "timestep: 0.0002" in dump_config(cfg) and config_warnings(cfg) == []
    notices: list[str] = []
    unsafe = load_config(overrides=["controller.type=nussbaum", "sim.timestep=0.001"], notices=notices)
    assert unsafe["sim"]["timestep"] == 1e-3 and len(notices) == 1
    assert "sim.timestep=0.0002" in notices[0] and "0.00025" in notices[0]
    assert config_warnings(unsafe) == notices


def test_a_run_shorter_than_one_step_is_refused():
    with pytest.raises(ConfigError, match=r"sim\.duration: expected at least one physics step"):
        load_config(overrides=["sim.duration=0.0005"])
    assert load_config(overrides=["sim.duration=0.001"])["sim"]["duration"] == 0.001


def test_engine_reference_is_a_deprecated_alias_of_interpreted():
    notices: list[str] = []
    cfg = load_config(overrides=["sim.engine=reference"], notices=notices)
    assert cfg["sim"]["engine"] == "interpreted" and "deprecated" in notices[0]
    assert load_config(overrides=["sim.engine=interpreted"])["sim"]["engine"] == "interpreted"
    with pytest.warns(UserWarning, match="deprecated"):
        load_config(overrides=["sim.engine=reference"])


@pytest.mark.parametrize("period", ["0", "-1", "[1, 0]", "[-6.28, 6.28]"])
def test_disturbance_period_must_be_positive(period):
    """Planted bug 3 of issue 13: deleting the rule lets a zero or negative period through."""
    with pytest.raises(ConfigError) as info:
        load_config(overrides=[f"disturbance.period={period}"])
    assert info.value.key == "disturbance.period" and "positive" in str(info.value)
