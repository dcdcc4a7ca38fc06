"""The chain's sensor stage: the controller sees the sensed state, the record keeps the true one and e_sensed.

With ``sensor.quantization`` set, the chain calls the sensor stage on the true state x each controller
update, writes the sensed state x_s, and builds the controller's signals from x_s; the record keeps the
true e, ė, S and adds the sensed error ``e_sensed`` (p columns after the controller's diagnostics). With
the PD law (u = K_p e + K_d ė) and encoders of resolution r (no noise, measured velocity), each step's u is
therefore K_p (y_d − r·round(y/r)) + K_d ė, with ė the true one: a closed form of the recorded series.
"""

from __future__ import annotations

import numpy as np
import pytest

import fuzzy_mujoco as fm

RES = np.array([0.01, 0.02])  # rad per count, coarse enough that round(y/r)·r differs from y at every step
KP, KD = [50.0, 30.0], [5.0, 3.0]


def _pd_run(engine: str, **extra):
    sets = {
        "controller.type": "pd",
        "controller.kp": KP,
        "controller.kd": KD,
        "sim.duration": 0.03,
        "sim.engine": engine,
        **extra,
    }
    return fm.run(None, sets)


def _quantised(y):
    return RES * np.floor(y / RES + 0.5)  # eq. of the schema's sensor.quantization: q_s = r·round(q/r)


@pytest.mark.parametrize("engine", ["interpreted", "compiled"])
def test_the_controller_sees_the_quantised_angle_and_the_record_the_true_one(engine):
    r = _pd_run(engine, **{"sensor.quantization": RES.tolist()})
    s = r.series
    e_sensed = s["yd"] - _quantised(s["y"])
    assert np.array_equal(s["e_sensed"], e_sensed)
    assert np.array_equal(s["e"], s["yd"] - s["y"])  # the true error, not the sensed one
    assert np.max(np.abs(s["e_sensed"] - s["e"])) > 1e-3  # the encoders do change what the law sees
    np.testing.assert_allclose(s["u"], np.asarray(KP) * e_sensed + np.asarray(KD) * s["e_dot"], rtol=0, atol=1e-12)


def test_without_a_sensor_the_law_reads_the_true_state_and_no_sensed_error_is_kept():
    s = _pd_run("interpreted").series
    assert "e_sensed" not in s
    np.testing.assert_allclose(s["u"], np.asarray(KP) * s["e"] + np.asarray(KD) * s["e_dot"], rtol=0, atol=1e-12)


def test_sensed_state_is_taken_once_per_controller_update_and_held_between():
    # a controller period of 3 steps: u is computed from the state sensed at steps 0, 3, 6, ... and held
    r = _pd_run("interpreted", **{"sensor.quantization": RES.tolist(), "controller.period": 0.003})
    s = r.series
    k = np.arange(len(s["t"]))
    upd = k - k % 3  # the step of the last update
    expected = np.asarray(KP) * (s["yd"] - _quantised(s["y"]))[upd] + np.asarray(KD) * s["e_dot"][upd]
    np.testing.assert_allclose(s["u"], expected, rtol=0, atol=1e-12)
