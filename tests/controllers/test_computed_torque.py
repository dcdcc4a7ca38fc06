"""computed_torque ``model: nominal``: the paper's arm in the law while the plant carries the payload."""

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.errors import ConfigError


def _u(*overrides):
    r = fm.run({"controller": {"type": "computed_torque"}}, overrides=["sim.duration=0.5", *overrides])
    return r.series["u"], r.metrics


def test_nominal_is_the_oracle_on_the_nominal_arm():
    assert np.array_equal(_u("controller.model=nominal")[0], _u()[0])


def test_the_nominal_law_does_not_see_the_payload_the_oracle_does():
    oracle, oracle_payload = _u()[0], _u("plant.payload.mass=1")[0]
    nominal, nominal_payload = (
        _u("controller.model=nominal")[0],
        _u("controller.model=nominal", "plant.payload.mass=1")[0],
    )
    # at t = 0 the state is x(0) in every run: only a law that models the payload commands another torque
    assert not np.allclose(oracle[0], oracle_payload[0])
    assert np.array_equal(nominal[0], nominal_payload[0])
    # the paper's arm with other masses in controller.nominal is another law
    heavier = _u("controller.model=nominal", "controller.nominal.me=3.0")[0]
    assert not np.allclose(heavier[0], nominal[0])


def test_bad_model_and_nominal_keys_are_named():
    with pytest.raises(ConfigError, match="controller.model"):
        _u("controller.model=exact")
    with pytest.raises(ConfigError, match="controller.nominal"):
        _u("controller.model=nominal", "controller.nominal.me=-1")
