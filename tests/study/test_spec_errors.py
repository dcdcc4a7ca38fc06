"""A bad sweep spec: each rule of ``study/spec.py`` refuses its input with one line naming the file, the key
and what was expected (the brief's rule for bad input), and the rules accept what they should.

Each error is checked by its parts (``source``, ``key``, the message's form "expected ..., got VALUE"), so
a rule that names the wrong key or drops the file fails here, not only a changed word.
"""

from __future__ import annotations

import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.study.driver import load_spec
from fuzzy_mujoco.study.spec import MAX_SPEC_CHARS, check_spec

SRC = "sweeps/mine.yaml"


def refused(raw, key: str, source: str = SRC) -> str:
    """The message of the one-line error ``check_spec`` gives for ``raw``, after checking its file and key."""
    with pytest.raises(ConfigError) as err:
        check_spec(raw, source=source)
    e = err.value
    assert e.source == source, f"the error does not name the file: {e}"
    assert e.key == key, f"the error names {e.key!r}, not {key!r}: {e}"
    assert str(e) == f"{source}: {key}: {e.message}" and "\n" not in str(e)
    return e.message


@pytest.mark.parametrize(
    "zip_, key, got",
    [
        ({}, "grid.zip", {}),  # an empty block: no key, no run
        ([{"sim.duration": [1.0, 2.0]}, {}], "grid.zip[1]", {}),  # the second of a list of blocks
        ([{"sim.duration": [1.0]}, 5], "grid.zip[1]", 5),
        ("sim.duration", "grid.zip", "sim.duration"),
    ],
)
def test_a_zip_block_must_be_a_non_empty_mapping_of_keys_to_lists(zip_, key, got):
    msg = refused({"grid": {"zip": zip_}}, key)
    assert msg.startswith("expected a mapping of dotted key to a list") and msg.endswith(f"got {got!r}")


def test_a_good_zip_block_is_one_axis_of_zipped_lists():
    spec = check_spec({"grid": {"zip": {"sim.duration": [1.0, 2.0], "controller.k1": [0.1, 0.2]}}}, source=SRC)
    assert spec.n_runs == 2 and spec.axes[0].keys == ["sim.duration", "controller.k1"] and spec.axes[0].zipped


@pytest.mark.parametrize("args", [[0, 1], [-1.0, 2.0], [3.0, 2.0]])
def test_loguniform_needs_a_positive_ordered_range(args):
    msg = refused({"samples": {"n": 2, "plant.params.me": {"loguniform": args}}}, "samples.plant.params.me")
    # what was expected names the distribution and both conditions (lo > 0, lo <= hi), then the value
    assert msg.startswith("loguniform: expected [lo, hi] with 0 < lo <= hi") and msg.endswith(f"got {args!r}")


def test_loguniform_accepts_a_positive_range_and_draws_inside_it():
    from fuzzy_mujoco.study.expand import Plan

    plan = Plan(check_spec({"samples": {"n": 20, "controller.k1": {"loguniform": [0.01, 1.0]}}}, source=SRC))
    draws = [plan.values(i)["controller.k1"] for i in range(20)]
    assert all(0.01 <= d <= 1.0 for d in draws) and len(set(draws)) == 20


def test_a_whole_config_is_swept_in_grid_never_sampled():
    msg = refused({"samples": {"n": 2, "base": {"choice": ["paper/ex1_controller1"]}}}, "samples.base")
    assert "grid" in msg and "not sampled" in msg  # it says where a base may be swept


@pytest.mark.parametrize("base", [5, 1.5, ["paper/ex1_controller1"], True])
def test_a_base_is_a_path_a_packaged_name_or_a_mapping(base):
    msg = refused({"base": base}, "base")
    assert msg.startswith("expected a config path, a packaged name or a mapping") and msg.endswith(f"got {base!r}")


@pytest.mark.parametrize("overrides", ["sim.duration=1.0", [1], ["sim.duration=1.0", None], {"sim.duration": 1}])
def test_overrides_are_a_list_of_key_value_strings(overrides):
    msg = refused({"overrides": overrides}, "overrides")
    assert msg.startswith("expected a list of KEY=VALUE strings") and msg.endswith(f"got {overrides!r}")


@pytest.mark.parametrize("seed", [1.5, "3", True, -1, [1]])
def test_the_top_level_seed_is_a_non_negative_integer(seed):
    msg = refused({"seed": seed}, "seed")
    assert msg.startswith("expected a non-negative integer") and msg.endswith(f"got {seed!r}")


def test_a_seed_given_once_is_the_spec_seed():
    assert check_spec({"seed": 7}, source=SRC).seed == 7
    assert check_spec({"samples": {"n": 2, "seed": 9}}, source=SRC).seed == 9
    assert check_spec({}, source=SRC).seed == 0


@pytest.mark.parametrize("bases", [[{"a": 1}], {"paper/x": 5}, {"paper/x": ["a"]}, {1: {"sim": {}}}])
def test_bases_map_a_config_reference_to_a_config_mapping(bases):
    msg = refused({"bases": bases}, "bases")
    assert msg.startswith("expected a mapping of config reference to config mapping")


def test_the_text_bound_counts_the_specs_own_text_not_the_configs_kept_in_bases():
    with pytest.raises(ConfigError) as err:
        check_spec({"description": "x" * (MAX_SPEC_CHARS + 1)}, source=SRC)
    assert err.value.source == SRC and f"more than {MAX_SPEC_CHARS} characters" in err.value.message
    # sweep.yaml keeps the base configs it read under bases; they are bounded by the file's size on resume,
    # not by the spec's own text bound (a stored sweep of a large base must resume)
    kept = {"paper/big": {"description": "y" * (MAX_SPEC_CHARS + 1)}}
    assert check_spec({"bases": kept}, source=SRC).bases == kept


def test_an_error_read_from_a_file_names_that_file(tmp_path):
    path = tmp_path / "bad.yaml"
    path.write_text("seed: 1.5\n")
    with pytest.raises(ConfigError) as err:
        load_spec(path)
    assert err.value.source == str(path) and err.value.key == "seed"


def test_an_override_below_a_number_names_the_spec_its_base_and_the_key():
    from fuzzy_mujoco.study.expand import Plan

    spec = check_spec({"base": "paper/ex1_controller1", "overrides": ["sim.duration.x=1"]}, source=SRC)
    with pytest.raises(ConfigError) as err:
        Plan(spec)
    e = err.value
    assert e.source == f"{SRC}: base paper/ex1_controller1" and e.key == "sim.duration.x"
    assert e.message.startswith("cannot set a key below") and "\n" not in str(e)


def test_a_swept_runs_relative_files_are_found_beside_the_spec_whatever_the_working_folder(tmp_path, monkeypatch):
    """A relative ``reference.file`` in the base is looked up in the spec's folder, for the base and for
    every swept run (not in the folder the command was started from)."""
    from fuzzy_mujoco.study.expand import Plan

    folder = tmp_path / "study"
    folder.mkdir()
    rows = "\n".join(f"{t / 10:.1f},{0.1 * t / 10:.4f},{-0.2 * t / 10:.4f}" for t in range(21))
    (folder / "ref.csv").write_text("t,yd1,yd2\n" + rows + "\n")
    (folder / "base.yaml").write_text(
        "plant: {type: arm}\ncontroller: {type: pd}\nsim: {duration: 1.0}\n"
        "reference: {type: file, file: ref.csv}\n"
    )
    (folder / "sweep.yaml").write_text("base: base.yaml\ngrid:\n  controller.kp: [50.0, 80.0]\n")
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    monkeypatch.chdir(elsewhere)
    plan = Plan(load_spec(folder / "sweep.yaml"))
    for run in range(2):
        cfg = plan.config(run)
        assert cfg["controller"]["kp"] == [[50.0, 80.0][run]] * 2  # a scalar applies to both joints
        assert str(folder / "ref.csv") in str(cfg["reference"]["file"])


@pytest.mark.parametrize(
    "base, where",
    [
        ("paper/ex1_controller1", "base paper/ex1_controller1"),  # a named base: the error names it
        ({"plant": {"type": "arm"}, "controller": {"type": "pd"}}, "base"),  # an inline mapping: just "base"
        (None, "base"),  # no base (the defaults): "base", never "base None"
    ],
)
def test_a_bad_base_is_named_by_its_reference_or_as_the_inline_base(base, where):
    from fuzzy_mujoco.study.expand import Plan

    raw = {"overrides": ["sim.timestep=-1.0"], **({"base": base} if base is not None else {})}
    with pytest.raises(ConfigError) as err:
        Plan(check_spec(raw, source=SRC))
    assert err.value.source == f"{SRC}: {where}" and err.value.key == "sim.timestep"
