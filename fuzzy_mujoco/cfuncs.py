"""MuJoCo's C functions by address: the one lookup and the one call, for compiled and interpreted stages.

The loop calls ``mj_step`` and computed torque calls ``mj_inverse`` through their C addresses, held as
plain integers so compiled code holds no process-specific object and can be cached on disk.
:func:`call_c_pp` is one spelling for both paths: numba compiles it to a direct call
(:func:`fuzzy_mujoco.jit.call_void_pp`), CPython runs it through ctypes, so a stage's interpreted twin
calls the same C function.
"""

from __future__ import annotations

import ctypes
import glob
import os

from numba.extending import overload

from fuzzy_mujoco.jit import call_void_pp

_ADDRESSES: dict[str, int] = {}
_CFUNCS: dict[int, object] = {}
_PP = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)


def mujoco_address(name: str) -> int:
    """Address of the C function ``name`` (``"mj_step"``, ``"mj_inverse"``) of the loaded MuJoCo library.

    Raises
    ------
    OSError
        When no MuJoCo shared library sits beside the ``mujoco`` package or it exports no ``name``.
    """
    if name not in _ADDRESSES:
        lib = mujoco_library()
        address = ctypes.cast(getattr(lib, name), ctypes.c_void_p).value
        if not address:
            raise OSError(f"{lib._name} exports no {name}")
        _ADDRESSES[name] = int(address)
    return _ADDRESSES[name]


def mujoco_library() -> ctypes.CDLL:
    """The MuJoCo shared library the ``mujoco`` package loaded (the one beside it).

    Raises
    ------
    OSError
        When no MuJoCo shared library sits beside the ``mujoco`` package.
    """
    import mujoco

    here = os.path.dirname(mujoco.__file__)
    libs = sorted(glob.glob(os.path.join(here, "libmujoco.so*")))
    libs += sorted(glob.glob(os.path.join(here, "libmujoco*.dylib")))
    if not libs:
        raise OSError(f"no libmujoco.so* beside {mujoco.__file__}")
    return ctypes.CDLL(libs[0])


def call_c_pp(fn: int, a: int, b: int) -> None:
    """``void fn(void*, void*)`` at address ``fn`` with pointers ``a``, ``b`` (ctypes in CPython)."""
    f = _CFUNCS.get(int(fn))
    if f is None:
        f = _CFUNCS[int(fn)] = _PP(int(fn))
    f(int(a), int(b))  # type: ignore[operator]


@overload(call_c_pp)
def _call_c_pp_compiled(fn, a, b):
    def impl(fn, a, b):
        call_void_pp(fn, a, b)

    return impl
