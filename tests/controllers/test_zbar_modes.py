"""Controller 2's z̄ modes (eq. 62): an unknown mode called directly (a plugin reusing ``default_zbar``)
gets the one-line error of a config key, naming ``controller.zbar`` and the modes it may be."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.controllers.indirect import ZBAR_MODES, default_zbar
from fuzzy_mujoco.errors import ConfigError


class Info:
    p, degrees, state_names = 2, (2, 2), ("q1", "qd1", "q2", "qd2")


@pytest.mark.parametrize("mode", ["X", "paper ", "full"])
def test_an_unknown_zbar_mode_names_the_key_and_the_modes(mode):
    with pytest.raises(ConfigError) as err:
        default_zbar(Info, mode)
    e = err.value
    assert e.key == "controller.zbar" and str(e) == f"controller.zbar: {e.message}"
    assert e.message.startswith("expected one of ") and e.message.endswith(f"got {mode!r}")
    assert all(m in e.message for m in ZBAR_MODES) and set(ZBAR_MODES) == {"paper", "x", "x_E"}
