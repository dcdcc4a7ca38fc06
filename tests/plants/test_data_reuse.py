"""A sweep worker's recycled MjData (plants.data_pool.new_data / recycle_data) is a fresh MjData, field for field."""

from __future__ import annotations

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.plants import data_pool as P
from fuzzy_mujoco.plants.arm import ArmParams, build_arm_model


def _fields(d: mujoco.MjData) -> dict[str, bytes]:
    out = {}
    for name in dir(d):
        if name.startswith("_") or name == "model":
            continue
        try:
            value = getattr(d, name)
        except Exception:  # noqa: BLE001  # a field this build does not expose
            continue
        if isinstance(value, (np.ndarray, int, float)):
            out[name] = np.asarray(value).tobytes()
    return out


def _step(m: mujoco.MjModel, d: mujoco.MjData, n: int) -> None:
    d.qpos[:] = [0.3, -0.2]
    mujoco.mj_forward(m, d)
    for i in range(n):
        d.ctrl[:] = [np.sin(1e-2 * i), 0.5]
        d.qfrc_applied[:] = [0.1, -0.05 * i]
        mujoco.mj_step(m, d)


@pytest.fixture(autouse=True)
def _no_spares():
    P._SPARE.clear()
    yield
    P._SPARE.clear()


def test_a_recycled_data_is_reset_for_the_new_model_and_steps_as_a_fresh_one():
    a, b = build_arm_model(ArmParams(me=2.0)), build_arm_model(ArmParams(me=1.7))
    used = mujoco.MjData(a)
    _step(a, used, 50)  # a run on another model leaves its state, warnings and arena behind
    P.recycle_data(used)
    got = P.new_data(b)
    assert got is used
    fresh = mujoco.MjData(b)
    assert _fields(got) == _fields(fresh)
    _step(b, got, 300)
    _step(b, fresh, 300)
    assert _fields(got) == _fields(fresh)
    assert P.new_data(b) is not used  # handed out once


def test_a_data_of_other_sizes_is_never_handed_out():
    arm = build_arm_model()
    kept = mujoco.MjData(build_arm_model())
    P.recycle_data(kept)  # an arm's: the sizes of any arm model
    spec = mujoco.MjSpec.from_string("<mujoco><worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>")
    small = spec.compile()
    assert P.data_layout(small) != P.data_layout(arm)
    got = P.new_data(small)
    assert got is not kept and got.qpos.shape == (small.nq,)
    assert P.new_data(arm) is kept


def test_at_most_spare_data_are_kept_and_none_twice():
    m = build_arm_model()
    ds = [mujoco.MjData(m) for _ in range(P.SPARE_DATA + 2)]
    for d in ds:
        P.recycle_data(d)
        P.recycle_data(d)
    assert [d for _, d in P._SPARE] == ds[-P.SPARE_DATA :]
    P.recycle_data("not data")
    assert len(P._SPARE) == P.SPARE_DATA


def test_a_sweep_runner_recycles_evicted_plants_and_its_rows_match_fresh_runs(tmp_path):
    from fuzzy_mujoco.study.driver import load_spec
    from fuzzy_mujoco.study.expand import Plan
    from fuzzy_mujoco.study.worker import PLANTS_KEPT, Context, Runner

    spec = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.05"],
            "samples": {"n": PLANTS_KEPT + 3, "seed": 3, "plant.params.me": {"uniform": [1.5, 2.5]}}}  # fmt: skip
    plan = Plan(load_spec(spec))
    runner = Runner(Context(plan, str(tmp_path)))
    made = []
    real = P.new_data

    def spy(model):
        d = real(model)
        made.append(d)
        return d

    import fuzzy_mujoco.plants.arm as arm

    arm.new_data, rows = spy, []
    try:
        rows = [runner.run(i) for i in range(len(plan))]
    finally:
        arm.new_data = real
    assert len({id(d) for d in made}) < len(made)  # later runs ran on evicted plants' MjData
    P._SPARE.clear()
    assert all(row["status"] == "completed" for row in rows)
    for i, row in enumerate(rows):
        fresh = Runner(Context(plan, str(tmp_path))).run(i)  # a new worker: a new MjData
        assert {k: v for k, v in row.items() if k != "wall_time_s"} == {
            k: v for k, v in fresh.items() if k != "wall_time_s"
        }


def test_the_layout_is_every_integer_size_of_the_model():
    m = build_arm_model()
    names = [n for n in dir(m) if (n.startswith("n") or n == "signature") and type(getattr(m, n, None)) is int]
    assert {"nq", "nv", "nbody", "njnt", "nbuffer", "signature"} <= set(names)
    assert P.size_names(m) == tuple(names)
    assert P.data_layout(m) == tuple(getattr(m, n) for n in names)


def test_a_data_handed_out_is_recycled_under_its_models_layout():
    a = build_arm_model(ArmParams(me=2.0))
    spec = mujoco.MjSpec.from_string("<mujoco><worldbody><body><joint/><geom size='.1'/></body></worldbody></mujoco>")
    small = spec.compile()
    made, plain = P.new_data(a), mujoco.MjData(small)  # one through the pool, one not
    P.recycle_data(made)
    P.recycle_data(plain)
    assert [(layout, d) for layout, d in P._SPARE] == [(P.data_layout(a), made), (P.data_layout(small), plain)]
    assert P.new_data(small) is plain and P.new_data(build_arm_model(ArmParams(me=1.1))) is made
