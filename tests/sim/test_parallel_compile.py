"""The stage signatures a chain's compile hands to a second process (fuzzy_mujoco.sim.kernel_load) are the
very ones numba's typing of the loop gives the stage calls; and the child process compiles what it is sent."""

from __future__ import annotations

import pickle
import subprocess
import sys

from numba import njit, types

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim import kernel_load
from fuzzy_mujoco.sim.assemble import assemble
from fuzzy_mujoco.sim.experiment import Experiment


def _args():
    exp = Experiment.from_config(load_config(None, ["sim.duration=0.01"]))
    asm = assemble(exp, compiled=True, chunk=8, fallback=True, notice=None)
    return (asm.chain, asm.params, asm.state, asm.scratch, asm.buffers, 0, 0)


def test_stage_signatures_are_the_loops_own():
    args = _args()
    f = C.run_chain.py_func
    loop = njit(error_model="numpy")(f)  # an uncached copy, so numba types (and compiles) it here
    sig = tuple(loop.typeof_pyval(a) for a in args)
    loop.compile(sig)
    ann = loop.overloads[sig].type_annotation
    seen = {}
    for expr, call_sig in ann.calltypes.items():
        if getattr(expr, "op", None) != "call":
            continue
        fty = ann.typemap.get(expr.func.name)
        if isinstance(fty, types.Dispatcher):
            seen.setdefault(id(fty.dispatcher), set()).add(tuple(call_sig.args))
    predicted = kernel_load.stage_signatures(args)
    assert len(predicted) == len(C.Chain._fields)
    for disp, argtypes in predicted:
        assert seen[id(disp)] == {argtypes}, disp.py_func.__qualname__


def test_child_compiles_the_stages_it_is_sent():
    args = _args()
    disp, sig = next((d, s) for d, s in kernel_load.stage_signatures(args) if d is args[0].actuator)
    where = kernel_load._importable(disp)
    assert where == ("fuzzy_mujoco.sim.chain", "clip_actuator")
    payload = pickle.dumps((list(sys.path), [(*where, sig)]))
    res = subprocess.run([sys.executable, "-m", "fuzzy_mujoco.sim.kernel_load"], input=payload, capture_output=True)
    assert res.returncode == 0, res.stderr.decode()
    assert kernel_load.cached_entry(disp, sig) is not None  # in numba's disk cache, where the loop finds it
    bad = pickle.dumps((list(sys.path), [("fuzzy_mujoco.sim.chain", "no_such_stage", sig)]))
    res = subprocess.run([sys.executable, "-m", "fuzzy_mujoco.sim.kernel_load"], input=bad, capture_output=True)
    assert res.returncode != 0  # a child that fails says so (the parent then leaves that stage to the loop)


def test_only_importable_dispatchers_go_to_the_child():
    @njit
    def local_stage(x):
        return x

    assert kernel_load._importable(local_stage) is None
    assert kernel_load._importable(C.clip_actuator) == ("fuzzy_mujoco.sim.chain", "clip_actuator")


def test_a_second_process_only_while_this_one_has_other_stages_to_compile():
    args = _args()
    calls = kernel_load.stage_signatures(args)
    torque = args[0].torque
    first = calls  # nothing cached: the torque and 8 other stages
    further = [c for c in calls if c[0] is torque or c[0] is args[0].advance]  # the shared stages cached
    assert kernel_load.child_worth_it(first, torque)
    assert not kernel_load.child_worth_it(further, torque)  # the child's start costs more than advance
    assert not kernel_load.child_worth_it([c for c in calls if c[0] is not torque], torque)  # torque cached
    k = kernel_load.MIN_OTHER_STAGES
    others = [c for c in calls if c[0] is not torque]
    mine = [c for c in calls if c[0] is torque]
    assert kernel_load.child_worth_it(mine + others[:k], torque)
    assert not kernel_load.child_worth_it(mine + others[: k - 1], torque)
