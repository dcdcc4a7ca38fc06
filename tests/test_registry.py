"""One registry for controllers and plants (:mod:`fuzzy_mujoco.registry`) and its typed listing,
``fm.list_controllers()`` / ``fm.list_plants()``: frozen records, entry points that do not load listed with
the reason, and no module class swap behind ``fm.controllers``."""

from __future__ import annotations

import dataclasses
import sys
import types

import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.controllers import controller as ctrl_mod
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.plants import plant as plant_mod
from fuzzy_mujoco.registry import PluginRecord, Registry

GOOD = '''
from fuzzy_mujoco.controllers import Controller, Vec


class Good(Controller):
    """A gain on e, for the registry's tests.

    More text that the summary leaves out.
    """

    DEFAULTS = {"lambda": Vec(2.0), "gain": Vec(1.0), "inner": {"a": 1.0}}
'''


@pytest.fixture
def installed(tmp_path, monkeypatch):
    """A distribution ``fm-reg`` with a controller that loads, one whose module is missing, and a plant
    whose module is missing."""
    (tmp_path / "fm_reg_good.py").write_text(GOOD)
    dist = tmp_path / "fm_reg-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fm-reg\nVersion: 0.1\n")
    (dist / "entry_points.txt").write_text(
        "[fuzzy_mujoco.controllers]\nreg_good = fm_reg_good:Good\nreg_missing = fm_reg_nowhere:C\n"
        "[fuzzy_mujoco.plants]\nreg_missing_plant = fm_reg_nowhere:P\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    yield
    sys.modules.pop("fm_reg_good", None)
    for name in ("reg_good", "reg_missing"):
        ctrl_mod._REGISTRY.pop(name, None)


def test_builtins_are_listed_as_frozen_records_with_their_keys_and_doc():
    recs = {r.name: r for r in fm.list_controllers()}
    assert {"direct", "indirect", "nussbaum", "pd", "smc", "computed_torque"} <= set(recs)
    d = recs["direct"]
    assert isinstance(d, PluginRecord) and (d.kind, d.origin, d.package, d.entry_point) == (
        "controller", "built-in", "fuzzy-mujoco", None,
    )  # fmt: skip
    assert d.loads and d.problem == "" and d.doc == "u = θᵀψ(x̄) + K1 S + K0 Sign(S)  (eq. 39)."
    assert {"controller.k1", "controller.k0", "controller.adaptation.gamma0"} <= set(d.keys)
    assert recs["pd"].keys == ("controller.lambda", "controller.kp", "controller.kd")
    with pytest.raises(dataclasses.FrozenInstanceError):
        d.name = "x"  # type: ignore[misc]
    plants = {r.name: r for r in fm.list_plants()}
    assert {"arm", "academic", "mjcf"} <= set(plants)
    assert "plant.params.m1" in plants["arm"].keys and plants["mjcf"].keys[:2] == ("plant.model", "plant.joints")
    assert all(r.kind == "plant" and r.loads for r in plants.values())
    assert [r.name for r in fm.list_controllers()] == sorted(recs)


def test_entry_points_are_listed_loaded_or_with_the_reason(installed):
    recs = {r.name: r for r in fm.list_controllers()}
    good = recs["reg_good"]
    assert (good.origin, good.package, good.entry_point, good.loads) == (
        "entry point",
        "fm-reg",
        "fm_reg_good:Good",
        True,
    )
    assert good.doc == "A gain on e, for the registry's tests."
    assert good.keys == ("controller.lambda", "controller.gain", "controller.inner.a")
    bad = recs["reg_missing"]
    assert not bad.loads and bad.keys == () and bad.package == "fm-reg" and bad.entry_point == "fm_reg_nowhere:C"
    assert bad.problem.startswith("import: ModuleNotFoundError") and "fm_reg_nowhere" in bad.problem
    assert bad.line() == f"reg_missing  [fm-reg]  (does not load: {bad.problem})"
    assert recs["direct"].line() == "direct"
    plant = next(r for r in fm.list_plants() if r.name == "reg_missing_plant")
    assert not plant.loads and "ModuleNotFoundError" in plant.problem and plant.package == "fm-reg"


def test_controllers_and_plants_share_one_registry_class():
    assert isinstance(ctrl_mod.CONTROLLERS, Registry) and isinstance(plant_mod.PLANTS, Registry)
    assert ctrl_mod._REGISTRY is ctrl_mod.CONTROLLERS.classes and plant_mod._PLANTS is plant_mod.PLANTS.classes
    assert ctrl_mod.get_controller_class("pd") is ctrl_mod.CONTROLLERS.get("pd")
    assert plant_mod.available_plants() == plant_mod.PLANTS.names()


def test_a_registry_checks_looks_up_and_records_a_class_registered_in_code():
    checked = []

    def check(cls):
        checked.append(cls)
        if not getattr(cls, "name", ""):
            raise ValueError("no name")

    reg: Registry = Registry(
        "plant", "fuzzy_mujoco.errors", check=check, load=lambda ep: None, keys=lambda c: ["plant.x"]
    )

    class Toy:
        """Toy plant."""

        name = "toy_registry_plant"

    assert reg.register(Toy) is Toy and checked == [Toy]
    with pytest.raises(ValueError):
        reg.register(type("Nameless", (), {}))
    assert "toy_registry_plant" in reg.names() and reg.get("toy_registry_plant") is Toy
    with pytest.raises(ConfigError, match=r"unknown plant 'boat'; expected one of .*toy_registry_plant"):
        reg.get("boat")
    with pytest.raises(ConfigError, match=r"expected a plant name, got 3"):
        reg.get(3)
    rec = reg.record("toy_registry_plant")
    assert (rec.origin, rec.package, rec.keys, rec.doc, rec.loads) == ("code", None, ("plant.x",), "Toy plant.", True)
    assert (
        rec.entry_point
        == f"{__name__}:test_a_registry_checks_looks_up_and_records_a_class_registered_in_code.<locals>.Toy"
    )
    from fuzzy_mujoco import plugin_origin

    plugin_origin._ORIGINS.pop(("plant", "toy_registry_plant"))  # not a plugin of any later test


def test_fm_controllers_is_the_plain_subpackage():
    """No module class swap: ``fm.controllers`` is the subpackage (its interface), and not callable."""
    assert type(fm) is types.ModuleType and type(fm.controllers) is types.ModuleType
    assert fm.controllers.Controller is ctrl_mod.Controller and fm.plants.Plant is plant_mod.Plant
    assert not callable(fm.controllers) and not callable(fm.plants)
