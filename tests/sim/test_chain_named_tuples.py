"""Every named tuple a compiled stage takes (the chain's, the controllers', the plants', the paper's) pickles
by reference: its type name is the module attribute that holds it.

Why it matters: numba's disk cache index stores each specialisation's argument types, a named tuple's type
with its class. In a new process the index is loaded and compared with the types of the call; a class
whose ``__qualname__`` is not the name it is found under in its module cannot be looked up, so the loaded
type never equals the live one and every process compiles the loop again (and adds one more data file to
the cache). Measured with a two-line ``@njit(cache=True)`` function of ``namedtuple("XXPXX", "a b")``
bound to ``P``: a new ``.nbc`` file and a full compile on each run; named ``"P"``, the second run loads it.
"""

from __future__ import annotations

import importlib
import pickle
import pkgutil

import pytest

import fuzzy_mujoco

SUBPACKAGES = ("sim", "controllers", "plants", "paper")


def _named_tuples():
    out = []
    for sub in SUBPACKAGES:
        pkg = importlib.import_module(f"{fuzzy_mujoco.__name__}.{sub}")
        for info in pkgutil.iter_modules(pkg.__path__):
            mod = importlib.import_module(f"{pkg.__name__}.{info.name}")
            for attr, v in sorted(vars(mod).items()):
                if (
                    isinstance(v, type)
                    and issubclass(v, tuple)
                    and hasattr(v, "_fields")
                    and v.__module__ == mod.__name__
                ):
                    out.append((mod.__name__, attr, v))
    return out


NAMED = _named_tuples()


def test_the_stage_modules_declare_their_named_tuples():
    found = {f"{m}.{a}" for m, a, _ in NAMED}
    for name in (
        "fuzzy_mujoco.sim.chain.LoopParams",
        "fuzzy_mujoco.sim.chain.EventParams",
        "fuzzy_mujoco.controllers.nussbaum.NussbaumState",
        "fuzzy_mujoco.controllers.fuzzy_terms.FuzzyParams",
        "fuzzy_mujoco.plants.academic.AcademicForceParams",
    ):
        assert name in found


@pytest.mark.parametrize("module, attr, cls", NAMED, ids=[f"{m.rpartition('.')[2]}.{a}" for m, a, _ in NAMED])
def test_a_named_tuple_pickles_by_reference_under_its_module_name(module, attr, cls):
    assert cls.__qualname__ == attr, f"{module}.{attr} is named {cls.__qualname__!r}"
    assert pickle.loads(pickle.dumps(cls)) is cls
    value = cls(*range(len(cls._fields)))
    assert pickle.loads(pickle.dumps(value)) == value
