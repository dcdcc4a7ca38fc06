"""``study/spec.py``'s rules by their exact texts and by their defaults: which key an error names, which
seed rule refuses a value, the source a mapping's error names, and a :class:`Spec` built in Python.

Each error is checked whole (source, key and message), so a rule that names the wrong key, drops the file
or changes the list it offers fails here.
"""

from __future__ import annotations

import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.study.expand import Plan
from fuzzy_mujoco.study.spec import (
    DEFAULT_RANK_BY,
    MAX_LIST,
    MAX_SPEC_CHARS,
    SPEC_KEYS,
    Axis,
    Spec,
    check_spec,
    set_spec_key,
    text_size,
)

SRC = "sweeps/mine.yaml"


def refused(raw, key: str, source: str | None = SRC) -> ConfigError:
    with pytest.raises(ConfigError) as err:
        check_spec(raw) if source is None else check_spec(raw, source=source)
    e = err.value
    assert e.key == key, f"the error names {e.key!r}, not {key!r}: {e}"
    assert "\n" not in str(e)
    return e


@pytest.mark.parametrize("seed", [True, -1, 1.5, "2"])
def test_samples_seed_is_refused_by_its_own_rule_naming_samples_seed(seed):
    # a bad samples.seed is refused where it is written, not later by the top-level seed's rule
    e = refused({"samples": {"n": 2, "seed": seed}}, "samples.seed")
    assert e.source == SRC and e.message == f"expected a non-negative integer, got {seed!r}"


def test_samples_seed_zero_and_a_positive_seed_are_accepted():
    assert check_spec({"samples": {"n": 2, "seed": 0}}, source=SRC).seed == 0
    assert check_spec({"samples": {"n": 2, "seed": 12}}, source=SRC).seed == 12


@pytest.mark.parametrize("samples", [5, [1, 2], "n=3"])
def test_samples_must_be_a_mapping(samples):
    e = refused({"samples": samples}, "samples")
    assert e.source == SRC
    assert e.message == f"expected a mapping with n, seed and distributions, got {samples!r}"
    assert str(e) == f"{SRC}: samples: {e.message}"


def test_a_whole_config_sampled_is_refused_with_the_exact_text():
    e = refused({"samples": {"n": 2, "base": {"choice": ["paper/ex1_controller1"]}}}, "samples.base")
    assert e.source == SRC and e.message == "whole configs can be swept in grid, not sampled"


def test_an_unknown_top_level_key_lists_every_spec_key():
    e = refused({"gird": {}}, "gird")
    assert e.source == SRC and e.message == "unknown key; expected one of " + ", ".join(SPEC_KEYS)
    assert e.message.endswith("base, bases, overrides, grid, samples, seed, per_run_folders, rank_by, description")


def test_a_bad_key_in_a_zip_block_is_named_by_its_place_in_the_block():
    e = refused({"grid": {"zip": {"sim.duration": [1.0], "bad key": [2.0]}}}, "grid.zip.bad key")
    assert e.source == SRC and e.message == "expected a dotted key like plant.x0[0], got 'bad key'"
    e = refused({"grid": {"zip": [{"sim.duration": [1.0]}, {"x..y": [2.0]}]}}, "grid.zip[1].x..y")
    assert e.source == SRC


def test_a_spec_given_as_a_mapping_without_a_source_is_named_spec():
    e = refused({"seed": -1}, "seed", source=None)
    assert e.source == "<spec>" and str(e) == "<spec>: seed: expected a non-negative integer, got -1"


def test_a_spec_built_in_python_has_the_checked_specs_defaults():
    """A :class:`Spec` made directly (the API's dataclass) defaults to what ``check_spec`` gives a spec
    that leaves the same keys out: seed 0, no per-run folders, no stored bases; it round-trips through
    ``to_mapping`` and draws what the checked spec draws."""
    axes = [Axis(["controller.k0"], [[0.1, 0.2]])]
    built = Spec(
        SRC, "paper/ex1_controller1", [], axes, n=3, distributions={"plant.params.me": ("uniform", [1.0, 3.0])}
    )
    checked = check_spec(
        {"base": "paper/ex1_controller1", "grid": {"controller.k0": [0.1, 0.2]},
         "samples": {"n": 3, "plant.params.me": {"uniform": [1.0, 3.0]}}},
        source=SRC,
    )  # fmt: skip
    assert (built.seed, built.per_run_folders, built.bases) == (0, False, {})
    assert Spec(SRC, None, [], axes).n == 1 == check_spec({"grid": {"controller.k0": [0.1, 0.2]}}).n
    assert (built.seed, built.per_run_folders, built.bases) == (checked.seed, checked.per_run_folders, checked.bases)
    again = check_spec(built.to_mapping(), source=SRC)  # what sweep.yaml holds checks again
    assert again.seed == 0 and again.per_run_folders is False and again.n_runs == 6
    plan, ref = Plan(built), Plan(checked)  # the plan reads built.bases (a packaged base is stored there)
    assert [plan.values(r) for r in range(6)] == [ref.values(r) for r in range(6)]
    assert plan.raw_config(4) == ref.raw_config(4)
    assert set(built.bases) == {"paper/ex1_controller1"}  # filled by the plan, for sweep.yaml


def test_set_spec_key_makes_the_grid_when_the_spec_has_none():
    raw: dict = {}
    assert set_spec_key(raw, "grid.controller.k0=[0.1, 0.2]")
    assert raw == {"grid": {"controller.k0": [0.1, 0.2]}}
    raw = {"grid": None}
    assert set_spec_key(raw, "samples.n=4") and set_spec_key(raw, "grid.sim.duration=[1.0]")
    assert raw == {"grid": {"sim.duration": [1.0]}, "samples": {"n": 4}}
    assert not set_spec_key(raw, "sim.duration=2") and not set_spec_key(raw, "grid")


@pytest.mark.parametrize("n", [0, True, 1.5, "3", 1_000_001])
def test_samples_n_is_an_integer_from_one_to_max_runs(n):
    e = refused({"samples": {"n": n}}, "samples.n")
    assert e.source == SRC and e.message == f"expected an integer from 1 to 1000000, got {n!r}"


def test_a_top_level_seed_and_a_different_samples_seed_are_refused_naming_both():
    e = refused({"seed": 1, "samples": {"n": 2, "seed": 2}}, "seed")
    assert e.source == SRC and e.message == "seed 1 and samples.seed 2 differ; give one"
    assert check_spec({"seed": 3, "samples": {"n": 2, "seed": 3}}, source=SRC).seed == 3  # the same twice: fine


@pytest.mark.parametrize(
    "raw, key, message",
    [
        ({"grid": {5: [1.0]}}, "grid.5", "expected a dotted key like sim.timestep, got 5"),
        ({"grid": {"": [1.0]}}, "grid.", "expected a dotted key like sim.timestep, got ''"),
        ({"grid": {"sim.duration": []}}, "grid.sim.duration", "expected a non-empty list of values, got []"),
        ({"grid": {"sim.duration": 2.0}}, "grid.sim.duration", "expected a non-empty list of values, got 2.0"),
        (
            {"grid": {"zip": {"sim.duration": [1.0], "controller.k0": [0.1, 0.2]}}},
            "grid.zip",
            "zipped lists must have the same length, got sim.duration: 1, controller.k0: 2",
        ),
        ({"rank_by": 5}, "rank_by", "expected a metric column like rms_error_tail.1, got 5"),
        ({"overrides": ["sim.duration"]}, "overrides", "expected KEY=VALUE (e.g. sim.duration=5), got 'sim.duration'"),
        ({"samples": {"n": 2, "plant.params.me": {"normal": [0.0, -1.0]}}}, "samples.plant.params.me",
         "normal: expected [mu, sd] with sd >= 0, got [0.0, -1.0]"),
        ({"samples": {"n": 2, "plant.params.me": {"uniform": [2.0, 1.0]}}}, "samples.plant.params.me",
         "uniform: expected [lo, hi] with lo <= hi, got [2.0, 1.0]"),
    ],
)  # fmt: skip
def test_each_rule_names_the_file_the_key_and_what_was_expected(raw, key, message):
    e = refused(raw, key)
    assert e.source == SRC and e.message == message


def test_a_list_longer_than_max_list_is_refused_with_its_length():
    e = refused({"grid": {"controller.k0": [0.1] * (MAX_LIST + 1)}}, "grid.controller.k0")
    assert e.source == SRC and e.message == f"expected at most {MAX_LIST} values, got {MAX_LIST + 1}"
    assert check_spec({"grid": {"controller.k0": [0.1] * MAX_LIST}}, source=SRC).n_runs == MAX_LIST


def test_a_spec_that_is_not_a_mapping_names_its_file():
    with pytest.raises(ConfigError) as err:
        check_spec([1, 2], source=SRC)
    assert (err.value.source, err.value.key) == (SRC, None)
    assert str(err.value) == f"{SRC}: expected a mapping at the top level, got list"


def test_degenerate_ranges_are_accepted_and_draw_their_one_value():
    spec = check_spec(
        {"samples": {"n": 3, "controller.k0": {"uniform": [0.3, 0.3]}, "controller.k1": {"loguniform": [0.2, 0.2]},
                     "controller.lambda": {"normal": [2.0, 0.0]}}},
        source=SRC,
    )  # fmt: skip
    plan = Plan(spec)
    for r in range(3):
        v = plan.values(r)
        assert v["controller.k0"] == 0.3 and v["controller.lambda"] == 2.0
        assert v["controller.k1"] == pytest.approx(0.2, rel=1e-12)


def test_the_description_and_rank_by_are_kept_or_defaulted():
    spec = check_spec({"description": "gain study", "rank_by": "rms_error.0"}, source=SRC)
    assert (spec.description, spec.rank_by) == ("gain study", "rms_error.0")
    spec = check_spec({}, source=SRC)
    assert (spec.description, spec.rank_by) == ("", DEFAULT_RANK_BY) == ("", "rms_error_tail.1")


def test_the_text_bound_refuses_one_character_past_it():
    text = "x" * (MAX_SPEC_CHARS - len("description"))  # the key's characters count too
    assert check_spec({"description": text}, source=SRC).description == text
    e = refused({"description": text + "x"}, None)
    assert e.source == SRC and e.message.startswith(f"the spec holds more than {MAX_SPEC_CHARS} characters")


def test_text_size_counts_past_the_limit_then_stops():
    assert text_size(["a" * 10, "b" * 10], limit=10) == 20  # at the limit: one more node is counted
    assert text_size(["a" * 10, "b" * 10, "c" * 10], limit=10) == 20  # past it: stops
    assert text_size({"key": [1, 2.5, None]}) == 3 + 3 * 8  # a non-string scalar counts 8


def test_a_spec_file_over_its_byte_bound_is_refused_unread_naming_the_file(tmp_path):
    from fuzzy_mujoco.study.spec import read_spec

    path = tmp_path / "big.yaml"
    path.write_text("description: " + "x" * 200 + "\n")
    with pytest.raises(ConfigError) as err:
        read_spec(path, max_bytes=100)
    e = err.value
    assert (e.source, e.key) == (str(path), None)
    assert str(e) == f"{path}: file is larger than 100 bytes; a sweep spec is small"
    assert read_spec(path, max_bytes=path.stat().st_size)["description"] == "x" * 200  # at the bound: read


@pytest.mark.parametrize(
    "args",
    [[1.0, 2.0, 3.0], [1.0], [], [True, 2.0], [0.0, float("inf")], [float("-inf"), 1.0], [float("nan"), 1.0],
     ["a", 1.0], {0: 1.0, 1: 2.0}, "1, 2", None],
)  # fmt: skip
def test_a_range_is_two_finite_numbers(args):
    e = refused({"samples": {"n": 2, "controller.k0": {"uniform": args}}}, "samples.controller.k0")
    assert e.source == SRC and e.message == f"uniform: expected [lo, hi] with lo <= hi, got {args!r}"


@pytest.mark.parametrize("value", ["yes", 1, 0, None, [True]])
def test_per_run_folders_is_true_or_false(value):
    e = refused({"per_run_folders": value}, "per_run_folders")
    assert e.source == SRC and e.message == f"expected true or false, got {value!r}"


def test_grid_must_be_a_mapping():
    e = refused({"grid": [1, 2]}, "grid")
    assert e.source == SRC and e.message == "expected a mapping of dotted key to a list, got [1, 2]"


def test_a_key_swept_twice_is_named():
    e = refused({"grid": {"controller.k0": [0.1]}, "samples": {"n": 2, "controller.k0": {"uniform": [0.1, 0.2]}}},
                "controller.k0")  # fmt: skip
    assert e.source == SRC and e.message == "swept twice (a key is in at most one grid list or distribution)"


def test_samples_without_n_draw_once_per_grid_point():
    spec = check_spec({"grid": {"controller.k1": [0.1, 0.2]}, "samples": {"seed": 4, "controller.k0": {"uniform": [0.1, 0.2]}}},
                      source=SRC)  # fmt: skip
    assert (spec.n, spec.n_runs, spec.seed) == (1, 2, 4)


def test_a_one_key_zip_block_is_stored_as_a_zip_block():
    """sweep.yaml holds the spec as written: a zip block of one key stays a zip block, a plain key stays plain."""
    raw = {"grid": {"zip": [{"controller.k0": [0.1, 0.2]}], "controller.k1": [0.3, 0.4]}}
    spec = check_spec(raw, source=SRC)
    stored = spec.to_mapping()["grid"]
    assert stored == raw["grid"]
    again = check_spec({"grid": stored}, source=SRC)
    assert [(a.keys, a.values, a.zipped) for a in again.axes] == [(a.keys, a.values, a.zipped) for a in spec.axes]
    assert [a.zipped for a in spec.axes] == [True, False]


def test_a_sweep_of_more_than_max_runs_is_refused_with_its_count():
    grid = {"controller.k0": [0.1] * 1001}
    e = refused({"grid": grid, "samples": {"n": 1000}}, "grid")
    assert (
        e.source == SRC and e.message == "1001 grid points × 1000 samples = 1001000 runs; at most 1000000 are allowed"
    )
    assert check_spec({"grid": {"controller.k0": [0.1] * 1000}, "samples": {"n": 1000}}, source=SRC).n_runs == 1_000_000


def test_a_bad_sampled_key_is_named_by_its_place_under_samples():
    e = refused({"samples": {"n": 2, "bad key": {"uniform": [0.1, 0.2]}}}, "samples.bad key")
    assert e.source == SRC and e.message == "expected a dotted key like plant.x0[0], got 'bad key'"
