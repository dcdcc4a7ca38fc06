"""The academic plant's asset is checked when it is compiled: MuJoCo must only carry the state, with
unit masses and no passive or bias force (so qacc = qfrc_applied, eq. 79). A tampered asset that breaks
any one of these is refused with one line naming the file and what was expected."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.errors import AssetError
from fuzzy_mujoco.io.resources import asset_path
from fuzzy_mujoco.plants import academic
from fuzzy_mujoco.plants.academic import ASSET_NAME, build_academic_model


@pytest.mark.parametrize(
    "old, new, what",
    [
        ('gravity="0 0 0"', 'gravity="-9.81 0 0"', "bias"),  # gravity along the slide axes: qfrc_bias ≠ 0
        ('stiffness="0"', 'stiffness="5" springref="1"', "passive"),  # a spring away from its rest: qfrc_passive ≠ 0
        ('mass="1" diaginertia', 'mass="2" diaginertia', "unit masses"),  # M ≠ I
        ('<joint name="y2"/>', '<joint name="y3"/>', "slide joints y1, y2"),
    ],
)
def test_a_tampered_asset_is_refused_naming_the_file(tmp_path, monkeypatch, old, new, what):
    text = asset_path(ASSET_NAME).read_text()
    assert old in text
    bad = tmp_path / ASSET_NAME
    bad.write_text(text.replace(old, new, 1))
    monkeypatch.setattr(academic, "asset_path", lambda name: bad)
    with pytest.raises(AssetError) as err:
        build_academic_model(0.00125, "Euler")
    msg = str(err.value)
    assert msg.startswith(f"{bad}: expected ") and what in msg and "\n" not in msg


def test_the_packaged_asset_passes_the_checks():
    model = build_academic_model(0.00125, "Euler")
    assert model.nv == 2 and model.nu == 0 and model.opt.timestep == 0.00125
