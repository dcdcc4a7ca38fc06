"""The counter-based generator: pure function of (seed, stream, step), same on both paths."""

import math

import numpy as np

from fuzzy_mujoco.sim import rng


def _draws(fn, seed, stream, n, start=0):
    return np.array([fn(seed, stream, k) for k in range(start, start + n)])


def test_same_seed_is_bit_identical_and_chunking_free():
    a = _draws(rng.normal, 7, 3, 1000)
    b = np.concatenate([_draws(rng.normal, 7, 3, 400), _draws(rng.normal, 7, 3, 600, start=400)])
    assert np.array_equal(a.view(np.uint64), b.view(np.uint64))


def test_other_seed_or_stream_differs():
    a = _draws(rng.normal, 7, 3, 200)
    assert not np.any(a == _draws(rng.normal, 8, 3, 200))
    assert not np.any(a == _draws(rng.normal, 7, 4, 200))


def test_interpreted_equals_compiled():
    seeds = [0, 1, 2**31 - 1, 2**32 + 5, 2**62 + 12345]
    for seed in seeds:
        for stream in (0, rng.STREAM_SENSOR + 3, rng.STREAM_DISTURBANCE + 65):
            for step in (0, 1, 999, 2**33 + 7):
                assert rng.normal.py_func(seed, stream, step) == rng.normal(seed, stream, step)
                assert rng.uniform.py_func(seed, stream, step) == rng.uniform(seed, stream, step)


def test_uniform_open_interval_and_moments():
    n = 100_000
    u = _draws(rng.uniform, 11, 0, n)
    assert u.min() > 0.0 and u.max() < 1.0
    # mean 1/2 and variance 1/12: bounds at about 5 standard errors
    assert abs(u.mean() - 0.5) < 5 * math.sqrt(1 / 12 / n)
    assert abs(u.var() - 1 / 12) < 5 * math.sqrt(1 / 180 / n)


def test_normal_moments_and_lag_one_correlation():
    n = 100_000
    z = _draws(rng.normal, 12, 1, n)
    assert abs(z.mean()) < 5 / math.sqrt(n)
    assert abs(z.var() - 1.0) < 5 * math.sqrt(2 / n)
    assert abs(np.mean(z[1:] * z[:-1])) < 5 / math.sqrt(n)
    assert abs(np.mean(z**4) - 3.0) < 0.1  # Gaussian kurtosis, not uniform's 1.8


def test_derive_seed_distinct_per_run():
    seeds = {rng.derive_seed(5, i) for i in range(1000)}
    assert len(seeds) == 1000 and all(0 <= s < 2**63 for s in seeds)
    assert rng.derive_seed(5, 3) == rng.derive_seed(5, 3) != rng.derive_seed(6, 3)
