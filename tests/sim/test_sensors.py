"""The sensor stage: noise, quantisation and the filtered-difference velocity."""

import math

import numpy as np
import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim import rng
from fuzzy_mujoco.sim.sensors import make_sensor, sense

DEG = (2, 2)


def _run(cfg, xs, dt=1e-3, seed=None, interpreted=False):
    params = make_sensor(cfg, DEG, dt, seed)
    fn = sense.py_func if interpreted else sense
    out = np.empty((len(xs), 4))
    for x, row in zip(xs, out):
        fn(params, np.asarray(x, float), row)
    return out


def test_identity_is_no_stage():
    assert make_sensor({}, DEG, 1e-3) is None
    assert make_sensor({"noise": {"std": 0.0}, "velocity": "measured"}, DEG, 1e-3) is None


def test_noise_is_seeded_and_the_two_paths_agree():
    xs = np.zeros((300, 4))
    cfg = {"noise": {"std": [1e-3, 2e-3, 3e-3, 4e-3], "seed": 4}}
    a, b = _run(cfg, xs), _run(cfg, xs)
    assert np.array_equal(a, b)
    assert np.array_equal(a, _run(cfg, xs, interpreted=True))
    assert not np.any(a == _run(cfg, xs, seed=5))
    # entry j at step k is std_j * normal(seed, STREAM_SENSOR + j, k)
    assert a[17, 2] == 3e-3 * rng.normal(4, rng.STREAM_SENSOR + 2, 17)
    assert np.allclose(a.std(axis=0), [1e-3, 2e-3, 3e-3, 4e-3], rtol=0.25)


def test_quantisation_rounds_to_the_count():
    res = 2 * math.pi / 2**14
    xs = np.array([[0.3, 0.1, -0.7, 0.2], [res * 10.49, 0, res * -3.51, 0]])
    out = _run({"quantization": res}, xs)
    assert np.array_equal(out[:, [0, 2]], res * np.floor(xs[:, [0, 2]] / res + 0.5))
    assert np.array_equal(out[:, [1, 3]], xs[:, [1, 3]])  # measured velocity untouched
    assert out[1, 0] == 10 * res and out[1, 2] == -4 * res


def test_difference_velocity_is_a_filtered_difference():
    dt, fc = 1e-3, 20.0
    t = np.arange(2000) * dt
    xs = np.stack([0.5 * t, 0 * t, np.sin(t), 0 * t], axis=1)  # wrong velocity entries on purpose
    out = _run({"velocity": "difference", "velocity_cutoff": fc}, xs, dt)
    beta = 1 - math.exp(-2 * math.pi * fc * dt)
    assert out[0, 1] == 0.0  # primed with zero
    # ramp: the raw difference is 0.5, so the filter output is 0.5 (1 − (1 − β)^k)
    k = np.arange(1, 50)
    assert np.allclose(out[1:50, 1], 0.5 * (1 - (1 - beta) ** k), rtol=1e-9, atol=1e-12)
    assert abs(out[-1, 3] - math.cos(t[-1])) < 0.02  # tracks cos t after the filter's lag


def test_raw_difference_of_quantised_position():
    res, dt = 1e-3, 1e-3
    xs = np.array([[0.0, 0, 0, 0], [0.0026, 0, 0, 0], [0.0051, 0, 0, 0]])
    out = _run({"quantization": res, "velocity": "difference"}, xs, dt)
    assert np.allclose(out[:, 1], [0.0, 3.0, 2.0])  # counts 0, 3, 5 over 1 ms


@pytest.mark.parametrize("cfg,key", [
    ({"noise": {"std": [1, 2]}}, "sensor.noise.std"),
    ({"noise": {"std": -1}}, "sensor.noise.std"),
    ({"noise": {"std": 1, "seed": -2}}, "sensor.noise.seed"),
    ({"quantization": "x"}, "sensor.quantization"),
    ({"velocity": "guess"}, "sensor.velocity"),
    ({"velocity": "difference", "velocity_cutoff": 0}, "sensor.velocity_cutoff"),
])
def test_bad_config_names_the_key(cfg, key):
    with pytest.raises(ConfigError, match=key.replace(".", r"\.")):
        make_sensor(cfg, DEG, 1e-3)
