"""A sweep builds each run's plan once, and the loader resolves what runs share (key tree, controller) once."""

from __future__ import annotations

import copy

from fuzzy_mujoco.config import loader, plan_builder, schema
from fuzzy_mujoco.config.bounded_yaml import read_yaml
from fuzzy_mujoco.controllers.controller import get_controller_class
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.study import expand
from fuzzy_mujoco.study.driver import run_sweep

SPEC = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.01"],
        "samples": {"n": 4, "seed": 1, "plant.params.me": {"uniform": [1.5, 2.5]}}}  # fmt: skip


def test_each_run_plan_is_built_once(tmp_path, monkeypatch):
    """Validation builds every run's plan; the probe and the worker reuse it (the probe used to take run 0's)."""
    built: list[str] = []
    real = expand.resolve_plan

    def counting(raw, source="<defaults>", notices=None, base_dir=None):
        built.append(source)
        return real(raw, source=source, notices=notices, base_dir=base_dir)

    monkeypatch.setattr(expand, "resolve_plan", counting)
    out = run_sweep(SPEC, out=tmp_path / "s", workers=1)
    assert out.counts == {"completed": 4}
    assert sorted(built) == sorted(f"<spec>: run {i}" for i in range(4))


def test_key_tree_and_controller_section_resolved_once_for_runs_that_share_them(monkeypatch):
    plan_builder._KEY_TREES.clear()
    plan_builder._CONTROLLERS.clear()
    calls = {"keys": 0, "resolve": 0}
    real_keys = schema.config_keys
    ctrl_cls = get_controller_class("direct")
    real_resolve = ctrl_cls.resolve.__func__

    def keys(*a):
        calls["keys"] += 1
        return real_keys(*a)

    def resolve(cls, cfg, info):
        calls["resolve"] += 1
        return real_resolve(cls, cfg, info)

    monkeypatch.setattr(schema, "config_keys", keys)
    monkeypatch.setattr(ctrl_cls, "resolve", classmethod(resolve))
    raw = read_yaml(config_path("paper/ex1_controller1.yaml"))
    cfgs = []
    for me in (1.5, 2.0, 2.5):
        r = copy.deepcopy(raw)
        r.setdefault("plant", {}).setdefault("params", {})["me"] = me
        cfgs.append(loader.resolve_plan(r).cfg)
    assert calls == {"keys": 1, "resolve": 1}
    assert [c["plant"]["params"]["me"] for c in cfgs] == [1.5, 2.0, 2.5]
    assert cfgs[0]["controller"] == cfgs[2]["controller"]
    cfgs[0]["controller"]["fuzzy"]["inputs"].append("x")  # each run's section is its own copy
    assert cfgs[1]["controller"] == cfgs[2]["controller"] != cfgs[0]["controller"]
    r = copy.deepcopy(raw)
    r.setdefault("controller", {})["k0"] = 0.5  # another section: resolved anew
    loader.resolve_plan(r)
    assert calls == {"keys": 1, "resolve": 2}


def test_fuzzy_basis_built_once_per_distinct_universes(monkeypatch):
    from fuzzy_mujoco.controllers import fuzzy_inputs

    fuzzy_inputs._BASES.clear()
    built = []
    real = fuzzy_inputs._build_basis
    monkeypatch.setattr(fuzzy_inputs, "_build_basis", lambda n, u: built.append(tuple(n)) or real(n, u))
    u = {"x1": {"lo": -1.0, "hi": 1.0, "n_sets": 3, "kind": "gaussian"}}
    a = fuzzy_inputs.build_basis(["x1"], u)
    assert fuzzy_inputs.build_basis(["x1"], copy.deepcopy(u)) is a
    u["x1"]["hi"] = 2.0
    b = fuzzy_inputs.build_basis(["x1"], u)
    assert b is not a and len(built) == 2
