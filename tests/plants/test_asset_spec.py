"""``asset_spec``: the MJCF parsed once per process and copied compiles to the very model of a fresh parse."""

from __future__ import annotations

import mujoco
import pytest

from fuzzy_mujoco.errors import AssetError
from fuzzy_mujoco.io.resources import asset_path
from fuzzy_mujoco.plants import academic, arm, plant
from fuzzy_mujoco.plants.arm import ArmParams, build_arm_model
from fuzzy_mujoco.plants.plant import model_arrays


@pytest.mark.parametrize("name", [arm.ASSET_NAME, academic.ASSET_NAME])
def test_a_copy_compiles_to_the_model_of_a_fresh_parse(name):
    path = asset_path(name)
    fresh = model_arrays(mujoco.MjSpec.from_file(str(path)).compile())
    first = plant.asset_spec(path)
    first.option.timestep = 0.123  # a write into one copy reaches neither the kept parse nor the next copy
    again = model_arrays(plant.asset_spec(path).compile())
    assert len(fresh) > 100
    assert again == fresh


def test_the_arm_built_from_the_kept_parse_is_the_arm_of_a_fresh_parse(monkeypatch):
    p = ArmParams(me=2.3, lce=0.55, Ie=0.3)
    kept = model_arrays(build_arm_model(p, -1, 2e-4, "RK4"))
    monkeypatch.setattr(plant, "asset_spec", lambda path: mujoco.MjSpec.from_file(str(path)))
    monkeypatch.setattr(arm, "asset_spec", plant.asset_spec)
    assert model_arrays(build_arm_model(p, -1, 2e-4, "RK4")) == kept


def test_an_edited_file_is_parsed_again_and_a_bad_one_is_a_one_line_asset_error(tmp_path):
    src = asset_path(arm.ASSET_NAME).read_text()
    f = tmp_path / "arm.xml"
    f.write_text(src)
    assert plant.asset_spec(f).body("link2") is not None
    f.write_text(src.replace('name="link2"', 'name="linkB"') + "\n")  # another size: parsed again
    assert plant.asset_spec(f).body("link2") is None
    assert plant.asset_spec(f).body("linkB") is not None
    f.write_text("<mujoco><worldbody><body></mujoco>")
    with pytest.raises(AssetError) as err:
        plant.asset_spec(f)
    assert str(f) in str(err.value) and "cannot parse" in str(err.value) and "\n" not in str(err.value)


def test_a_file_whose_copy_would_differ_is_parsed_every_time(tmp_path):
    """MjSpec.copy drops an actuator whose joint does not exist: such a parse is never kept."""
    xml = asset_path(arm.ASSET_NAME).read_text().replace('joint="elbow"/>', 'joint="no_such_joint"/>')
    f = tmp_path / "arm.xml"
    f.write_text(xml)
    assert mujoco.MjSpec.from_file(str(f)).copy().actuator("elbow_motor") is None  # MuJoCo's quirk
    assert plant.asset_spec(f).actuator("elbow_motor") is not None
    assert not any(tag[0] == str(f) for tag in plant._SPECS)
