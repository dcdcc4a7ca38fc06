"""The disturbance stage: closed forms, the paper's square wave, seeded white noise, sums."""

import math

import numpy as np
import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.sim import rng
from fuzzy_mujoco.sim.disturbances import disturbance_sum, make_disturbance
from fuzzy_mujoco.sim.references import Disturbance

DT = 1e-3


def _series(params, n, interpreted=False, nch=2):
    fn = disturbance_sum.py_func if interpreted else disturbance_sum
    out = np.empty((n, nch))
    for k in range(n):
        fn(params, k * DT, out[k])
    return out


def test_square_and_sinusoid_equal_the_existing_disturbance_bit_for_bit():
    for kind in ("square", "sinusoid"):
        cfg = {"type": kind, "amplitude": [1.0, 0.5], "period": [2 * math.pi, 3.0], "phase": [0.0, 0.25]}
        old = Disturbance(kind, *(np.array(cfg[k]) for k in ("amplitude", "period", "phase")))
        got = _series(make_disturbance(cfg, 2), 20000)
        want = np.array([old(k * DT) for k in range(20000)])
        assert np.array_equal(got, want)


def test_impulse_and_step_closed_forms():
    p = make_disturbance([{"type": "impulse", "amplitude": [2.0, -1.0], "time": 0.010, "width": 0.005},
                          {"type": "step", "amplitude": 0.5, "time": 0.030}], 2)
    d = _series(p, 50)
    t = np.arange(50) * DT
    pulse = (t >= 0.010) & (t < 0.015)
    want = np.outer(pulse, [2.0, -1.0]) + np.outer(t >= 0.030, [0.5, 0.5])
    assert np.array_equal(d, want)
    assert np.isclose(d[:30, 0].sum() * DT, 2.0 * 0.005)  # impulse = A · width


def test_white_is_seeded_and_the_paths_agree():
    cfg = {"type": "white", "std": [0.1, 0.2], "seed": 9}
    a = _series(make_disturbance(cfg, 2), 4000)
    assert np.array_equal(a, _series(make_disturbance(cfg, 2), 4000))
    assert np.array_equal(a, _series(make_disturbance(cfg, 2), 4000, interpreted=True))
    assert not np.any(a == _series(make_disturbance(cfg, 2, seed=10), 4000))
    assert a[123, 1] == 0.2 * rng.normal(9, rng.STREAM_DISTURBANCE + 1, 123)
    assert np.allclose(a.std(axis=0), [0.1, 0.2], rtol=0.1)


def test_list_is_summed_and_none_is_dropped():
    sq = {"type": "square", "amplitude": 1.0}
    st = {"type": "step", "amplitude": 0.25, "time": 0.0}
    total = _series(make_disturbance([sq, {"type": "none"}, st], 2), 100)
    assert np.array_equal(total, _series(make_disturbance(sq, 2), 100) + 0.25)
    assert make_disturbance({"type": "none"}, 2) is None


@pytest.mark.parametrize("cfg,key", [
    ({"type": "gust"}, "disturbance.type"),
    ({"type": "square", "period": 0}, "disturbance.period"),
    ({"type": "white", "std": -1.0}, "disturbance.std"),
    ([{"type": "impulse", "width": 0}], r"disturbance\[0\].width"),
    ([{"type": "white", "seed": "x"}], r"disturbance\[0\].seed"),
])
def test_bad_terms_name_the_key(cfg, key):
    with pytest.raises(ConfigError, match=key):
        make_disturbance(cfg, 2)


def _white_sum(terms: list[dict], n: int = 4000) -> np.ndarray:
    p = make_disturbance(terms, 2, seed=11)
    f, out, d = interpreted(disturbance_sum), np.empty(2), np.empty((n, 2))
    for k in range(n):
        f(p, k * 1e-3, out)
        d[k] = out
    return d


@pytest.mark.parametrize("stds,want", [((1.0, 1.0), math.sqrt(2.0)), ((1.0, 2.0), math.sqrt(5.0))])
def test_white_terms_are_independent_streams_their_variances_add(stds, want) -> None:
    d = _white_sum([{"type": "white", "std": s} for s in stds])
    # independent: var = Σ std² (√2 ≈ 1.41, √5 ≈ 2.24); one shared stream would give Σ std (2, 3)
    np.testing.assert_allclose(d.std(axis=0), want, rtol=0.05)  # 4000 draws: std error ≈ 1.1%
    assert abs(np.corrcoef(d[:, 0], d[:, 1])[0, 1]) < 0.06  # and the two channels are independent too
