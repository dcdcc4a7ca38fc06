"""The benchmark's condition library: physical facts, equal for every controller, and the velocity estimator."""

import math

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import resolve_config
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim.sensors import count_energy, make_sensor, sense
from fuzzy_mujoco.study import conditions as C

RES = 2 * math.pi / 2**14


@pytest.fixture(scope="module")
def lib():
    return C.load_library()


def _one_count(cutoff, period, n=4000):
    """The estimator's velocity after q steps by one count at sample 1, from the real sensor stage."""
    sp = make_sensor({"quantization": RES, "velocity": "difference", "velocity_cutoff": cutoff}, (2, 2), period)
    out = np.empty(4)
    v = []
    for k in range(n):
        x = np.array([0.0 if k == 0 else RES, 0.0, 0.0, 0.0])
        sense(sp, x, out)
        v.append(out[1])
    return np.array(v)


@pytest.mark.parametrize("period", [2e-4, 1e-3])
def test_one_count_response_is_the_closed_form(period):
    v = _one_count(20.0, period)
    beta = 1 - math.exp(-2 * math.pi * 20.0 * period)
    k = np.arange(1, len(v))
    assert v[0] == 0.0
    np.testing.assert_allclose(v[1:], RES * beta / period * (1 - beta) ** (k - 1), rtol=1e-12, atol=1e-300)
    assert np.sum(v) * period == pytest.approx(RES, rel=1e-9)  # the area of one count: res, at any step
    assert np.sum(v**2) * period == pytest.approx(count_energy(RES, 20.0, period), rel=1e-9)


def test_the_noise_of_one_count_does_not_scale_with_the_controller_step():
    """Filtered (20 Hz, continuous-time): the energy of one count moves < 3.3 % from 0.2 to 1 ms; raw: 5×."""
    fine, coarse = (np.sum(_one_count(20.0, T) ** 2) * T for T in (2e-4, 1e-3))
    assert abs(fine / coarse - 1) < 0.033
    assert fine == pytest.approx(RES**2 * math.pi * 20.0, rel=0.01)  # → res² ω_c / 2 as T → 0
    raw_fine, raw_coarse = (np.sum(_one_count(None, T, 50) ** 2) * T for T in (2e-4, 1e-3))
    assert raw_fine / raw_coarse == pytest.approx(5.0, rel=1e-9)


def test_the_encoder_cell_carries_the_same_estimator_for_every_controller(lib):
    cell = lib.condition("encoder14")["facts"]
    sensors = set()
    for entry in lib.controllers:
        cfg = resolve_config(C.run_config(lib, entry, cell, 0), source=entry["name"])
        s = cfg["sensor"]
        sensors.add((s["velocity"], s["velocity_cutoff"], tuple(s["quantization"])))
        periods = cfg["controller"].get("period") or cfg["sim"]["timestep"]
        assert periods in (2e-4, 1e-3)  # the controllers differ in step, not in the estimator
    assert sensors == {("difference", lib.cutoff_hz, (RES, RES))}


def test_facts_are_physical_and_the_same_whatever_the_step(lib):
    c1, c3 = lib.controllers[0], lib.controllers[2]  # 1 ms and 0.2 ms controllers
    for entry in (c1, c3):
        cfg = resolve_config(C.run_config(lib, entry, {"actuator_delay": 2.15e-3}, 0), source="x")
        assert cfg["sim"]["timestep"] == lib.fine_step
        assert cfg["actuator"]["delay"] == pytest.approx(2.2e-3)  # on the 0.2 ms grid
        own = C.own_step(lib, entry, "arm")
        assert (cfg["controller"]["period"] or cfg["sim"]["timestep"]) == pytest.approx(own)
    cfg = resolve_config(C.run_config(lib, c3, {"control_period": 1e-3}, 0), source="x")
    assert cfg["controller"]["period"] == pytest.approx(1e-3) and cfg["sim"]["timestep"] == lib.fine_step
    cfg = resolve_config(C.run_config(lib, c1, {"mass_mismatch": 20.0}, 0), source="x")
    assert cfg["plant"]["params"]["me"] == pytest.approx(2.4) and cfg["plant"]["params"]["l1"] == 1.0
    with pytest.raises(ConfigError, match="controller"):
        C.run_config(lib, c1, {}, 0, sets=["sensor.quantization=0.1"])  # an override cannot change a condition


def test_seeds_draw_the_initial_state_and_the_phase_within_the_stated_range(lib):
    draws = [C.seed_draws(lib, s) for s in range(lib.n_seeds)]
    spread = lib.raw["seeds"]["x0_spread"]
    assert len({d["phase"] for d in draws}) == lib.n_seeds and len({d["sim_seed"] for d in draws}) == lib.n_seeds
    assert all(abs(q) <= spread for d in draws for q in d["dq0"]) and all(0 <= d["phase"] < 1 for d in draws)
    a = C.run_config(lib, lib.controllers[0], {}, 3)
    b = C.run_config(lib, lib.controllers[6], {"payload_mass": 1.0}, 3)  # common random numbers
    assert a["plant"]["x0"] == b["plant"]["x0"] and a["disturbance"]["phase"] == b["disturbance"]["phase"]
    assert a["plant"]["x0"][0] == pytest.approx(0.25 + draws[3]["dq0"][0])
    assert a["sim"]["seed"] == b["sim"]["seed"] == draws[3]["sim_seed"]


def test_the_docs_table_is_the_library(lib):
    from pathlib import Path

    text = (Path(__file__).parents[2] / "docs" / "benchmark.md").read_text(encoding="utf-8")
    from fuzzy_mujoco.study.benchmark_report import conditions_table

    assert conditions_table(lib) in text


def test_a_bad_library_names_the_file_and_key(tmp_path):
    bad = tmp_path / "lib.yaml"
    text = (C.load_library().text).replace("facts: {sensor_noise: 1.0e-3}", "facts: {sensor_nois: 1.0e-3}")
    bad.write_text(text)
    with pytest.raises(ConfigError, match=r"lib.yaml.*conditions\[1\]\.facts\.sensor_nois"):
        C.load_library(bad)
