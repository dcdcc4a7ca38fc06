"""Controller plugins: the registry, the PD example and third-party discovery by entry point."""

from __future__ import annotations

import textwrap

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import available_controllers, get_controller_class
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim.engine import run as simulate
from tests.support.cli import child_env, cli

PLUGIN = textwrap.dedent(
    '''
    import numpy as np
    from fuzzy_mujoco.controllers import Controller
    from fuzzy_mujoco.controllers.fuzzy_terms import Vec

    class Saturated(Controller):
        """u = clip(kp e + kd ė, ±limit), with a counter as adaptive state."""
        name = "saturated_pd"
        DEFAULTS = {"lambda": Vec(2.0), "kp": Vec(50.0), "kd": Vec(10.0), "limit": 30.0}
        CONSTRAINTS = {"limit": "positive"}

        def __init__(self, cfg, info):
            super().__init__(cfg, info)
            self.kp, self.kd, self.limit = np.array(cfg["kp"]), np.array(cfg["kd"]), cfg["limit"]
            self.steps = 0

        def torque(self, obs):
            return np.clip(self.kp * obs.e + self.kd * obs.e_dot, -self.limit, self.limit)

        def advance(self, dt):
            self.steps += 1

        def diagnostics(self):
            return {"steps": float(self.steps)}
    '''
)


@pytest.fixture
def plugin_path(tmp_path, monkeypatch):
    """A third-party package with an entry point, importable from tmp_path (no install)."""
    (tmp_path / "thirdparty_ctrl.py").write_text(PLUGIN)
    dist = tmp_path / "thirdparty_ctrl-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: thirdparty-ctrl\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[fuzzy_mujoco.controllers]\nsaturated_pd = thirdparty_ctrl:Saturated\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_builtins_are_registered():
    names = available_controllers()
    assert {"direct", "pd"} <= set(names)
    assert get_controller_class("direct").name == "direct"


def test_pd_example_plugin_runs_and_tracks():
    cfg = load_config(overrides=["controller.type=pd", "sim.duration=10"])
    assert cfg["controller"]["kp"] == [100.0, 100.0]
    res = simulate(cfg)
    assert res.status == "completed"
    # closed form check of the law on the recorded rows
    s = res.series
    np.testing.assert_allclose(s["u"], 100.0 * s["e"] + 20.0 * s["e_dot"], rtol=1e-12)
    # a fixed-gain PD tracks, but with a visible lag under the ±1 N·m square wave
    assert max(res.metrics["rms_error_tail"]) < 0.1
    assert "theta_norm" not in s


def test_third_party_controller_found_by_entry_point(plugin_path):
    assert "saturated_pd" in available_controllers()
    cfg = load_config(overrides=["controller.type=saturated_pd", "controller.limit=5", "sim.duration=0.5"])
    notes = []
    res = simulate(cfg, notice=notes.append)
    assert res.status == "completed" and res.extra["engine"] == "interpreted"
    assert len(notes) == 1 and "'saturated_pd' is plain Python" in notes[0] and "\n" not in notes[0]
    assert np.max(np.abs(res.series["u"])) <= 5.0
    assert res.series["steps"][-1] == 499.0  # diagnostics are recorded, advance ran once per step
    with pytest.raises(ConfigError, match="sim.engine"):  # a plain-Python plugin cannot run compiled
        simulate(cfg, engine="compiled")
    with pytest.raises(ConfigError, match="controller.limit"):
        load_config(overrides=["controller.type=saturated_pd", "controller.limit=-1"])


def test_third_party_controller_from_the_cli(plugin_path, tmp_path):
    env = child_env(plugin_path)
    out = tmp_path / "run"
    proc = cli("run", "--set", "controller.type=saturated_pd", "--set", "sim.duration=0.2", "--out", str(out), env=env,
               timeout=120)
    assert proc.returncode == 0, proc.stderr
    assert (out / "metrics.json").is_file()


def test_unknown_controller_lists_the_known_ones():
    with pytest.raises(ConfigError, match=r"unknown controller 'nope'; expected one of .*direct"):
        get_controller_class("nope")


PLANT_PLUGIN = textwrap.dedent(
    '''
    from fuzzy_mujoco.plants.academic import AcademicPlant

    class Mirrored(AcademicPlant):
        """The academic plant under another name, found through the plants' entry-point group."""
        name = "mirrored_academic"
    '''
)


def test_third_party_plant_found_by_entry_point(tmp_path, monkeypatch):
    (tmp_path / "thirdparty_plant.py").write_text(PLANT_PLUGIN)
    dist = tmp_path / "thirdparty_plant-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: thirdparty-plant\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text("[fuzzy_mujoco.plants]\nmirrored_academic = thirdparty_plant:Mirrored\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    from fuzzy_mujoco.plants import plant as base

    monkeypatch.delitem(base._PLANTS, "mirrored_academic", raising=False)
    assert "mirrored_academic" in base.available_plants()
    a = simulate(load_config(overrides=["plant.type=mirrored_academic", "sim.duration=0.3"]))
    b = simulate(load_config(overrides=["plant.type=academic", "sim.duration=0.3"]))
    assert a.extra["engine"] == "compiled" and np.array_equal(a.series["x"], b.series["x"])
    monkeypatch.delitem(base._PLANTS, "mirrored_academic")


def test_every_builtin_declares_sound_keys():
    from fuzzy_mujoco.controllers.controller import class_problems

    for name in ("computed_torque", "direct", "indirect", "nussbaum", "pd", "smc"):
        assert class_problems(get_controller_class(name)) == [], name


def test_register_controller_refuses_unsound_keys():
    from fuzzy_mujoco.controllers import Controller, List, register_controller
    from fuzzy_mujoco.errors import PluginError

    class Typo(Controller):
        name = "typo_ctrl"
        DEFAULTS = {"kp": 1.0, "names": List(str, 2, ["a", "b"]), "mixed": [1.0, "a"], "arr": np.zeros(2)}
        CONSTRAINTS = {"kp": "int>=x", "names": "positive", "kq": "positive"}

    with pytest.raises(PluginError) as info:
        register_controller(Typo)
    text = str(info.value)
    assert "controller plugin 'typo_ctrl'" in text and "stage register" in text and "\n" not in text
    for fragment in ("unknown constraint 'int>=x'", "'positive' applies to numbers", "'kq', which DEFAULTS",
                     "'mixed' mixes types", "'arr' is a ndarray"):
        assert fragment in text, fragment
    assert "typo_ctrl" not in available_controllers()
