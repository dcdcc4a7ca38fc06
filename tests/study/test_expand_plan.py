"""``study/expand.py``'s plan: copy semantics of a base's lists, the caches (swept values, kept run plans,
what a pickled plan carries), and the errors of a bad base or key, each by source, key and message."""

from __future__ import annotations

import copy
import pickle

import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.study.expand import VALUES_KEPT, Plan
from fuzzy_mujoco.study.spec import Axis, Spec, check_spec

SRC = "sweeps/mine.yaml"
BASE = "paper/ex1_controller1"
INPUTS = ["q1", "qd1", "q2", "qd2"]  # the base's fuzzy inputs of each joint


def plan_of(grid, base=BASE, **spec) -> Plan:
    return Plan(check_spec({"base": base, "grid": grid, **spec}, source=SRC))


def refused(call, key: str, source: str = f"{SRC}: run 0") -> ConfigError:
    with pytest.raises(ConfigError) as err:
        call()
    e = err.value
    assert (e.source, e.key) == (source, key), str(e)
    assert str(e) == f"{source}: {key}: {e.message}" and "\n" not in str(e)
    return e


def test_a_key_inside_a_nested_list_of_the_base_changes_that_run_only():
    # controller.fuzzy.inputs is a list of lists in the base: the way down goes through list index 0
    plan = plan_of({"controller.fuzzy.inputs[0][1]": ["q2", "qd2"]})
    base = copy.deepcopy(plan._bases[repr(BASE)])
    raws = [plan.raw_config(r) for r in (0, 1)]
    assert [r["controller"]["fuzzy"]["inputs"] for r in raws] == [
        [["q1", "q2", "q2", "qd2"], INPUTS],
        [["q1", "qd2", "q2", "qd2"], INPUTS],
    ]
    assert plan._bases[repr(BASE)] == base  # the base's tree (and its resolution) untouched
    assert plan.raw_config(0) == raws[0]  # run 1 did not leak into run 0
    assert plan.config(1)["controller"]["fuzzy"]["inputs"][0] == ["q1", "qd2", "q2", "qd2"]


def test_a_nested_list_copied_from_the_resolved_defaults_is_copied_all_the_way_down():
    # the base leaves controller.fuzzy out: the list of lists is copied from its resolution (the defaults)
    base = {"plant": {"type": "arm"}, "controller": {"type": "direct"}}
    plan = plan_of({"controller.fuzzy.inputs[1][0]": ["qd1", "q1"]}, base=base)
    kept = copy.deepcopy(plan._bases[repr(base)])
    assert plan.raw_config(0)["controller"]["fuzzy"]["inputs"] == [INPUTS, ["qd1", "qd1", "q2", "qd2"]]
    assert plan._bases[repr(base)] == kept  # the resolved defaults not written through a shallow copy
    assert plan.raw_config(1)["controller"]["fuzzy"]["inputs"] == [INPUTS, INPUTS]


def test_an_index_one_past_a_list_in_the_base_is_a_config_error_naming_the_run_and_key():
    plan = plan_of({"controller.fuzzy.inputs[2][0]": ["q1"]})
    e = refused(lambda: plan.config(0), "controller.fuzzy.inputs[2][0]")
    assert e.message == f"index 2 is out of range of {[INPUTS, INPUTS]!r}"


def test_a_key_below_a_list_of_the_base_is_a_config_error_naming_the_run_and_key():
    plan = plan_of({"plant.x0.a.b": [1.0]})
    e = refused(lambda: plan.config(0), "plant.x0.a.b")
    assert e.message == "cannot set a key below [0.25, 0.0, 0.25, 0.0]"


def test_an_index_below_a_mapping_shows_the_mapping_as_the_base_wrote_it():
    plan = plan_of({"plant[0]": [1.0]})
    written = plan._bases[repr(BASE)][0]["plant"]
    e = refused(lambda: plan.config(0), "plant[0]")
    assert e.message == f"index 0 is out of range of {written!r}"  # not the resolved plant, with its defaults


def test_a_key_inside_a_list_that_an_earlier_swept_key_made_longer_than_the_bases():
    # the base has one disturbance term; the first swept key makes it two, the second sets a key of the
    # second term, which the base's resolution (one term) does not have
    square = {"type": "square", "amplitude": 1.0}
    base = {"plant": {"type": "arm"}, "controller": {"type": "pd"}, "disturbance": [dict(square)]}
    two = [dict(square), {"type": "sinusoid", "amplitude": 2.0}]
    plan = plan_of({"disturbance": [two], "disturbance[1].amplitude": [0.5]}, base=base)
    assert plan.raw_config(0)["disturbance"] == [square, {"type": "sinusoid", "amplitude": 0.5}]
    terms = plan.config(0)["disturbance"]
    assert [t["type"] for t in terms] == ["square", "sinusoid"] and terms[1]["amplitude"] == [0.5, 0.5]


def test_a_base_with_an_anchor_and_its_alias_gets_the_swept_value_in_both_places(tmp_path):
    (tmp_path / "base.yaml").write_text(
        "plant: {type: arm}\ncontroller:\n  type: direct\n  fuzzy:\n    inputs: [&in [q1, qd1, q2, qd2], *in]\n"
    )
    (tmp_path / "sweep.yaml").write_text("base: base.yaml\ngrid:\n  controller.fuzzy.inputs[0][1]: [q2]\n")
    from fuzzy_mujoco.study.driver import load_spec

    plan = Plan(load_spec(tmp_path / "sweep.yaml"))
    inputs = plan.raw_config(0)["controller"]["fuzzy"]["inputs"]
    assert inputs[0] == inputs[1] == ["q1", "q2", "q2", "qd2"]  # one list in the file: changed in both places
    assert plan.config(0)["controller"]["fuzzy"]["inputs"] == [["q1", "q2", "q2", "qd2"]] * 2


def test_swept_values_that_are_lists_of_lists_are_handed_out_as_deep_copies():
    plan = plan_of({"controller.fuzzy.inputs": [[list(INPUTS), list(INPUTS)]]})
    v = plan.values(0)
    v["controller.fuzzy.inputs"][0][0] = "changed"
    assert plan.values(0)["controller.fuzzy.inputs"] == [INPUTS, INPUTS]  # the kept values untouched
    assert plan.raw_config(0)["controller"]["fuzzy"]["inputs"] == [INPUTS, INPUTS]


def test_raw_config_uses_the_values_it_is_given():
    plan = plan_of({"controller.k0": [0.1, 0.2, 0.3]})
    given = plan.raw_config(0, plan.values(2))
    assert given["controller"]["k0"] == 0.3  # run 2's value ...
    assert (
        given["sim"]["seed"] == plan.raw_config(0)["sim"]["seed"] != plan.raw_config(2)["sim"]["seed"]
    )  # run 0's seed
    assert plan.raw_config(0, {"controller.k0": 0.7})["controller"]["k0"] == 0.7


def test_validate_keeps_exactly_keep_plans():
    plan = plan_of({"controller.k0": [0.1, 0.2, 0.3, 0.4]})
    assert plan.validate(keep=2) == 4
    assert sorted(plan._cache) == [0, 1]


def test_a_kept_plan_is_handed_out_once_unless_asked_to_stay_kept():
    plan = plan_of({"controller.k0": [0.1, 0.2]})
    plan.validate()
    kept = plan._cache[0]
    assert plan.run_plan(0, keep=True) is kept and plan.run_plan(0, keep=True) is kept  # the driver's probe
    assert plan.run_plan(0) is kept  # the worker's: handed out, and no longer held
    again = plan.run_plan(0)
    assert again is not kept and again.cfg == kept.cfg and 0 not in plan._cache
    assert plan.run_plan(1) is not plan.run_plan(1)


def test_a_pickled_plan_carries_no_kept_plans_or_values_and_resolves_again():
    plan = plan_of({"controller.k0": [0.1, 0.2]}, samples={"n": 3, "plant.params.me": {"uniform": [1.5, 2.5]}})
    plan.validate()
    for run in range(len(plan)):
        plan.values(run)
    back = pickle.loads(pickle.dumps(plan))  # what a spawned or Ray worker receives
    assert back._cache == {} and back._values == {} and len(plan._cache) == len(plan._values) == 6
    assert [back.values(r) for r in range(6)] == [plan.values(r) for r in range(6)]
    assert back.run_plan(3).cfg == plan.run_plan(3).cfg


def test_the_values_cache_is_bounded_and_gives_the_drawn_values():
    plan = plan_of({}, samples={"n": 3 * VALUES_KEPT, "plant.params.me": {"uniform": [1.5, 2.5]}})
    first, held = [], []
    for r in range(3 * VALUES_KEPT):
        first.append(plan.values(r))
        held.append(len(plan._values))
    assert max(held) == VALUES_KEPT and min(held) == 1  # never more than VALUES_KEPT runs' values held
    assert [plan.values(r) for r in range(3 * VALUES_KEPT)] == first == [plan._values_of(r) for r in range(len(plan))]


def test_asks_series_reads_each_swept_base():
    def base(series: str) -> dict:
        return {"plant": {"type": "arm"}, "controller": {"type": "pd"}, "output": {"timeseries": series}}

    plan = Plan(check_spec({"grid": {"base": [base("full"), base("off"), base("every:10")]}}, source=SRC))
    assert [plan.asks_series(r) for r in range(3)] == [True, False, True]
    plan = Plan(check_spec({"base": base("off"), "grid": {"output.timeseries": ["full", "off"]}}, source=SRC))
    assert [plan.asks_series(r) for r in range(2)] == [True, False]


def test_asks_series_takes_yaml_off_which_reads_as_false_for_off(tmp_path):
    # YAML 1.1 reads an unquoted off as false: a base file or a swept list written so asks for no series
    (tmp_path / "base.yaml").write_text("plant: {type: arm}\ncontroller: {type: pd}\noutput: {timeseries: off}\n")
    (tmp_path / "sweep.yaml").write_text("base: base.yaml\ngrid:\n  controller.kp: [50.0, 80.0]\n")
    (tmp_path / "swept.yaml").write_text("base: base.yaml\ngrid:\n  output.timeseries: [off, full]\n")
    from fuzzy_mujoco.study.driver import load_spec

    plan = Plan(load_spec(tmp_path / "sweep.yaml"))
    assert plan._bases[repr("base.yaml")][0]["output"]["timeseries"] is False
    assert [plan.asks_series(r) for r in range(2)] == [False, False]
    plan = Plan(load_spec(tmp_path / "swept.yaml"))
    assert plan.values(0)["output.timeseries"] is False
    assert [plan.asks_series(r) for r in range(2)] == [False, True]


@pytest.mark.parametrize("ref", [5, 1.5, ["paper/ex1_controller1"]])
def test_a_swept_base_that_is_no_reference_names_the_spec_and_base(ref):
    spec = check_spec({"grid": {"base": [BASE, ref]}}, source=SRC)
    e = refused(lambda: Plan(spec), "base", source=SRC)
    assert e.message == f"expected a config path, a packaged name or a mapping, got {ref!r}"


def test_a_swept_base_that_is_not_found_names_the_spec_and_base():
    spec = check_spec({"grid": {"base": ["paper/no_such_config"]}}, source=SRC)
    e = refused(lambda: Plan(spec), "base", source=SRC)
    assert (
        e.message
        == "no config file or packaged config 'paper/no_such_config' (packaged names look like paper/ex1_controller1)"
    )


def test_a_spec_built_in_python_with_a_bad_key_is_refused_by_the_plan_naming_the_spec():
    spec = Spec(SRC, BASE, [], [Axis(["controller.k0", "not a key"], [[0.1], [0.2]], zipped=True)])
    e = refused(lambda: Plan(spec), "not a key", source=SRC)
    assert e.message == "expected a dotted key like plant.x0[0], got 'not a key'"


def test_a_stored_base_is_not_changed_by_the_specs_overrides():
    """sweep.yaml keeps each base as it was read (``bases``); the overrides are applied to a copy, so a
    resumed sweep applies them to the same tree again, and the stored tree is the file's."""
    from fuzzy_mujoco.study.driver import load_spec

    first = Plan(load_spec({"base": BASE, "overrides": ["sim.duration=0.5", "plant.params.me=3.0"]}))
    stored = copy.deepcopy(first.spec.to_mapping()["bases"])
    assert stored[BASE]["sim"]["duration"] == 20.0 and stored[BASE]["plant"]["params"]["me"] == 2.0
    again = Plan(check_spec(first.spec.to_mapping(), source=SRC))  # what --resume builds from sweep.yaml
    assert again.spec.bases[BASE] == stored[BASE]  # not changed by building the plan again
    assert again.config(0)["sim"]["duration"] == first.config(0)["sim"]["duration"] == 0.5


def test_raw_config_shares_only_what_no_swept_key_reaches_and_never_the_values_given():
    """A run's raw tree copies the way to each swept key and shares the rest with the base (no copy of the
    whole tree per run); a value it was given is copied in, so changing the tree leaves the caller's alone."""
    plan = plan_of({"controller.fuzzy.inputs": [[list(INPUTS), list(INPUTS)]]})
    base = plan._bases[repr(BASE)][0]
    raw = plan.raw_config(0)
    assert raw["plant"] is base["plant"] and raw["reference"] is base["reference"]  # shared: nothing swept there
    assert raw["controller"] is not base["controller"] and raw["sim"] is not base["sim"]  # on a swept key's way
    given = {"controller.fuzzy.inputs": [list(INPUTS), list(INPUTS)]}
    raw = plan.raw_config(0, given)
    raw["controller"]["fuzzy"]["inputs"][0][0] = "changed"
    assert given["controller.fuzzy.inputs"] == [INPUTS, INPUTS]


def test_an_inline_base_is_not_changed_by_the_specs_overrides():
    inline = {"plant": {"type": "arm"}, "controller": {"type": "pd"}, "sim": {"duration": 2.0}}
    spec = check_spec({"base": inline, "overrides": ["sim.duration=0.5"]}, source=SRC)
    plan = Plan(spec)
    assert spec.to_mapping()["base"] == {
        "plant": {"type": "arm"},
        "controller": {"type": "pd"},
        "sim": {"duration": 2.0},
    }
    assert plan.config(0)["sim"]["duration"] == 0.5


@pytest.mark.parametrize("run", [-1, 4, 5])
def test_a_run_outside_the_plan_has_no_values(run):
    plan = plan_of({"controller.k0": [0.1, 0.2]}, samples={"n": 2, "controller.k1": {"uniform": [0.1, 0.2]}})
    assert len(plan) == 4 and plan.values(3)["controller.k0"] == 0.2
    with pytest.raises(IndexError):
        plan.values(run)


def test_validate_notes_each_kind_of_run_by_its_first_run():
    # --resume's header check reads these: each (controller type, plant type) and the first run of that kind
    plan = Plan(check_spec({"grid": {"base": [BASE, {"plant": {"type": "arm"}, "controller": {"type": "pd"}}],
                                     "sim.duration": [1.0, 2.0]}}, source=SRC))  # fmt: skip
    assert plan.validate() == 4
    assert plan.shapes == {"direct/arm": 0, "pd/arm": 2}


def test_one_joints_value_inside_a_list_entry_takes_the_other_from_the_resolved_base():
    # the base writes one amplitude for both joints; sweeping joint 2's takes joint 1's from the resolution
    square = {"type": "square", "amplitude": 1.0}
    base = {"plant": {"type": "arm"}, "controller": {"type": "pd"}, "disturbance": [dict(square)]}
    plan = plan_of({"disturbance[0].amplitude[1]": [0.5]}, base=base)
    assert plan.raw_config(0)["disturbance"] == [{"type": "square", "amplitude": [1.0, 0.5]}]
    assert plan.config(0)["disturbance"][0]["amplitude"] == [1.0, 0.5]
    assert plan._bases[repr(base)][0]["disturbance"] == [square]  # the base's tree untouched


def test_a_swept_sim_seed_is_the_runs_seed():
    plan = plan_of({"sim.seed": [7, 8]})
    assert [plan.raw_config(r)["sim"]["seed"] for r in range(2)] == [7, 8]
    assert [plan.config(r)["sim"]["seed"] for r in range(2)] == [7, 8]


def test_a_runs_values_are_drawn_once_while_kept(monkeypatch):
    plan = plan_of({"controller.k0": [0.1, 0.2]}, samples={"n": 2, "controller.k1": {"uniform": [0.1, 0.2]}})
    drawn = []
    real = plan._values_of
    monkeypatch.setattr(plan, "_values_of", lambda run: drawn.append(run) or real(run))
    for run in [0, 0, 1, 0, 1, 3, 3]:
        plan.values(run)
    assert drawn == [0, 1, 3]  # asked 7 times, drawn once a run


def test_a_kept_plan_keeps_its_values_until_it_is_handed_out(monkeypatch):
    """validate draws each run's values once; the worker's values() of a kept run draws them no more."""
    plan = plan_of({}, samples={"n": 3 * VALUES_KEPT, "plant.params.me": {"uniform": [1.5, 2.5]}})
    drawn: list[int] = []
    real = plan._values_of
    monkeypatch.setattr(plan, "_values_of", lambda run: drawn.append(run) or real(run))
    plan.validate(keep=2 * VALUES_KEPT)
    assert drawn == list(range(3 * VALUES_KEPT)) and sorted(plan._kept_values) == list(range(2 * VALUES_KEPT))
    for run in range(3 * VALUES_KEPT):  # what Runner.run asks, in order: values, plan, values again
        assert plan.values(run) == real(run)
        plan.run_plan(run)
        assert plan.values(run) == real(run)
    # runs past `keep` were drawn again (once each); the kept ones were not, and are let go with their plans
    assert drawn == list(range(3 * VALUES_KEPT)) + list(range(2 * VALUES_KEPT, 3 * VALUES_KEPT))
    assert plan._kept_values == {} and plan._cache == {}
    back = pickle.loads(pickle.dumps(plan_of({"controller.k0": [0.1, 0.2]})))
    assert back._kept_values == {}
