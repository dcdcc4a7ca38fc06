"""How sim/chain.py builds the compiled loop of a set of stages, and its compiled floor of bare ``mj_step`` calls.

- :func:`compiled_loop` makes one loop per distinct set of stages (its own function and disk cache, named
  after a hash of the stages' cache keys) and gives back the same loop for the same set;
- it hands the stages to the decorator as ``draws_from``, so the loop's disk cache is keyed by the sources
  of the stages' packages too (tests/test_jit_cache.py checks that key end to end, compiled);
- the loop's name (so its cache files) follows from the stages' cache keys alone, not from the objects;
- a dispatcher made elsewhere (a plugin's own ``@njit``) is stabilised once, not once per run (it walks
  the stage's callees: ~1 ms a run in a sweep);
- :func:`mj_step_loop` is ``n`` calls of ``mj_step`` and nothing else: the same state as n calls from Python.

The loop builder is exercised without compiling: the decorator is replaced by a recorder where the point
is what it is given.
"""

from __future__ import annotations

import mujoco
import numpy as np

from fuzzy_mujoco.plants.arm import build_arm_model
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim.assemble import mj_step_address


def _chain(torque=C.clip_actuator) -> C.Chain:
    return C.Chain(
        C.no_events, C.ideal_sensor, C.ideal_sensor, torque, C.no_events,
        C.clip_actuator, C.no_events, C.no_events, C.mj_step_stage,
    )  # fmt: skip


def test_a_loop_per_set_of_stages_and_the_same_loop_for_the_same_set(monkeypatch):
    monkeypatch.setattr(C, "_LOOPS", {})
    a, b = C.compiled_loop(_chain()), C.compiled_loop(_chain(C.ideal_sensor))
    assert a is not b  # one stage differs: another loop
    assert C.compiled_loop(_chain()) is a  # an equal set (a new tuple): the loop already made
    names = {getattr(f, "py_func", f).__qualname__ for f in (a, b)}
    assert len(names) == 2 and all(n.startswith("run_chain_") for n in names)
    assert len(C._LOOPS) == 2


def test_the_loop_is_made_from_run_chain_with_the_stages_as_what_it_draws_from(monkeypatch):
    made = []

    def recorder(fn, draws_from=()):
        made.append((fn, draws_from))
        return fn

    monkeypatch.setattr(C, "_LOOPS", {})
    monkeypatch.setattr(C, "kernel", recorder)
    ch = _chain()
    loop = C.compiled_loop(ch)
    assert len(made) == 1
    fn, draws = made[0]
    assert loop is fn and tuple(draws) == tuple(ch)  # the cache is keyed by every stage's package
    assert fn.__code__ is C.run_chain.py_func.__code__ and fn.__doc__ == C.run_chain.py_func.__doc__
    C.compiled_loop(_chain())
    assert len(made) == 1  # made once per set of stages


class _Foreign:
    """Stands in for a dispatcher made outside this package (a plugin's own ``@njit``)."""

    def __init__(self, uuid: str):
        self._uuid = uuid


def test_a_foreign_dispatcher_is_stabilised_once_whatever_the_number_of_runs(monkeypatch):
    calls = []
    monkeypatch.setattr(C, "_LOOPS", {})
    monkeypatch.setattr(C, "Dispatcher", _Foreign)
    monkeypatch.setattr(C, "stabilise", calls.append)
    monkeypatch.setattr(C, "kernel", lambda fn, draws_from=(): fn)
    torque, advance = _Foreign("plugin.torque"), _Foreign("plugin.advance")
    ch = C.Chain(C.no_events, C.ideal_sensor, C.ideal_sensor, torque, advance,
                 C.clip_actuator, C.no_events, C.no_events, C.mj_step_stage)  # fmt: skip
    for _ in range(3):  # three runs with the same stages
        C.compiled_loop(ch)
    assert calls == [torque, advance]
    assert torque._fm_stabilised and advance._fm_stabilised


def test_mj_step_loop_is_n_mj_steps():
    m = build_arm_model()
    d1, d2 = mujoco.MjData(m), mujoco.MjData(m)
    for d in (d1, d2):
        d.qvel[:] = (0.3, -0.2)
        d.qfrc_applied[:] = (1.0, -0.5)
    n = 7
    C.mj_step_loop(mj_step_address(), m._address, d1._address, n)
    for _ in range(n):
        mujoco.mj_step(m, d2)
    assert d1.time == d2.time == n * m.opt.timestep
    assert np.array_equal(d1.qpos, d2.qpos) and np.array_equal(d1.qvel, d2.qvel)
    assert np.any(d1.qpos != 0.0)


def test_the_loop_s_name_follows_from_the_stages_cache_keys_alone(monkeypatch):
    # a new process has new dispatcher objects with the same cache keys (``_uuid``): the same loop name, so
    # the same cache files; the objects' identity must not enter the name
    monkeypatch.setattr(C, "Dispatcher", _Foreign)
    monkeypatch.setattr(C, "stabilise", lambda d: d)
    monkeypatch.setattr(C, "kernel", lambda fn, draws_from=(): fn)

    def name(uuid: str) -> str:
        monkeypatch.setattr(C, "_LOOPS", {})  # as in a fresh process
        torque = _Foreign(uuid)
        ch = C.Chain(C.no_events, C.ideal_sensor, C.ideal_sensor, torque, _Foreign("plugin.advance"),
                     C.clip_actuator, C.no_events, C.no_events, C.mj_step_stage)  # fmt: skip
        return C.compiled_loop(ch).__qualname__

    assert name("plugin.torque:abc") == name("plugin.torque:abc")
    assert name("plugin.torque:abc") != name("plugin.torque:abd")
