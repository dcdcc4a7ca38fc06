"""The machine code a run steps with is the overload numba's own typing picks, also when
fuzzy_mujoco.sim.kernel_load.entry_point answers from its memo (a sweep asks once per run)."""

from __future__ import annotations

from collections import namedtuple

import numpy as np
from numba import njit

from fuzzy_mujoco.sim import kernel_load

Pair = namedtuple("Pair", "a b")


@njit
def total(p, k):
    return p.a.sum() + p.b.sum() + k


def _pairs():
    ro = np.arange(3.0)
    ro.setflags(write=False)
    f_order = np.asfortranarray(np.ones((2, 2)))[:, :1]  # neither C nor F contiguous: layout 'A'
    return {
        "plain": (Pair(np.arange(3.0), np.zeros(2)), 1),
        "readonly": (Pair(ro, np.zeros(2)), 1),
        "int32": (Pair(np.arange(3, dtype=np.int32), np.zeros(2)), 1),
        "strided": (Pair(np.arange(6.0)[::2], np.zeros(2)), 1),
        "2d A": (Pair(f_order, np.zeros(2)), 1),
        "float k": (Pair(np.arange(3.0), np.zeros(2)), 1.0),
    }


def test_entry_point_is_numbas_choice_memo_or_not():
    cases = _pairs()
    for args in cases.values():
        total(*args)  # one overload per kind of argument
    assert len(total.overloads) == len(cases)
    for _ in range(2):  # the first round fills the memo, the second answers from it
        for name, args in cases.items():
            sig = tuple(total.typeof_pyval(a) for a in args)
            assert kernel_load.entry_point(total, args) is total.overloads[sig].entry_point, name


def test_an_argument_numba_types_by_value_skips_the_memo():
    args = (Pair(np.arange(3.0), np.zeros(2)), np.float32(1.0))  # a numpy scalar: not fingerprinted
    total(*args)
    sig = tuple(total.typeof_pyval(a) for a in args)
    assert kernel_load.entry_point(total, args) is total.overloads[sig].entry_point


def test_the_entry_point_of_a_stage_without_wrappers_is_its_python_twins():
    from fuzzy_mujoco.sim.chain import clip_actuator

    u, ua = np.array([2.0, -3.0]), np.zeros(2)
    ap = namedtuple("AP", "limit use_limit")(np.array([1.0, 1.0]), True)
    clip_actuator(ap, u, ua)  # a call from Python (the env's reference stage does this)
    entry = kernel_load.entry_point(clip_actuator, (ap, u, ua))
    assert entry is not clip_actuator and entry is not clip_actuator.python_twin  # the machine code itself
    out = np.zeros(2)
    entry(ap, u, out)  # the stage's own overload has no wrapper: calling it would crash the process
    np.testing.assert_array_equal(out, [1.0, -1.0])


def test_known_entry_answers_only_what_entry_point_found_for_these_types():
    @njit
    def asked(p, k):  # a dispatcher of its own: no other test asked entry_point about it
        return p.a.sum() - p.b.sum() + k

    cases = _pairs()
    for args in cases.values():
        asked(*args)
    plain = (Pair(np.arange(4.0), np.ones(2)), 7)
    assert kernel_load.known_entry(asked, plain) is None  # never asked: numba's dispatch decides
    entry = kernel_load.entry_point(asked, plain)
    assert entry is asked.overloads[tuple(asked.typeof_pyval(a) for a in plain)].entry_point
    assert kernel_load.known_entry(asked, cases["plain"]) is entry  # the same types, other values
    assert kernel_load.known_entry(asked, cases["readonly"]) is None  # other flags: another overload
    assert kernel_load.known_entry(total, plain) is not entry  # another dispatcher's answer is its own
    assert kernel_load.known_entry(asked, (Pair(np.arange(3.0), np.zeros(2)), np.float32(1.0))) is None


def test_a_later_run_in_the_process_steps_its_entry_point_from_the_first_call():
    import fuzzy_mujoco as fm
    from fuzzy_mujoco.sim import engine
    from fuzzy_mujoco.sim.experiment import Experiment

    cfg = fm.load_config("paper/ex1_controller1", ["sim.duration=0.02", "output.timeseries=off"])
    first = engine.run(cfg)
    exp = Experiment.from_config(cfg)
    lp = engine._setup(exp, False, False, None, None, None)
    assert lp.loop is not lp.disp  # the machine code itself, no dispatch of the first call
    sig = tuple(lp.disp.typeof_pyval(a) for a in lp.args + (0, 1))
    assert lp.loop is lp.disp.overloads[sig].entry_point  # the overload numba's own typing picks
    again = engine.run(cfg, experiment=Experiment.from_config(cfg))
    assert again.metrics["rms_error"] == first.metrics["rms_error"]
    assert again.extra["timing"]["first_call_s"] == 0.0  # no dispatch to time: the loop was known
