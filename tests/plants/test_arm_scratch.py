"""``build_arm_model`` compiles this thread's scratch spec (``build_arm_spec(scratch=True)``): every model it
gives is, array by array, the model of the spec of the caller's own (the old path: a fresh copy written once)."""

from __future__ import annotations

import threading

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.io.resources import asset_path
from fuzzy_mujoco.plants import arm, arm_scratch
from fuzzy_mujoco.plants.arm import _INTEGRATORS, ArmParams, build_arm_model, build_arm_spec
from fuzzy_mujoco.plants.plant import model_arrays


def _own(p: ArmParams, direction: int, dt: float, integrator: str) -> dict[str, bytes]:
    spec = build_arm_spec(p, direction)  # a copy of the caller's own, written once
    spec.option.timestep = dt
    spec.option.integrator = _INTEGRATORS[integrator]
    return model_arrays(spec.compile())


def _draws(n: int, seed: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        p = ArmParams(*(float(v) for v in rng.uniform(0.2, 3.0, 7)), delta_e_deg=float(rng.uniform(-90, 90)))
        yield p, int(rng.choice([1, -1])), float(rng.choice([1e-3, 2e-4, 5e-3])), str(rng.choice(list(_INTEGRATORS)))


def test_every_model_of_the_scratch_spec_is_the_model_of_a_fresh_copy():
    draws = list(_draws(12, 7))
    for p, direction, dt, integrator in draws + draws[::-1]:  # every field changes, and changes back
        got = model_arrays(build_arm_model(p, direction, dt, integrator))
        assert got == _own(p, direction, dt, integrator), (p, direction, dt, integrator)
    # the scratch spec is kept, not copied per call
    assert build_arm_spec(ArmParams(), scratch=True) is build_arm_spec(ArmParams(me=1.0), scratch=True)
    assert build_arm_spec(ArmParams()) is not build_arm_spec(ArmParams())


def test_each_thread_has_its_own_scratch_spec():
    specs, models, errors = {}, {}, []

    def work(k: int) -> None:
        try:
            specs[k] = build_arm_spec(ArmParams(), scratch=True)
            for j, (p, d, dt, integ) in enumerate(_draws(6, 100 + k)):
                models[k, j] = (model_arrays(build_arm_model(p, d, dt, integ)), (p, d, dt, integ))
        except Exception as exc:  # noqa: BLE001 - reported below
            errors.append(exc)

    threads = [threading.Thread(target=work, args=(k,)) for k in range(3)]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    assert not errors
    assert len({id(s) for s in specs.values()}) == 3
    assert specs[0] is not build_arm_spec(ArmParams(), scratch=True)
    for got, args in models.values():
        assert got == _own(*args)


def test_an_edited_asset_is_copied_again_and_a_missing_one_falls_back(monkeypatch, tmp_path):
    src = asset_path(arm.ASSET_NAME).read_text()
    f = tmp_path / "arm.xml"
    f.write_text(src)
    monkeypatch.setattr(arm_scratch._SCRATCH, "path", str(f), raising=False)
    monkeypatch.setattr(arm_scratch._SCRATCH, "kept", None, raising=False)
    monkeypatch.setattr(arm_scratch._SCRATCH, "finder", arm.asset_path, raising=False)
    assert build_arm_model().nsite == 1
    f.write_text(
        src.replace('<site name="end_point" pos="1 0 0"/>', '<site name="end_point" pos="1 0 0"/><site name="s2"/>')
    )
    assert build_arm_model().nsite == 2  # another size: a copy of the new file
    monkeypatch.setattr(arm_scratch._SCRATCH, "path", str(tmp_path / "gone.xml"))
    m = build_arm_model()  # the file is gone: the ordinary path, and the asset's path found again
    assert m.nsite == 1 and arm_scratch._SCRATCH.path is None
    assert build_arm_model().nsite == 1 and arm_scratch._SCRATCH.path == str(asset_path(arm.ASSET_NAME))


def test_a_patched_asset_path_is_followed(monkeypatch, tmp_path):
    build_arm_model()  # this thread's scratch spec of the packaged asset
    f = tmp_path / "arm.xml"
    f.write_text(asset_path(arm.ASSET_NAME).read_text().replace('pos="1 0 0"/>', 'pos="1 0 0"/><site name="s2"/>'))
    monkeypatch.setattr(arm, "asset_path", lambda name: f)
    assert build_arm_model().nsite == 2
    monkeypatch.undo()
    assert build_arm_model().nsite == 1


def test_a_scratch_spec_that_fails_to_compile_leaves_the_next_model_right():
    p = ArmParams(me=1.3)
    spec = build_arm_spec(p, -1, scratch=True)
    spec.option.timestep = -1.0  # what a caller's failed use could leave: build_arm_model writes it again
    assert model_arrays(build_arm_model(p, -1, 1e-3, "Euler")) == _own(p, -1, 1e-3, "Euler")
    with pytest.raises(ConfigError):
        build_arm_model(p, 1, float("nan"), "Euler")
    assert model_arrays(build_arm_model(p, 1, 1e-3, "RK4")) == _own(p, 1, 1e-3, "RK4")
    assert isinstance(build_arm_model(), mujoco.MjModel)
