"""The named signal views: every block of the chain's signal vector, ẏ_d and ÿ_d included, by name."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.controllers import SIGNALS, PlantInfo
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.filtered_error import track, tracker_params


@pytest.mark.parametrize("compiled", [False, True])
def test_track_fills_every_named_block(compiled):
    info = PlantInfo(2, (2, 2), ("q1", "qd1", "q2", "qd2"))
    lam = np.array([2.0, 3.0])
    x = np.array([0.5, -1.0, 0.25, 2.0])
    yd = np.array([[1.0, 2.0], [3.0, 4.0], [5.0, 6.0]])  # y_d, ẏ_d, ÿ_d per output
    sig = np.full(info.n_signals, np.nan)
    (track if compiled else interpreted(track))(tracker_params(lam, info.degrees, 4), x, yd, sig)
    v = info.views(sig)
    assert tuple(v) == SIGNALS and info.n_signals == 4 + 8 * 2
    e, e_dot = yd[0] - x[[0, 2]], yd[1] - x[[1, 3]]
    np.testing.assert_array_equal(v["x"], x)
    np.testing.assert_array_equal(v["e"], e)
    np.testing.assert_array_equal(v["e_dot"], e_dot)
    np.testing.assert_allclose(v["S"], e_dot + lam * e, rtol=1e-15)  # eq. 7, r = 2
    np.testing.assert_allclose(v["v"], yd[2] + lam * e_dot, rtol=1e-15)  # eq. 27, r = 2
    np.testing.assert_array_equal(v["yd"], yd[0])
    np.testing.assert_array_equal(v["yd_dot"], yd[1])
    np.testing.assert_array_equal(v["yd_ddot"], yd[2])
    assert np.isnan(v["u"]).all()  # the controller's own slots (eq. 61), untouched
    assert sig[info.at.yd_ddot + 1] == 6.0 and info.at.e == info.signal_index("e", 0) == 4


def test_relative_degree_one_has_no_second_derivative():
    info = PlantInfo(1, (1,), ("y",))
    sig = np.full(info.n_signals, np.nan)
    interpreted(track)(tracker_params(np.array([1.0]), (1,), 1), np.array([0.0]), np.array([[1.0], [2.0]]), sig)
    assert info.views(sig)["yd_dot"][0] == 2.0 and info.views(sig)["yd_ddot"][0] == 0.0
