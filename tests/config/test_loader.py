"""Config loading, validation and resolution."""

from __future__ import annotations

import copy

import pytest

from fuzzy_mujoco.config.loader import dump_config, load_config, parse_override, resolve_config
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.io.resources import config_path


def _write(tmp_path, text, name="c.yaml"):
    p = tmp_path / name
    p.write_text(text)
    return p


def test_builtin_defaults_are_example1_controller1():
    assert load_config() == load_config(config_path("paper/ex1_controller1.yaml"))


def test_defaults_carry_the_printed_values():
    c = load_config()
    ctrl = c["controller"]
    assert ctrl["type"] == "direct" and c["plant"]["type"] == "arm"
    assert ctrl["adaptation"]["gamma0"] == [500.0, 500.0] and ctrl["adaptation"]["gamma1"] == [500.0, 500.0]
    assert ctrl["adaptation"]["sigma"] == [0.005, 0.005] and ctrl["lambda"] == [2.0, 2.0]
    assert ctrl["k1"] == [0.2, 0.2] and ctrl["k0"] == [0.2, 0.2]
    assert c["plant"]["x0"] == [0.25, 0.0, 0.25, 0.0] and c["sim"]["duration"] == 20.0
    assert ctrl["fuzzy"]["inputs"] == [["q1", "qd1", "q2", "qd2"]] * 2


def test_resolved_config_resolves_to_itself(tmp_path):
    c = load_config(overrides=["controller.k1=[0.3, 0.4]", "sim.duration=1"])
    p = _write(tmp_path, dump_config(c))
    assert load_config(p) == c


def test_set_takes_yaml_typed_dotted_values():
    c = load_config(overrides=["sim.timestep=5e-4", "controller.robust.type=tanh", "plant.control_direction=-1"])
    assert c["sim"]["timestep"] == 5e-4 and c["controller"]["robust"]["type"] == "tanh"
    assert c["plant"]["control_direction"] == -1


@pytest.mark.parametrize(
    "overrides, key, fragment",
    [
        (["sim.timestep=-0.001"], "sim.timestep", "positive"),
        (["sim.timestep=0"], "sim.timestep", "positive"),
        (["sim.duration=.inf"], "sim.duration", "finite"),
        (["sim.timestep=fast"], "sim.timestep", "number"),
        (["controller.k1s=1"], "controller.k1s", "did you mean 'k1'"),
        (["simm.timestep=1"], "simm", "did you mean 'sim'"),
        (["controller.k1=[1, 2, 3]"], "controller.k1", "2 values"),
        (["controller.adaptation.gamma0=-5"], "controller.adaptation.gamma0", "non-negative"),
        (["plant.control_direction=2"], "plant.control_direction", "1, -1"),
        (["controller.type=fuzzy9"], "controller.type", "unknown controller"),
        (["plant.type=boat"], "plant.type", "unknown plant"),
        (["plant.params.m1=-1"], "plant.params.m1", ""),
        (["plant.x0=[1, 2]"], "plant.x0", "4 finite"),
        (["controller.fuzzy.universe.n_sets=1"], "controller.fuzzy.universe.n_sets", ">= 2"),
        (["controller.fuzzy.inputs=[[q1, bogus]]"], "controller.fuzzy.inputs", ""),
        (["controller.fuzzy.inputs=[[q1, bogus], [q1]]"], "controller.fuzzy.inputs", "bogus"),
        (["controller.fuzzy.universes.q1.lo=3"], "controller.fuzzy.universes.q1", ""),
        (["sim.integrator=Verlet"], "sim.integrator", "Euler"),
        (["output.rerun=loud"], "output.rerun", "save"),
        (["sim.integrator=rk4"], "sim.integrator", "did you mean 'RK4'"),
        (["plant.type=acadmic"], "plant.type", "did you mean 'academic'"),
        (["controller.kl=1"], "controller.kl", "did you mean 'k1'"),
        (["controller.zbar=x"], "controller.zbar", "controller.type indirect or nussbaum"),
        (["disturbance.period=0"], "disturbance.period", "positive"),
        (["sim.seed=-1"], "sim.seed", ">= 0"),
        (["sim.duration=0.0001"], "sim.duration", "at least one physics step"),
    ],
)
def test_bad_overrides_name_the_key(overrides, key, fragment):
    with pytest.raises(ConfigError) as info:
        load_config(overrides=overrides)
    msg = str(info.value)
    assert info.value.key is not None and info.value.key.startswith(key), msg
    assert fragment in msg
    assert "\n" not in msg


def test_bad_files(tmp_path):
    with pytest.raises(ConfigError, match="file not found"):
        load_config(tmp_path / "missing.yaml")
    with pytest.raises(ConfigError, match="is a folder"):
        load_config(tmp_path)
    bad = _write(tmp_path, "sim:\n  timestep: [1,\n")
    with pytest.raises(ConfigError, match=r"c\.yaml: YAML syntax error: line \d+"):
        load_config(bad)
    top = _write(tmp_path, "- 1\n- 2\n", "list.yaml")
    with pytest.raises(ConfigError, match="mapping at the top level"):
        load_config(top)
    unknown = _write(tmp_path, "sim:\n  time_step: 0.01\n", "u.yaml")
    with pytest.raises(ConfigError, match=r"u\.yaml: sim\.time_step: unknown key \(did you mean 'timestep'\?\)"):
        load_config(unknown)


def test_python_tags_are_refused_and_never_execute(tmp_path):
    marker = tmp_path / "pwned"
    evil = _write(tmp_path, f"sim: !!python/object/apply:os.system ['touch {marker}']\n")
    with pytest.raises(ConfigError, match="YAML"):
        load_config(evil)
    assert not marker.exists()


def test_error_names_set_as_source_and_file_otherwise(tmp_path):
    p = _write(tmp_path, "sim:\n  timestep: 0.001\n")
    with pytest.raises(ConfigError, match=r"^--set: sim\.duration"):
        load_config(p, ["sim.duration=-3"])
    bad = _write(tmp_path, "sim:\n  duration: -3\n", "b.yaml")
    with pytest.raises(ConfigError, match=r"b\.yaml: sim\.duration"):
        load_config(bad)


def test_yaml_off_is_the_rerun_mode_off(tmp_path):
    p = _write(tmp_path, "output:\n  rerun: off\n")
    assert load_config(p)["output"]["rerun"] == "off"


def test_resolve_does_not_mutate_input():
    raw = {"controller": {"k1": 0.5}}
    keep = copy.deepcopy(raw)
    resolve_config(raw)
    assert raw == keep


def test_rerun_every_auto_streams_at_most_1khz():
    from fuzzy_mujoco.config.loader import rerun_stride

    assert load_config()["output"]["rerun_every"] == "auto"
    for dt, k in ((1e-3, 1), (2e-3, 1), (5e-4, 2), (2e-4, 5), (3e-4, 4), (1e-4, 10)):
        assert rerun_stride(load_config(overrides=[f"sim.timestep={dt}"])) == k, dt
    assert rerun_stride(load_config(overrides=["sim.timestep=0.0002", "output.rerun_every=3"])) == 3
    for bad in ("0", "fast", "1.5", "true"):
        with pytest.raises(ConfigError, match="output.rerun_every"):
            load_config(overrides=[f"output.rerun_every={bad}"])


def test_set_without_equals_says_key_value():
    with pytest.raises(ConfigError, match="^--set: expected KEY=VALUE"):
        parse_override("sim.duration")


def test_a_key_value_given_as_the_config_path_says_to_use_set():
    with pytest.raises(ConfigError, match=r"^sim\.duration=5: file not found; to override a key, write --set"):
        load_config("sim.duration=5")
