"""The loader's section memo (config/section_memo.py): the plan of every run is the plan of a full walk."""

from __future__ import annotations

import collections
import copy
import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest

from fuzzy_mujoco.config import loader, section_memo
from fuzzy_mujoco.config.bounded_yaml import read_yaml
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.study.driver import load_spec
from fuzzy_mujoco.study.expand import Plan

STUDIES = sorted((Path(config_path("studies/robustness.yaml")).parent).glob("*.yaml"))
RUNS_PER_STUDY = 48  # every run of the small studies; the first 48 of the large ones (then every 7th)


def flat(obj):
    """A plan (or any part of it) as plain comparable data: arrays by dtype, shape and bytes, functions by name."""
    if dataclasses.is_dataclass(obj) and not isinstance(obj, type):
        return (type(obj).__name__, [(f.name, flat(getattr(obj, f.name))) for f in dataclasses.fields(obj)])
    if isinstance(obj, tuple) and hasattr(obj, "_fields"):
        return (type(obj).__name__, [(k, flat(v)) for k, v in zip(obj._fields, obj)])
    if isinstance(obj, np.ndarray):
        return ("array", obj.dtype.str, obj.shape, obj.tobytes())
    if isinstance(obj, dict):
        return ("dict", [(k, flat(v)) for k, v in obj.items()])
    if isinstance(obj, (list, tuple)):
        return (type(obj).__name__, [flat(v) for v in obj])
    if callable(obj):
        return ("fn", getattr(obj, "__module__", ""), getattr(obj, "__qualname__", repr(obj)))
    return (type(obj).__name__, repr(obj))


def resolved(plan: Plan, run: int, memo: bool, monkeypatch) -> tuple:
    monkeypatch.setattr(section_memo, "ENABLED", memo)
    notices: list[str] = []
    try:
        rp = loader.resolve_plan(plan.raw_config(run), source="s", notices=notices, base_dir=plan.spec.folder)
    except ConfigError as exc:
        return ("error", str(exc))
    return flat(rp), notices


def study_runs(n: int) -> list[int]:
    return list(range(min(n, RUNS_PER_STUDY))) + list(range(RUNS_PER_STUDY, n, 7))


@pytest.mark.parametrize("path", STUDIES, ids=[p.stem for p in STUDIES])
def test_every_packaged_studys_run_plans_equal_the_full_walk(path, monkeypatch):
    plan = Plan(load_spec(path))
    section_memo.clear()
    runs = study_runs(len(plan))
    memo = [resolved(plan, i, True, monkeypatch) for i in runs]  # the memo fills and is hit
    full = [resolved(plan, i, False, monkeypatch) for i in runs]
    assert len(section_memo._MEMO) > 0
    assert memo == full


def _spy(walked: list, real):
    """``validate`` that records each section it walks (a call with ``section``: the whole config's top
    level, whose sections go through the memo, is not a walk)."""

    def spy(t, k, c, p="", **kw):
        if not kw:
            walked.append(p)
        return real(t, k, c, p, **kw)

    return spy


def test_a_hit_gives_the_notices_again_and_its_own_copy(monkeypatch):
    raw = read_yaml(config_path("paper/ex1_controller1.yaml"))
    raw.setdefault("output", {})["timeseries"] = "full"
    section_memo.clear()
    walked = []
    real = section_memo.validate
    monkeypatch.setattr(section_memo, "validate", _spy(walked, real))
    a = loader.resolve_config(copy.deepcopy(raw), notices=[])
    first = len(walked)
    b = loader.resolve_config(copy.deepcopy(raw), notices=[])
    assert first > 5 and len(walked) == first  # the second config walked no section
    assert a == b
    b["sensor"]["noise"] = "changed"  # each config is its own copy
    assert loader.resolve_config(copy.deepcopy(raw), notices=[]) == a


def test_a_notice_given_by_a_section_is_given_again_on_a_hit():
    raw = {"sim": {"engine": "reference", "duration": 0.01}}  # the deprecated name: a notice from sim
    section_memo.clear()
    notices = [[], []]
    cfgs = [loader.resolve_config(copy.deepcopy(raw), notices=n) for n in notices]
    assert notices[0] == notices[1] == ["sim.engine: 'reference' is deprecated; it means 'interpreted' (use that)"]
    assert cfgs[0] == cfgs[1] and cfgs[0]["sim"]["engine"] == "interpreted"


def test_a_bad_swept_value_gives_the_same_error_with_or_without_the_memo(monkeypatch):
    spec = {"base": "paper/ex1_controller1", "grid": {"plant.params.me": [2.0, -1.0], "controller.k0": [0.1, "x"]}}
    plan = Plan(load_spec(spec))
    for memo in (True, False, True):
        monkeypatch.setattr(section_memo, "ENABLED", memo)
        with pytest.raises(ConfigError) as err:
            plan.validate()
        assert (
            str(err.value)
            == "<spec>: run 1: controller.k0: expected a number or a list of one number per output, got 'x'"
        )


@pytest.mark.parametrize(
    "value", [1, 1.0, True, (1.0,), [1.0], {"a": 1}, {1: 2}, np.float64(1.0), "1", collections.OrderedDict(a=1)]
)
def test_plain_tag_tells_types_apart_and_refuses_what_is_not_plain_data(value):
    plain = (1, 1.0, True, (1.0,), [1.0], {"a": 1}, {1: 2}, "1", 0.0, -0.0, {"a": 1, "b": 2}, {"b": 2, "a": 1})
    tags = {section_memo.plain_tag(v) for v in plain}
    assert len(tags) == len(plain) and None not in tags  # -0.0 is not 0.0, key order counts
    if isinstance(value, (np.floating, collections.OrderedDict)):
        assert section_memo.plain_tag(value) is None
        assert section_memo.plain_tag({"k": [value]}) is None  # nested too
    assert section_memo.plain_tag(list(range(100)), budget=50) is None


class _Str(str):
    pass


@pytest.mark.parametrize(
    "value",
    [np.zeros(3), np.float64(2.5), _Str("x"), collections.OrderedDict(a=[1.0]), bytearray(b"ab"), len, {1, 2}],
    ids=["array", "np-scalar", "str-subclass", "ordered-dict", "bytearray", "function", "set"],
)
def test_plain_copy_is_deepcopy_for_what_is_not_plain_data_inside(value):
    tree = {"a": [1.0, {"b": value}], "c": (value, -0.0)}
    out = section_memo.plain_copy(tree)
    ref = copy.deepcopy(tree)
    for got, want in ((out["a"][1]["b"], ref["a"][1]["b"]), (out["c"][0], ref["c"][0])):
        assert type(got) is type(want)  # never a numpy array turned into bytes, a subclass into its base
        assert np.array_equal(got, want) if isinstance(want, np.ndarray) else got == want
    assert out["a"][1] is not tree["a"][1] and math.copysign(1.0, out["c"][1]) == -1.0


def test_plain_copy_keeps_shared_parts_shared_order_bits_and_self_reference():
    shared = [0.1, 2**70, "s"]
    tree = {"z": shared, "a": {"x": shared, "n": float("nan"), "t": (1, 1.0, True, None)}}
    tree["me"] = tree
    out = section_memo.plain_copy(tree)
    assert out is not tree and out["me"] is out
    assert out["z"] is out["a"]["x"] and out["z"] is not shared and out["z"] == shared
    assert list(out) == ["z", "a", "me"] and [type(v) for v in out["a"]["t"]] == [int, float, bool, type(None)]
    assert math.isnan(out["a"]["n"])
    deep: list = []
    for _ in range(5000):  # deeper than the pickler goes: no pickle (and no exception)
        deep = [deep]
    assert section_memo.plain_pickle(deep) is None


def test_a_new_key_tree_never_matches_an_old_entry(monkeypatch):
    from fuzzy_mujoco.config import plan_builder

    raw = read_yaml(config_path("paper/ex1_controller1.yaml"))
    section_memo.clear()
    loader.resolve_config(copy.deepcopy(raw))
    plan_builder._KEY_TREES.clear()  # the next config gets a new tree object
    walked = []
    real = section_memo.validate
    monkeypatch.setattr(section_memo, "validate", _spy(walked, real))
    loader.resolve_config(copy.deepcopy(raw))
    assert "controller" in walked


def test_the_kept_pickler_pickles_as_pickle_does_after_a_refusal_and_in_every_thread():
    import pickle
    import threading

    value = {"a": [1.0, -0.0, None, True, "x", (2, 3)], "b": {"c": 2**80}}
    want = pickle.dumps(value, pickle.HIGHEST_PROTOCOL)
    assert section_memo.plain_pickle(value) == want
    assert section_memo.plain_pickle({"a": [1.0, np.zeros(2)]}) is None  # refused halfway through
    assert section_memo.plain_pickle(value) == want  # nothing of the refused one left behind
    got = []
    threads = [threading.Thread(target=lambda: got.append(section_memo.plain_pickle(value))) for _ in range(4)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert got == [want] * 4
