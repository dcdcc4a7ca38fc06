"""The benchmark: margins by bisection, the cache that lets a new controller cost only its own runs, the CLI."""

import csv
import math

import pytest
import yaml

from fuzzy_mujoco.study import benchmark_suite as B
from fuzzy_mujoco.study.conditions import load_library


@pytest.fixture(scope="module")
def lib():
    return load_library()


def _bisect(lib, axis, holds):
    """Drive a Margin with an oracle ``holds(value) -> k of 5``; returns it and the values tried."""
    m = B.Margin("x", axis)
    tried = []
    while (v := B.next_value(m, lib)) is not None:
        tried.append(v)
        B.record(m, v, holds(v), 5, lib.passing)
    return m, tried


@pytest.mark.parametrize("threshold", [3.7e-4, 1.3e-3, 0.042])
def test_a_geometric_margin_is_bracketed_to_within_five_percent(lib, threshold):
    axis = {"name": "sensor_noise", "lo": 1e-5, "hi": 1.0}
    m, tried = _bisect(lib, axis, lambda v: 5 if v <= threshold else 3)
    assert m.good <= threshold < m.bad and m.bad / m.good <= 1.05
    assert tried[:2] == [1e-5, 1.0] and len(tried) <= 2 + math.ceil(math.log2(math.log(1e5) / math.log(1.05)))


def test_timing_margins_stop_at_one_physics_step_and_bits_at_one_bit(lib):
    m, tried = _bisect(lib, {"name": "actuator_delay", "lo": 2e-4, "hi": 0.1}, lambda v: 5 if v < 9.1e-4 else 0)
    assert m.good == pytest.approx(8e-4) and m.bad == pytest.approx(1e-3)
    assert all(abs(v / lib.fine_step - round(v / lib.fine_step)) < 1e-9 for v in tried)  # on the 0.2 ms grid
    bits = {"name": "encoder_bits", "lo": 4, "hi": 24, "integer": True, "fewer_is_harder": True}
    m, tried = _bisect(lib, bits, lambda v: 4 if v >= 11 else 1)  # 4 of 5 is enough
    assert (m.good, m.bad) == (11.0, 10.0) and tried[:2] == [24.0, 4.0]


def test_bounds_are_reported_as_bounds(lib):
    axis = {"name": "payload_mass", "lo": 0.01, "hi": 50.0}
    m, tried = _bisect(lib, axis, lambda v: 0)
    assert tried == [0.01] and m.to_row()["bound"] == "fails at easiest" and m.to_row()["margin"] is None
    m, tried = _bisect(lib, axis, lambda v: 5)
    assert tried == [0.01, 50.0] and m.to_row()["bound"] == "holds at hardest" and m.to_row()["margin"] == 50.0


def _tiny_library(tmp_path):
    raw = yaml.safe_load(load_library().text)
    raw["task"]["duration"] = 1.0
    raw["seeds"].update(n=2, **{"pass": 1})
    raw["controllers"] = [{"name": "pd", "label": "PD", "controller": {"type": "pd"}}]
    raw["conditions"] = [{"name": "nominal", "label": "nominal", "facts": {}}]
    raw["axes"] = [{"name": "payload_mass", "label": "payload", "unit": "kg", "lo": 0.01, "hi": 0.0104}]
    path = tmp_path / "lib.yaml"
    path.write_text(yaml.safe_dump(raw, sort_keys=False))
    return path


def test_a_new_controller_costs_only_its_own_runs(tmp_path):
    path, cache = _tiny_library(tmp_path), tmp_path / "cache"
    first = B.benchmark(out=tmp_path / "a", library=path, cache=cache, workers=1, figures=False)
    assert [r["cached"] for r in first.results] == [False]
    per_controller = first.runs
    # suite: 2 seeds; margins: one seed decides a value when 1 of 2 must track
    assert per_controller == 2 + first.results[0]["margins"][0]["evaluations"]
    second = B.benchmark(["smc"], out=tmp_path / "b", library=path, cache=cache, workers=1, figures=False)
    assert [(r["entry"]["name"], r["cached"]) for r in second.results] == [("pd", True), ("smc", False)]
    assert second.runs == per_controller  # only smc ran
    rows = list(csv.DictReader((tmp_path / "b" / "results.csv").open()))
    assert {r["controller"] for r in rows} == {"pd", "smc"}
    assert [r["e_tail"] for r in rows if r["controller"] == "pd"] == [
        r["e_tail"] for r in csv.DictReader((tmp_path / "a" / "results.csv").open())
    ]
    assert (tmp_path / "b" / "report.md").read_text().count("| smc |") == 2  # the suite and the margins tables
    # an override changes the key: the controller runs again
    third = B.benchmark(
        ["smc"],
        sets=["smc:controller.eta=2.0"],
        out=tmp_path / "c",
        library=path,
        cache=cache,
        workers=1,
        figures=False,
    )
    assert [r["cached"] for r in third.results] == [True, False]
    assert third.results[1]["suite"][0]["e_tail"] != second.results[1]["suite"][0]["e_tail"]


def test_seeds_differ_and_the_report_counts_k_of_n(tmp_path):
    path = _tiny_library(tmp_path)
    rep = B.benchmark(out=tmp_path / "a", library=path, cache=None, workers=1, figures=False)
    suite = rep.results[0]["suite"]
    assert len(suite) == 2 and suite[0]["e_tail"] != suite[1]["e_tail"]  # seeds are not one run repeated
    k = sum(s["tracks"] for s in suite)
    assert f"{k}/2" in (tmp_path / "a" / "report.md").read_text()


def test_cli_bad_input_is_one_line_and_exit_2(tmp_path, capsys):
    from fuzzy_mujoco.cli.main import main

    assert main(["benchmark", "--controller", "no_such", "--out", str(tmp_path / "x")]) == 2
    assert (
        main(
            [
                "benchmark",
                "--set",
                "pd:sensor.quantization=1",
                "--library",
                str(_tiny_library(tmp_path)),
                "--out",
                str(tmp_path / "y"),
                "--no-cache",
            ]
        )
        == 2
    )
    err = capsys.readouterr().err
    assert "no_such" in err and "Traceback" not in err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()


@pytest.mark.parametrize(
    "k,done,verdict", [(4, 4, True), (2, 4, False), (3, 4, None), (3, 5, False), (4, 5, True), (0, 2, False)]
)
def test_a_value_is_decided_as_all_seeds_would_decide_it(k, done, verdict):
    assert B.decided(k, done, 5, 4) is verdict


def test_a_docstring_edit_keeps_the_cache_a_code_edit_does_not(lib, monkeypatch):
    import inspect

    entry = {"name": "pd", "controller": {"type": "pd"}, "sets": []}
    key = B.entry_key(lib, entry)
    real = inspect.getsource

    def edited(obj, code=False):
        text = real(obj)
        return (
            text.replace('"""', '"""Edited. ', 1) if not code else text.replace("return", "return  ", 1) + "\nX = 1\n"
        )

    monkeypatch.setattr(inspect, "getsource", lambda obj: edited(obj))
    assert B.entry_key(lib, entry) == key
    monkeypatch.setattr(inspect, "getsource", lambda obj: edited(obj, code=True))
    assert B.entry_key(lib, entry) != key
