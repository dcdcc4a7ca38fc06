"""numba decorators of the signal chain, the ``mj_step`` C call, and the interpreted twin of a stage.

Every per-step equation of the package is one ``@stage`` (or ``@helper``) function in numba-compatible
Python. The compiled path calls the dispatchers; the interpreted path (:func:`interpreted`) runs the very
same source in CPython: it rebuilds each function from its code object with globals in which every
dispatcher it calls is replaced, recursively, by its own interpreted twin. Nothing is patched in place,
so compiled and interpreted runs may coexist in one process.

The disk cache is keyed by every source it draws from. numba's own cache checks only the file of the
cached function (a content hash of that one file) and the function's bytecode. A compiled function
holds more than that: the helpers it inlines (``forceinline``, from other modules), the stages the loop
receives as arguments (a plugin's, linked into the loop's machine code), and every non-dispatcher
global it reads, which numba freezes into the code as a constant at compile time (``U_MAX``, a table
imported with ``from x import C``: the importing file does not change when ``x`` does). So an edit to
``paper/filtered_error.py`` left the loop in ``sim/chain.py`` running the old ``track``. Here every
dispatcher made by these decorators (or given to :func:`stabilise`) gets a :class:`SourceKeyedCache`:
numba's cache with the locator numba chose (same directory, same file names) wrapped so that its source
stamp is numba's stamp plus a SHA-256 of every ``.py`` file of each top-level package the function draws
from: this package, the function's own package, the package of every dispatcher it reaches by a global
name (recursively) and, for the loop (``kernel(fn, draws_from=stages)``), of every stage of the chain
and what they reach. A changed stamp makes numba treat the index as stale: it recompiles, and overwrites
the index and its numbered data files, so the cache does not grow with edits. Each package is hashed
once per process (:func:`sources_hash`; ~3 ms for this package, see scripts/bench_cache.py), so a
cached run costs one hash per package. Why not register a locator class in numba's
``CacheImpl._locator_classes``: that list is process-wide (it would re-key other libraries' functions)
and ``NUMBA_CACHE_LOCATOR_CLASSES`` replaces it; wrapping the chosen locator per dispatcher keeps both.
What it does not see: code or constants from a package no dispatcher of the chain belongs to (numpy,
a data package read at import), values computed at import time from the environment or data files, a
dispatcher reached only as a module attribute (``mod.f``) of a third package, and a source edited in a
running process that reloads its modules (the per-process memo; :func:`forget_sources` clears it).
Any edit to a package's ``.py`` files (a comment included) recompiles that package's functions on the
next run: sound and simple, at the cost of a cold compile after each edit (~20-30 s for a paper run).

Two more numba details this module takes care of:

- the loop takes the stage functions as arguments, and numba types a dispatcher argument by the
  dispatcher's ``_uuid``, which is random per process, so its disk cache would never hit. :func:`stage`
  gives each dispatcher a uuid made of its qualified name and a hash of its bytecode and of every
  dispatcher it calls, so a cached loop is found in the next process (the loop for a set of stages is
  its own function, :func:`fuzzy_mujoco.sim.chain.compiled_loop`);
- the kernels never allocate, so numba's reference counting is off (``_nrt=False``: an atomic increment
  and decrement per array argument of every call, ~40% of the controller's time) and helpers are
  inlined (``forceinline``): numba target options; without them the code is the same, only slower.
"""

from __future__ import annotations

import functools
import hashlib
import os
import sys
import threading
import types as pytypes
from typing import Any, Callable, Iterable

from llvmlite import ir
from numba import config as numba_config
from numba import njit, types
from numba.core.caching import CompileResultCacheImpl, FunctionCache, _CacheLocator
from numba.core.dispatcher import Dispatcher
from numba.core.options import DefaultOptions
from numba.core.registry import CPUDispatcher
from numba.extending import intrinsic

_FAST: dict[str, Any] = {"_nrt": False} if hasattr(DefaultOptions, "_nrt") else {}
_INLINE: dict[str, Any] = {"forceinline": True} if hasattr(DefaultOptions, "forceinline") else {}
_NO_WRAPPERS: dict[str, Any] = {
    k: True for k in ("no_cpython_wrapper", "no_cfunc_wrapper") if hasattr(DefaultOptions, k)
}
_NO_CFUNC = {k: v for k, v in _NO_WRAPPERS.items() if k == "no_cfunc_wrapper"}  # the loop: no C wrapper
try:  # numba's compiler pipeline as jit_codegen knows it; else numba's own libraries: the same arithmetic
    from fuzzy_mujoco import jit_codegen

    _LINK_ONLY, _COLD_WRAPPER = ({"pipeline_class": c} for c in jit_codegen.COMPILERS)
except Exception:  # noqa: BLE001 - another numba: every library emitted and optimised as numba does
    jit_codegen, _LINK_ONLY, _COLD_WRAPPER = None, {}, {}  # type: ignore[assignment]


def _plain(fn: Callable[..., Any]) -> Callable[..., Any]:
    """Under ``NUMBA_DISABLE_JIT=1`` numba's decorators return the function itself; give it the dispatcher's
    ``py_func`` so the code that asks a dispatcher for its source (the loop builder, the tests) still works.
    Used by mutation testing (scripts/mutation_score.py): a mutant then runs as plain Python, uncompiled."""
    fn.py_func = fn  # type: ignore[attr-defined]
    return fn


_DISABLED = bool(getattr(numba_config, "DISABLE_JIT", False))
"""``NUMBA_DISABLE_JIT=1``: every decorator returns plain Python."""


def _njit(cache: bool = False, **options: Any) -> Callable[..., Any]:
    """numba's ``njit(**options)``; with ``cache`` the dispatcher gets a :class:`SourceKeyedCache`."""
    if _DISABLED:
        return lambda fn, draws_from=(): _plain(fn)
    jit = njit(**options)

    def deco(fn: Callable[..., Any], draws_from: Iterable[Any] = ()) -> Any:
        d = jit(fn)
        if cache:
            d._cache = _LazySourceKeyedCache(d.py_func, packages_of([d, *draws_from]))
        return d

    return deco


kernel = _njit(cache=True, nogil=True, error_model="numpy", **_FAST, **_NO_CFUNC, **_COLD_WRAPPER)
"""Decorator of the loop (error_model "numpy": x/0 gives inf or nan, never raises; nogil: a sink's worker
thread, or another run's thread, works on the other core while a chunk is simulated; no C wrapper, and
its CPython wrapper compiled unoptimised: :mod:`fuzzy_mujoco.jit_codegen`). Called as
``kernel(fn, draws_from=stages)`` its cache is also keyed by the sources of those stages' packages."""

_PACKAGE = __name__.partition(".")[0]
_SOURCES: dict[str, str] = {}


def _source_files(top: str) -> list[tuple[str, str]]:
    """(name relative to the package, path) of every ``.py`` file of top-level module or package ``top``."""
    mod = sys.modules.get(top)
    dirs = list(getattr(mod, "__path__", None) or ())
    if not dirs:  # a plain module (a plugin's single file, a script's __main__) or one not imported
        f = getattr(mod, "__file__", None)
        return [(os.path.basename(f), f)] if isinstance(f, str) and f.endswith(".py") else []
    out = []
    for d in dirs:
        for root, subs, files in os.walk(d):
            subs[:] = sorted(x for x in subs if x != "__pycache__" and not x.startswith("."))
            out += [
                (os.path.relpath(os.path.join(root, f), d), os.path.join(root, f))
                for f in sorted(files)
                if f.endswith(".py")
            ]
    return out


def sources_hash(top: str) -> str:
    """SHA-256 of the names and contents of every ``.py`` file of package ``top``, once per process."""
    h = _SOURCES.get(top)
    if h is None:
        sha = hashlib.sha256()
        for rel, path in _source_files(top):
            try:
                with open(path, "rb") as fh:
                    data = fh.read()
            except OSError:
                data = b"<unreadable>"
            sha.update(rel.encode() + b"\0" + hashlib.sha256(data).digest())
        h = _SOURCES[top] = sha.hexdigest()
    return h


def forget_sources() -> None:
    """Forget the per-process hashes of :func:`sources_hash` (a process that edits and reloads modules)."""
    _SOURCES.clear()


def packages_of(fns: Iterable[Any]) -> tuple[str, ...]:
    """This package and the top-level package of each function and of every dispatcher it reaches (by a
    global name, recursively; the stages a plugin passes to the loop reach it through ``draws_from``)."""
    tops, seen, todo = {_PACKAGE}, set(), list(fns)
    while todo:
        f = getattr(todo.pop(), "py_func", None)
        if not isinstance(f, pytypes.FunctionType) or id(f) in seen:
            continue
        seen.add(id(f))
        top = f.__module__.partition(".")[0] if isinstance(f.__module__, str) else _PACKAGE
        if top != _PACKAGE:  # this package's code calls only this package's by name: nothing to walk
            tops.add(top)
            todo.extend(d for _, d in _walk(f))
    return tuple(sorted(tops))


class _SourceKeyedLocator(_CacheLocator):
    """numba's chosen locator, whose source stamp also covers the sources of ``packages``."""

    def __init__(self, inner: _CacheLocator, packages: tuple[str, ...]) -> None:
        self._inner, self._packages = inner, packages

    def ensure_cache_path(self) -> None:
        self._inner.ensure_cache_path()

    def get_cache_path(self) -> str:
        return self._inner.get_cache_path()

    def get_disambiguator(self) -> str:
        return self._inner.get_disambiguator()

    def get_source_stamp(self) -> Any:
        return self._inner.get_source_stamp(), tuple((p, sources_hash(p)) for p in self._packages)


class _SourceKeyedImpl(CompileResultCacheImpl):
    def __init__(self, py_func: Callable[..., Any], packages: tuple[str, ...] = ()) -> None:
        super().__init__(py_func)
        self._locator = _SourceKeyedLocator(self._locator, packages)

    def rebuild(self, target_context: Any, payload: Any) -> Any:
        """numba's, a link-only entry (:mod:`fuzzy_mujoco.jit_codegen`) loaded as IR, not emitted."""
        if jit_codegen is None:
            return super().rebuild(target_context, payload)
        return jit_codegen.rebuild(target_context, payload)


class SourceKeyedCache(FunctionCache):
    """numba's per-function disk cache, stale when a source file of ``packages`` changes (module docstring)."""

    def __init__(self, py_func: Callable[..., Any], packages: tuple[str, ...]) -> None:
        self.packages = packages
        self._impl_class = functools.partial(_SourceKeyedImpl, packages=packages)  # type: ignore[assignment]
        super().__init__(py_func)


class _LazySourceKeyedCache(SourceKeyedCache):
    """A :class:`SourceKeyedCache` set up on first use: numba's set-up (finding and creating the cache
    folder, stat-ing the source) costs ~0.5 ms per function, ~40 ms of every process that imports the
    package's ~90 functions, most of which a run never loads or compiles."""

    def __init__(self, py_func: Callable[..., Any], packages: tuple[str, ...]) -> None:
        self.packages, self._fm_py_func = packages, py_func

    def __getattr__(self, name: str) -> Any:  # only for attributes numba's __init__ sets: set them now
        if name.startswith("__") or "_fm_py_func" not in self.__dict__:
            raise AttributeError(name)
        with _LAZY_LOCK:  # two threads' first uses: one sets it up
            py_func = self.__dict__.get("_fm_py_func")
            if py_func is not None:
                SourceKeyedCache.__init__(self, py_func, self.packages)
                del self.__dict__["_fm_py_func"]
        return object.__getattribute__(self, name)


_LAZY_LOCK = threading.Lock()


def _rekey(d: Dispatcher) -> None:
    """Give a dispatcher made elsewhere with numba's own disk cache (a plugin's ``@njit(cache=True)``), and
    every such dispatcher it reaches, a :class:`SourceKeyedCache`; one without a disk cache keeps none."""
    todo, seen = [d], set()
    while todo:
        x = todo.pop()
        if id(x) in seen:
            continue
        seen.add(id(x))
        c = getattr(x, "_cache", None)
        if isinstance(c, FunctionCache) and not isinstance(c, SourceKeyedCache):
            x._cache = SourceKeyedCache(x.py_func, packages_of([x]))  # type: ignore[attr-defined]
        todo.extend(y for _, y in _walk(x.py_func))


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
        # numba keeps it as _MemoMixin.__uuid; set once: the hash once per dispatcher, not per run (~1.5 ms)
        if getattr(d, "_MemoMixin__uuid", None) is None and getattr(d, "_Dispatcher__uuid", None) is None:
            d._set_uuid(f"{d.py_func.__module__}.{d.py_func.__qualname__}:{_code_hash(d.py_func)}")  # type: ignore[attr-defined]
    except Exception:  # noqa: BLE001  # nosec B110  # numba without these internals: only an uncached loop, same results
        pass
    return d


class HelperDispatcher(CPUDispatcher):
    """A :func:`helper`'s or :func:`stage`'s dispatcher: compiled without numba's CPython and C wrappers,
    which only a call from Python needs (the loop inlines the function anyway). A call from Python runs
    :attr:`python_twin`, the same source compiled with the wrappers under its own cache files, so it stays
    callable from Python (tests, set-up code) with the same machine arithmetic."""

    _fm_twin: Any = None

    @property
    def python_twin(self) -> Dispatcher:
        """The dispatcher a call from Python runs (made, and compiled per signature, on first use)."""
        twin = self._fm_twin
        if twin is None:
            f = self.py_func
            g = pytypes.FunctionType(f.__code__, f.__globals__, f.__name__, f.__defaults__, f.__closure__)
            g.__qualname__, g.__doc__ = f.__qualname__ + "_from_python", f.__doc__  # its own cache files
            twin = self._fm_twin = _njit(cache=True, error_model="numpy", **_FAST, **_INLINE, **_COLD_WRAPPER)(g)
        return twin

    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return self.python_twin(*args, **kwargs)


def _link_only(fn: Callable[..., Any]) -> Dispatcher:  # no wrappers, a link-only library, a twin for Python
    d = _njit(cache=True, error_model="numpy", **_FAST, **_INLINE, **_NO_WRAPPERS, **_LINK_ONLY)(fn)
    if not _DISABLED and _NO_WRAPPERS and type(d) is CPUDispatcher:
        d.__class__ = HelperDispatcher
    return d


def helper(fn: Callable[..., Any]) -> Dispatcher:
    """Decorator of a per-step function stages call: inlined, no wrappers, link-only (:func:`stage`)."""
    return _link_only(fn)


def stage(fn: Callable[..., Any]) -> Dispatcher:
    """Decorator of a stage the loop receives as an argument (a controller's torque, a plant's forces).

    Use it for every function handed to :func:`fuzzy_mujoco.sim.chain.run_chain`; it makes the loop's
    disk cache work across processes (see the module docstring). Helpers it calls are ``@helper``. Like a
    helper it has no wrappers and a link-only library (a call from Python runs its twin).
    """
    return _stable(_link_only(fn))


def stabilise(d: Dispatcher) -> Dispatcher:
    """:func:`stage`'s cache fixes for a dispatcher made elsewhere (e.g. a plugin's own ``@njit``): a stable
    uuid, and a disk cache (if it has one) keyed by its sources and those of what it calls."""
    _rekey(d)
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
