"""``asset_spec``: the MJCF parsed once per process and copied compiles to the very model of a fresh parse."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.errors import AssetError
from fuzzy_mujoco.io.resources import asset_path
from fuzzy_mujoco.plants import academic, arm, plant
from fuzzy_mujoco.plants.arm import ArmParams, build_arm_model


def model_arrays(m: mujoco.MjModel) -> dict[str, bytes]:
    """Every array of a compiled model (and of its options and statistics), as bytes."""
    out = {}
    for owner, prefix in ((m, ""), (m.opt, "opt."), (m.stat, "stat.")):
        for name in dir(owner):
            if name.startswith("_"):
                continue
            try:
                v = getattr(owner, name)
            except Exception:  # noqa: BLE001, S112 - a property that does not apply to this model  # nosec B112
                continue
            if isinstance(v, (np.ndarray, int, float)) and not isinstance(v, bool):
                out[prefix + name] = np.asarray(v).tobytes()
    return out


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
