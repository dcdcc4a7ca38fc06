"""The loader's section memo (config/section_memo.py): the plan of every run is the plan of a full walk."""

from __future__ import annotations

import copy
import dataclasses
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


@pytest.mark.parametrize("value", [1, 1.0, True, (1.0,), [1.0], {"a": 1}, {1: 2}, np.float64(1.0), "1"])
def test_plain_tag_tells_types_apart_and_refuses_what_is_not_plain_data(value):
    tags = {section_memo.plain_tag(v) for v in (1, 1.0, True, (1.0,), [1.0], {"a": 1}, "1")}
    assert len(tags) == 7 and None not in tags
    if isinstance(value, np.floating) or (isinstance(value, dict) and 1 in value):
        assert section_memo.plain_tag(value) is None
    assert section_memo.plain_tag(list(range(100)), budget=50) is None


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
