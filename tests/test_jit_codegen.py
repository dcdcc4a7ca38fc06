"""Link-only libraries and cold wrappers (fuzzy_mujoco/jit_codegen.py): helpers and stages are optimised
but never emitted as machine code, the loop's CPython wrapper is compiled ``optnone``, the results are
the same, a stage still runs from Python and interpreted, and a link-only entry survives the disk cache."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import textwrap
from pathlib import Path

import numpy as np

from fuzzy_mujoco import jit, jit_codegen
from fuzzy_mujoco.jit import helper, interpreted, kernel, stage


@helper
def _twice(x):
    return 2.0 * x


@stage
def _torque(x, out):
    for i in range(out.shape[0]):
        out[i] = _twice(x) + i


def _loop(f, x, out):
    f(x, out)
    return out.sum()


def test_stage_and_helper_are_linked_not_emitted_and_the_loop_wrapper_is_optnone():
    loop = kernel(_loop, draws_from=(_torque,))
    out = np.zeros(3)
    assert loop(_torque, 1.5, out) == 3 * 3.0 + 3  # (2*1.5 + i) for i = 0, 1, 2
    for d in (_torque, _twice):
        (cres,) = d.overloads.values()
        assert isinstance(cres.library, jit_codegen.LinkOnlyLibrary), d
        assert not cres.library._fm_emitted, d  # only linked into the loop: no machine code of its own
    (lres,) = loop.overloads.values()
    assert isinstance(lres.library, jit_codegen.ColdWrapperLibrary)
    assert not isinstance(lres.library, jit_codegen.LinkOnlyLibrary)
    ir = lres.library.get_llvm_str()
    groups = dict(re.findall(r"^attributes (#\d+) = \{([^}]*)\}", ir, re.M))
    defs = re.findall(r"^define [^@]*@\"?([^\"(]+)\"?\(.*\) [^{]*?(#\d+)", ir, re.M)
    attrs = {name: groups.get(g, "") for name, g in defs}
    wrapper = [a for n, a in attrs.items() if n.startswith("_ZN7cpython")]
    body = [a for n, a in attrs.items() if "_loop" in n and not n.startswith("_ZN7cpython")]
    assert wrapper and all("optnone" in a and "noinline" in a for a in wrapper), attrs
    assert body and all("optnone" not in a for a in body), attrs  # the loop itself optimised as before
    assert not any(n.startswith("cfunc.") for n in attrs)  # no C wrapper for the loop


def test_a_stage_without_wrappers_runs_from_python_and_interpreted():
    out_c, out_i = np.zeros(2), np.zeros(2)
    _torque(0.25, out_c)  # a call from Python: the wrapped twin
    interpreted(_torque)(0.25, out_i)
    assert isinstance(_torque, jit.HelperDispatcher)
    np.testing.assert_array_equal(out_c, [0.5, 1.5])
    np.testing.assert_array_equal(out_i, out_c)
    assert not isinstance(next(iter(_torque.python_twin.overloads.values())).library, jit_codegen.LinkOnlyLibrary)


def test_a_link_only_library_emits_when_asked_for_a_function_it_defines():
    (cres,) = _twice.overloads.values() or [None]
    if cres is None:
        _twice.compile((jit.types.float64,))
        (cres,) = _twice.overloads.values()
    lib = cres.library
    assert lib.get_pointer_to_function("no_such_symbol") == 0 and not lib._fm_emitted
    assert lib.get_pointer_to_function(cres.fndesc.llvm_func_name) != 0
    assert lib._fm_emitted


MOD = """
import json, sys
from fuzzy_mujoco.jit import helper, kernel, stage
from fuzzy_mujoco.jit_codegen import LinkOnlyLibrary
from fuzzy_mujoco.sim.kernel_load import cached_entry
from numba import types


@helper
def twice(x):
    return 2.0 * x


@stage
def torque(x):
    return twice(x) + 1.0


def loop_a(f, x):
    return f(x)


def loop_b(f, x):
    return f(x) + f(x)


if __name__ == "__main__":
    out = {}
    if sys.argv[1] == "first":
        out["a"] = kernel(loop_a, draws_from=(torque,))(torque, 3.0)
    else:  # a new loop links the stage loaded from the disk cache
        out["hit"] = cached_entry(torque, (types.float64,)) is not None
        lib = next(iter(torque.overloads.values())).library
        out["link_only"] = isinstance(lib, LinkOnlyLibrary) and not lib._fm_emitted
        b = kernel(loop_b, draws_from=(torque,))
        out["b"] = b(torque, 3.0)
        out["stage_misses"] = sum(torque.stats.cache_misses.values())
    print(json.dumps(out))
"""


def test_a_cached_link_only_stage_loads_as_ir_and_links_into_a_new_loop(tmp_path: Path):
    (tmp_path / "tlink.py").write_text(textwrap.dedent(MOD))
    env = dict(os.environ, NUMBA_CACHE_DIR=str(tmp_path / "nbc"), PYTHONPATH=str(tmp_path))
    env.pop("NUMBA_DISABLE_JIT", None)

    def run(what: str) -> dict:
        p = subprocess.run([sys.executable, "-m", "tlink", what], cwd=tmp_path, env=env, capture_output=True, text=True)
        assert p.returncode == 0, p.stderr[-2000:]
        return json.loads(p.stdout.strip().splitlines()[-1])

    assert run("first") == {"a": 7.0}
    assert run("again") == {"hit": True, "link_only": True, "b": 14.0, "stage_misses": 0}


@helper
def _thrice(x):
    return 3.0 * x


@stage
def _torque3(x, out):
    for i in range(out.shape[0]):
        out[i] = _thrice(x) - i


def _calls(ir: str, name: str) -> bool:
    return re.search(r"call [^\n]*@\"?" + re.escape(name) + r"\"?\(", ir) is not None


def test_module_passes_run_once_in_the_loop_not_in_each_link_only_library():
    loop = kernel(_loop, draws_from=(_torque3,))
    assert loop(_torque3, 2.0, np.zeros(3)) == 3 * 6.0 - 3  # (3*2 - i) for i = 0, 1, 2
    (hres,) = _thrice.overloads.values()
    (sres,) = _torque3.overloads.values()
    (lres,) = loop.overloads.values()
    name = hres.fndesc.llvm_func_name
    stage_lib = sres.library
    # the stage's own module holds the helper linked in but not inlined: no module passes (no inliner) ran
    assert _calls(str(stage_lib._final_module), name) and not stage_lib._fm_optimised
    assert not _calls(lres.library.get_llvm_str(), name)  # the loop's module passes inlined it
    # asked for its address, the stage's library is optimised as numba's own (inlined) and then emitted
    assert stage_lib.get_pointer_to_function(sres.fndesc.llvm_func_name) != 0
    assert stage_lib._fm_emitted and stage_lib._fm_optimised
    assert not _calls(str(stage_lib._final_module), name)
