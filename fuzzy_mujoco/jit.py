"""numba decorators of the signal chain, the ``mj_step`` C call, and the interpreted twin of a stage.

Every per-step equation of the package is one ``@stage`` (or ``@helper``) function in numba-compatible
Python. The compiled path calls the dispatchers; the interpreted path (:func:`interpreted`) runs the very
same source in CPython: it rebuilds each function from its code object with globals in which every
dispatcher it calls is replaced, recursively, by its own interpreted twin. Nothing is patched in place,
so compiled and interpreted runs may coexist in one process.

Two numba details this module takes care of:

- the loop takes the stage functions as arguments, and numba types a dispatcher argument by the
  dispatcher's ``_uuid``, which is random per process, so its disk cache would never hit. :func:`stage`
  gives each dispatcher a uuid made of its qualified name and a hash of its bytecode and of every
  dispatcher it calls, so a cached loop is found in the next process and a changed stage (or a changed
  helper it inlines) misses the cache instead of running stale machine code;
- the kernels never allocate, so numba's reference counting is switched off (``_nrt=False``: an atomic
  increment and decrement per array argument of every call, ~40% of the controller's time when
  measured) and helpers are inlined (``forceinline``). Both are numba target options; without them the
  code is the same, only slower.
"""

from __future__ import annotations

import hashlib
import types as pytypes
from typing import Any, Callable

from llvmlite import ir
from numba import config as numba_config
from numba import njit, types
from numba.core.dispatcher import Dispatcher
from numba.core.options import DefaultOptions
from numba.extending import intrinsic

_FAST: dict[str, Any] = {k: v for k, v in (("_nrt", False),) if hasattr(DefaultOptions, k)}
_INLINE: dict[str, Any] = {"forceinline": True} if hasattr(DefaultOptions, "forceinline") else {}


def _plain(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Under ``NUMBA_DISABLE_JIT=1`` numba's decorators return the function itself; give it the dispatcher's
    ``py_func`` so the code that asks a dispatcher for its source (the loop builder, the tests) still works.
    Used by mutation testing (scripts/mutation_score.py): a mutant then runs as plain Python, uncompiled."""
    fn.py_func = fn  # type: ignore[attr-defined]
    return fn


_DISABLED = bool(getattr(numba_config, "DISABLE_JIT", False))
"""``NUMBA_DISABLE_JIT=1``: every decorator returns plain Python."""


def _njit(**options: Any) -> Callable[[Callable[..., Any]], Any]:
    if _DISABLED:
        return _plain
    return njit(**options)


kernel = _njit(cache=True, nogil=True, error_model="numpy", **_FAST)
"""Decorator of the loop (error_model "numpy": x/0 gives inf or nan, never raises; nogil: a sink's worker
thread, or another run's thread, works on the other core while a chunk is simulated)."""


def _walk(fn: Callable[..., Any]):
    """Dispatchers named by ``fn``'s code (and its nested code objects), resolved in its globals."""
    codes = [fn.__code__]
    names: set[str] = set()
    while codes:
        c = codes.pop()
        names.update(c.co_names)
        codes.extend(k for k in c.co_consts if isinstance(k, pytypes.CodeType))
    g = fn.__globals__
    return [(n, g[n]) for n in sorted(names) if isinstance(g.get(n), Dispatcher)]


def _code_hash(fn: Callable[..., Any], seen: set[int] | None = None) -> str:
    seen = set() if seen is None else seen
    h = hashlib.sha256()
    codes = [fn.__code__]
    while codes:
        c = codes.pop()
        h.update(c.co_code)
        h.update(repr([k for k in c.co_consts if not isinstance(k, pytypes.CodeType)]).encode())
        h.update(repr(c.co_names).encode())
        codes.extend(k for k in c.co_consts if isinstance(k, pytypes.CodeType))
    for name, d in _walk(fn):
        if id(d) not in seen:
            seen.add(id(d))
            h.update(name.encode())
            h.update(_code_hash(d.py_func, seen).encode())
    return h.hexdigest()[:16]


def _stable(d: Dispatcher) -> Dispatcher:
    """Give ``d`` a uuid that is the same in every process for the same code (see the module docstring)."""
    try:
        # numba keeps it as _MemoMixin.__uuid; set once, so the hash is computed once per dispatcher, not
        # at every run (compiled_loop stabilises every stage: ~1.5 ms a run)
        if getattr(d, "_MemoMixin__uuid", None) is None and getattr(d, "_Dispatcher__uuid", None) is None:
            d._set_uuid(f"{d.py_func.__module__}.{d.py_func.__qualname__}:{_code_hash(d.py_func)}")  # type: ignore[attr-defined]
    except Exception:  # noqa: BLE001  # nosec B110  # numba without these internals: only an uncached loop, same results
        pass
    return d


def helper(fn: Callable[..., Any]) -> Dispatcher:
    """Decorator of a per-step function that other stages call (inlined into its caller)."""
    return _njit(cache=True, error_model="numpy", **_FAST, **_INLINE)(fn)


def stage(fn: Callable[..., Any]) -> Dispatcher:
    """Decorator of a stage the loop receives as an argument (a controller's torque, a plant's forces).

    Use it for every function handed to :func:`fuzzy_mujoco.sim.chain.run_chain`; it makes the loop's
    disk cache work across processes (see the module docstring). Helpers it calls are ``@helper``.
    """
    return _stable(_njit(cache=True, error_model="numpy", **_FAST, **_INLINE)(fn))


def stabilise(d: Dispatcher) -> Dispatcher:
    """:func:`stage`'s cache fix for a dispatcher made elsewhere (e.g. a plugin's own ``@njit``)."""
    return _stable(d)


_TWINS: dict[int, Callable[..., Any]] = {}


def interpreted(fn: Callable[..., Any]) -> Callable[..., Any]:
    """The interpreted twin of a dispatcher or plain function: the same source, run by CPython.

    Each dispatcher the function calls (by a global name) becomes its interpreted twin too, so no
    compiled code runs and nothing is compiled.
    """
    if isinstance(fn, Dispatcher):
        fn = fn.py_func
    if not isinstance(fn, pytypes.FunctionType):
        return fn  # a builtin or a callable object: already Python-callable
    key = id(fn)
    if key in _TWINS:
        return _TWINS[key]
    deps = _walk(fn)
    if not deps:
        _TWINS[key] = fn
        return fn
    g = dict(fn.__globals__)
    twin = pytypes.FunctionType(fn.__code__, g, fn.__name__, fn.__defaults__, fn.__closure__)
    twin.__doc__, twin.__qualname__ = fn.__doc__, fn.__qualname__
    _TWINS[key] = twin  # before recursing: mutual recursion terminates
    for name, d in deps:
        g[name] = interpreted(d)
    return twin


@intrinsic
def call_void_pp(typingctx, fn, a, b):
    """Call the C function ``void fn(void*, void*)`` at address ``fn`` with pointers ``a``, ``b``.

    Addresses travel as plain integers, so compiled code holds no process-specific pointer and can be
    cached on disk (a ctypes function object would be a "dynamic global" that numba refuses to cache).
    """
    sig = types.void(types.intp, types.intp, types.intp)

    def codegen(context, builder, signature, args):
        f, x, y = args
        vp = ir.IntType(8).as_pointer()
        fnty = ir.FunctionType(ir.VoidType(), [vp, vp])
        callee = builder.inttoptr(f, fnty.as_pointer())
        builder.call(callee, [builder.inttoptr(x, vp), builder.inttoptr(y, vp)])
        return context.get_dummy_value()

    return sig, codegen


if _DISABLED:  # an intrinsic cannot run in CPython: the same call through ctypes
    import ctypes

    _PP = ctypes.CFUNCTYPE(None, ctypes.c_void_p, ctypes.c_void_p)

    def _call_void_pp_ctypes(fn: int, a: int, b: int) -> None:
        """``void fn(void*, void*)`` at address ``fn``, by ctypes (``NUMBA_DISABLE_JIT=1`` only)."""
        _PP(int(fn))(int(a), int(b))

    call_void_pp = _call_void_pp_ctypes  # type: ignore[assignment]
