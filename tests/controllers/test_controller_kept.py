"""What a controller keeps per process is keyed by all it depends on: the typed section (``typed_section``,
by ``plain_key`` of the cfg), the basis centres (read-only) and the reset's fill (``constant_fill``); and a
controller built from them is the controller built afresh."""

from __future__ import annotations

import copy

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import fuzzy_terms as FT
from fuzzy_mujoco.controllers import section_cache as C
from fuzzy_mujoco.controllers.controller import get_controller_class
from fuzzy_mujoco.controllers.section_cache import plain_key, typed_section
from fuzzy_mujoco.keys import Section
from fuzzy_mujoco.paper.adaptation_law import ST_Q, ST_QMAX, ST_SCALE
from fuzzy_mujoco.sim.experiment import plan_of


def _section(ctrl: str = "direct") -> tuple[type, dict]:
    cfg = load_config(overrides=["sim.duration=0.01", f"controller.type={ctrl}"])
    return get_controller_class(ctrl), cfg["controller"]


def test_plain_key_tells_apart_every_two_different_values():
    distinct = [1, 1.0, True, "1", None, 0.0, -0.0, [1], (1,), {"a": 1}, {"1": 1}, {1: 1}, {True: 1},
                {"a": 1, "b": 2}, {"b": 2, "a": 1}, float("inf"), 1e-300, 0.1 + 0.2, 0.3]  # fmt: skip
    keys = [plain_key(v) for v in distinct]
    assert None not in keys and len(set(keys)) == len(distinct)
    assert plain_key({"a": [1.5, {"b": None}]}) == plain_key({"a": [1.5, {"b": None}]})
    for odd in (np.zeros(2), np.float64(1.0), Section({"a": 1}), object(), int, {"a": [np.int64(1)]}):
        assert plain_key(odd) is None, odd


def _leaves(d, path=()):
    if isinstance(d, dict):
        for k, v in d.items():
            yield from _leaves(v, (*path, k))
    elif isinstance(d, list):
        for i, v in enumerate(d):
            yield from _leaves(v, (*path, i))
    else:
        yield path, d


def _changed(v):
    if isinstance(v, bool):
        return not v
    if isinstance(v, (int, float)):
        return v + 1 if v == 0 else v * 1.5
    if v is None:
        return 0.5
    return str(v) + "x"


@pytest.mark.parametrize("ctrl", ["direct", "indirect", "nussbaum", "pd", "smc"])
def test_a_kept_section_is_served_only_for_the_same_data(ctrl):
    cls, cfg = _section(ctrl)
    C._SECTIONS.clear()
    first = typed_section(cls, cfg)
    assert typed_section(cls, copy.deepcopy(cfg)) is first  # the same data: the kept section
    assert first == Section(cfg, cls.DEFAULTS)
    for path, v in _leaves(cfg):  # any one leaf changed: a section of the changed data
        other = copy.deepcopy(cfg)
        node = other
        for k in path[:-1]:
            node = node[k]
        node[path[-1]] = _changed(v)
        got = typed_section(cls, other)
        assert got is not first, path
        assert got.to_dict() == Section(other, cls.DEFAULTS).to_dict(), path
    assert typed_section(cls, cfg) is first


def test_a_kept_section_is_per_class_and_per_defaults_object(monkeypatch):
    cls, cfg = _section("direct")
    ind = get_controller_class("indirect")
    a = typed_section(cls, cfg)
    assert typed_section(ind, cfg) is not a
    monkeypatch.setattr(cls, "DEFAULTS", {**cls.DEFAULTS})  # another DEFAULTS object: typed again
    assert typed_section(cls, cfg) is not a


def test_a_non_plain_cfg_is_typed_every_time():
    cls, cfg = _section("direct")
    odd = {**cfg, "k1": np.array([0.2, 0.2])}
    assert typed_section(cls, odd) is not typed_section(cls, odd)


def _old_reset_view(ctrl):
    """What the reset wrote before: ``integrals = [np.full(n, θ0)]`` through the setter, ‖I‖ by norm."""
    ctrl.integrals = [np.full(b.n_rules, ctrl.theta0) for b in ctrl.bases]
    ctrl.state.first[0] = 1
    ctrl.state.k0[:] = ctrl.k0_init
    ctrl.state.thn[:] = [np.linalg.norm(I) for I in ctrl.integrals]


def _bits(ctrl):
    pi, st = ctrl.state.pi, ctrl.state
    return [a.tobytes() for a in (pi.J, pi.st, pi.cnt_q, st.thn, st.first, st.k0)]


@pytest.mark.parametrize("ctrl_type", ["direct", "indirect", "nussbaum"])
@pytest.mark.parametrize("theta0", [0.0, -0.0, 0.3, -1.7e-3, 1e-300, 12345.678])
def test_the_reset_writes_what_the_integrals_setter_wrote(ctrl_type, theta0):
    cfg = load_config(overrides=["sim.duration=0.01", f"controller.type={ctrl_type}",
                                 f"controller.adaptation.theta0={theta0!r}"])  # fmt: skip
    plan = plan_of(cfg)
    cls = get_controller_class(ctrl_type)
    new = cls(plan.controller, plan.info)
    old = cls(plan.controller, plan.info)
    for c in (new, old):  # a state that is not the reset's everywhere
        c.state.pi.st[:] = 7.0
        c.state.pi.J[:] = 3.0
        c.state.pi.cnt_q[:] = 5
        c.state.thn[:] = 9.0
    _old_reset_view(old)
    new.reset()
    assert _bits(new) == _bits(old)
    assert np.all(new.state.pi.st[:, ST_SCALE] == 1.0)
    assert np.array_equal(new.state.pi.st[:, ST_Q], new.state.pi.st[:, ST_QMAX])


def test_the_fill_is_kept_by_the_exact_bits_of_theta0():
    FT._FILLS.clear()
    assert FT.constant_fill(0.5, 81) == FT.constant_fill(0.5, 81)
    assert FT.constant_fill(0.5, 81) != FT.constant_fill(0.5, 80)
    assert FT.constant_fill(0.5, 9) != FT.constant_fill(0.25, 9)
    FT.constant_fill(0.0, 3), FT.constant_fill(-0.0, 3)
    assert ((0.0).hex(), 3) in FT._FILLS and ((-0.0).hex(), 3) in FT._FILLS
    q, norm = FT.constant_fill(float("nan"), 4)
    assert np.isnan(q) and np.isnan(norm) and not any("nan" in k[0] for k in FT._FILLS)


def test_two_controllers_of_one_section_share_no_state_and_the_centres_are_read_only():
    cls, cfg = _section("direct")
    info = plan_of(load_config(overrides=["sim.duration=0.01"])).info
    a, b = cls(cfg, info), cls(cfg, info)
    assert a.section is b.section
    a.state.pi.J[:] = 1.0
    a.state.k0[:] = 2.0
    a.params.centres[:] = 5.0  # params are the controller's own arrays
    assert not np.any(b.state.pi.J) and not np.any(b.params.centres == 5.0)
    assert np.array_equal(b.state.k0, b.k0_init)
    for basis in b.bases:
        for c, u in zip(basis.input_centres, basis.universes):
            assert np.array_equal(c, np.linspace(u.lo, u.hi, u.n_sets)) and not c.flags.writeable


def _param_bits(params) -> list:
    out = []
    for v in params:
        if isinstance(v, tuple) and hasattr(v, "_fields"):
            out += _param_bits(v)
        else:
            out.append((type(v).__name__, v.tobytes() if isinstance(v, np.ndarray) else v))
    return out


def _arrays(params) -> list:
    return [a for v in params for a in (_arrays(v) if isinstance(v, tuple) else [v]) if isinstance(a, np.ndarray)]


@pytest.mark.parametrize("ctrl_type", ["direct", "indirect", "nussbaum"])
def test_a_controller_built_from_the_kept_derivation_is_the_one_built_afresh(ctrl_type):
    cfg = load_config(overrides=["sim.duration=0.01", f"controller.type={ctrl_type}",
                                 "controller.fuzzy.universes.qd2.n_sets=2", "controller.k1=[0.3, 0.7]"])  # fmt: skip
    plan = plan_of(cfg)
    cls = get_controller_class(ctrl_type)
    FT._DERIVED.clear()
    fresh = cls(plan.controller, plan.info)
    kept = cls(plan.controller, plan.info)  # from the kept entry
    assert len(FT._DERIVED) == 1 and kept.section is fresh.section
    assert _param_bits(kept.params) == _param_bits(fresh.params)
    assert _param_bits(kept.build().params) == _param_bits(fresh.build().params)
    assert [b.n_rules for b in kept.bases] == [b.n_rules for b in fresh.bases] and kept.sources == fresh.sources
    assert kept.gains is kept.params.pi.gains and np.array_equal(kept.gains, fresh.gains)
    # no array is shared: not with the other controller, nor with the kept entry
    for a in _arrays(kept.params):
        a[...] = 9
    again = cls(plan.controller, plan.info)
    assert _param_bits(again.params) == _param_bits(fresh.params)
    assert not any(np.shares_memory(a, b) for a in _arrays(again.params) for b in _arrays(fresh.params))


def test_the_kept_derivation_is_per_section_object_info_and_class(monkeypatch):
    _, cfg1 = _section("direct")
    plan = plan_of(load_config(overrides=["sim.duration=0.01", "controller.k1=[0.5, 0.1]"]))
    cls = get_controller_class("direct")
    FT._DERIVED.clear()
    a = cls(cfg1, plan.info)
    b = cls(plan.controller, plan.info)  # another section: its own entry, its own k1
    assert len(FT._DERIVED) == 2 and list(b.params.k1) == [0.5, 0.1] and list(a.params.k1) == [0.2, 0.2]
    C._SECTIONS.clear()  # an equal section but another object: derived again
    c = cls(cfg1, plan.info)
    assert c.section is not a.section and len(FT._DERIVED) == 3
    assert _param_bits(c.params) == _param_bits(a.params)

    class Own(cls):  # a subclass with its own _params is never served from the kept entries
        def _params(self, info):
            return super()._params(info)._replace(robust_k=99.0)

    n = len(FT._DERIVED)
    assert Own(cfg1, plan.info).params.robust_k == 99.0 and len(FT._DERIVED) == n
