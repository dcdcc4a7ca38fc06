"""A plugin's own section, typed and read-only (``keys.Section``, ``Controller.section``), and the old
``self.cfg[...]`` way that third-party plugins written before it still use."""

from __future__ import annotations

import copy
import pickle

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import Controller, List, PlantInfo, Section, Vec, register_controller
from fuzzy_mujoco.controllers.controller import get_controller_class
from fuzzy_mujoco.keys import MapOf

DEFAULTS = {
    "lambda": Vec(2.0),
    "kp": Vec(100.0),
    "gains": List(float, 3),
    "names": List(str),
    "table": [0.0, 0.0],
    "robust": {"type": "sign", "k": 10.0},
    "fuzzy": {"inputs": None, "universe": {"lo": -3.0, "n_sets": 3}, "universes": MapOf("universe")},
    "limit": 5,
}
VALUES = {
    "lambda": [2.0, 3.0],
    "kp": [100, 50],
    "gains": [1, 2, 3],
    "names": ["a", "b"],
    "table": [1, 2],
    "robust": {"type": "sat", "k": 4.0},
    "fuzzy": {
        "inputs": [["q1", "qd1"], ["q2"]],
        "universe": {"lo": -3, "n_sets": 3},
        "universes": {"q1": {"lo": -1.0}},
    },
    "limit": 7,
}
ARM = PlantInfo(2, (2, 2), ("q1", "qd1", "q2", "qd2"), "arm")


def test_values_are_typed_by_their_defaults():
    sec = Section(VALUES, DEFAULTS)
    for key, want in (("kp", [100.0, 50.0]), ("gains", [1.0, 2.0, 3.0]), ("table", [1.0, 2.0])):
        got = getattr(sec, key)
        assert isinstance(got, np.ndarray) and got.dtype == float and got.tolist() == want, key
    assert sec.lambda_.tolist() == [2.0, 3.0] and sec["lambda"] is sec.lambda_  # a keyword: trailing _
    assert sec.names == ("a", "b") and sec.limit == 7 and isinstance(sec.limit, int)
    assert isinstance(sec.robust, Section) and (sec.robust.type, sec.robust.k) == ("sat", 4.0)
    assert sec.fuzzy.inputs == (("q1", "qd1"), ("q2",))
    assert sec.fuzzy.universe.lo == -3 and isinstance(sec.fuzzy.universes.q1, Section)
    assert sec.fuzzy.universes.q1.lo == -1.0
    # an undeclared λ is still per output (the schema declares it for every controller)
    assert Section({"lambda": [1, 2]}).lambda_.dtype == float


def test_a_section_is_read_only():
    sec = Section(VALUES, DEFAULTS)
    with pytest.raises(AttributeError, match="read-only"):
        sec.kp = [1.0, 2.0]
    with pytest.raises(ValueError):  # numpy: assignment destination is read-only
        sec.kp[0] = 1.0
    with pytest.raises(TypeError):
        sec["kp"] = 1.0  # type: ignore[index]
    with pytest.raises(AttributeError, match="no key 'kq'"):
        sec.kq  # noqa: B018
    VALUES["robust"]["k"] = 99.0  # the source changing afterwards does not reach the section
    try:
        assert sec.robust.k == 4.0
    finally:
        VALUES["robust"]["k"] = 4.0


def test_to_dict_pickle_and_copy_give_the_values_back():
    sec = Section(VALUES, DEFAULTS)
    plain = sec.to_dict()
    assert plain["kp"] == [100.0, 50.0] and plain["fuzzy"]["inputs"] == [["q1", "qd1"], ["q2"]]
    assert plain["robust"] == {"type": "sat", "k": 4.0} and isinstance(plain["fuzzy"]["universes"]["q1"], dict)
    for other in (pickle.loads(pickle.dumps(sec)), copy.deepcopy(sec)):
        assert other.to_dict() == plain and other == sec
    assert sec == {**VALUES, "kp": [100.0, 50.0]} and sec != {**VALUES, "kp": [100.0, 51.0]}


def test_builtins_read_their_validated_section_once():
    cfg = load_config(overrides=["controller.type=indirect", "controller.D=[1, -1]", "controller.k1=[3, 4]"])
    ctrl = get_controller_class("indirect")(cfg["controller"], ARM)
    assert ctrl.section is ctrl.section  # built once
    assert ctrl.section.D.tolist() == [1.0, -1.0] and ctrl.section.k1.tolist() == [3.0, 4.0]
    st = ctrl.build()
    assert st.params.D.tolist() == [1.0, -1.0] and st.params.fz.k1.tolist() == [3.0, 4.0]
    assert st.params.fz.k1.flags.writeable  # the stages get their own arrays, not the section's


def test_a_plugin_reading_self_cfg_still_runs():
    """The interface before ``self.section``: ``self.cfg[...]`` (raw validated values) keeps working."""

    @register_controller
    class OldStyle(Controller):
        name = "test_section_old_style"
        DEFAULTS = {"kp": Vec(80.0), "kd": Vec(15.0)}

        def torque(self, obs):
            return np.asarray(self.cfg["kp"]) * obs.e + np.asarray(self.cfg["kd"]) * obs.e_dot

    @register_controller
    class NewStyle(Controller):
        name = "test_section_new_style"
        DEFAULTS = {"kp": Vec(80.0), "kd": Vec(15.0)}

        def torque(self, obs):
            return self.section.kp * obs.e + self.section.kd * obs.e_dot

    old = fm.run(None, {"controller.type": "test_section_old_style", "sim.duration": 0.05})
    new = fm.run(None, {"controller.type": "test_section_new_style", "sim.duration": 0.05})
    assert old.status == new.status == "completed"
    assert np.array_equal(old.series["u"], new.series["u"]) and np.any(old.series["u"] != 0.0)
    assert get_controller_class("test_section_old_style") is OldStyle


def test_section_is_built_from_the_class_defaults():
    class Probe(Controller):
        name = "probe"
        DEFAULTS = {"kp": Vec(1.0), "mode": "a"}

    ctrl = Probe({"kp": [1, 2], "mode": "b", "lambda": [1.0, 1.0]}, ARM)
    assert ctrl.section.kp.dtype == float and ctrl.section.mode == "b" and ctrl.cfg["kp"] == [1, 2]


def test_no_builtin_controller_or_plant_reads_the_raw_section():
    """The built-ins read ``self.section`` / ``param_section``: no ``self.cfg`` and no ``cfg[...]`` read in
    controllers/ (controller.py only keeps ``self.cfg`` for older plugins) nor in the arm and academic plants."""
    import re
    from pathlib import Path

    root = Path(fm.__file__).parent
    files = [*sorted((root / "controllers").glob("*.py")), root / "plants" / "arm.py", root / "plants" / "academic.py"]
    found = []
    for path in files:
        for n, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            raw = re.search(r"\bcfg\[", line) or (path.name != "controller.py" and "self.cfg" in line)
            if raw:
                found.append(f"{path.relative_to(root)}:{n}: {line.strip()}")
    assert not found, found
