"""Getting a run's compiled loop: from numba's disk cache without numba's compile set-up, or compiled once.

A cached default run spends about a third of its own time (0.2-0.4 s) in numba before its first step:
numba's ``Cache.load_overload`` first "refreshes" its target context, which imports and installs every
typing and lowering registry (numpy's ufuncs, strings, lists, random...), needed to *compile* but not to
run machine code that is already on disk; and the dispatcher types the ~70 arrays of the arguments
twice (once to look the cache up, once to call). :func:`install` (done on import) drops the refresh
from numba's cache loads (keeping its runtime initialisation), and :func:`load` types the arguments once, asks the cache for that signature
(numba's own ``_load_overload``, under numba's compile lock), and registers the result exactly as
numba's dispatcher does on a cache hit. When anything of that fails (another numba, a stale entry) it
falls back to numba's normal path, which gives the same machine code, only later.
"""

from __future__ import annotations

import time
from typing import Any, Callable

from numba.core.compiler_lock import global_compiler_lock


def _load_without_refresh(self: Any, sig: Any, target_context: Any) -> Any:
    """numba's ``Cache.load_overload`` without its ``target_context.refresh()`` (see the module docstring).

    A compile still refreshes the contexts itself (numba's ``CompilerBase.__init__``), so code compiled
    later in the process is typed with every registry as before. numba's runtime (NRT: the reference
    counting that cached code compiled without ``_nrt=False`` calls) is initialised as the refresh would."""
    from numba.core.runtime import rtsys

    rtsys.initialize(target_context)
    with self._guard_against_spurious_io_errors():
        return self._load_overload(sig, target_context)
    return None  # the guard swallowed an I/O error: numba compiles instead


def install() -> bool:
    """Make every numba disk-cache load of the process skip the registry refresh (the kernels of the
    online metrics and events load through numba's dispatchers, not :func:`cached_entry`); idempotent.
    Returns whether numba's cache class was found as expected."""
    try:
        from numba.core.caching import Cache

        if Cache.load_overload is not _load_without_refresh:
            Cache._fm_original_load_overload = Cache.load_overload  # type: ignore[attr-defined]
            Cache.load_overload = _load_without_refresh  # type: ignore[method-assign]
        return True
    except Exception:  # noqa: BLE001 - another numba: its own loads, only slower
        return False


install()


def signature(disp: Any, args: tuple) -> tuple | None:
    """numba's argument types of ``disp(*args)`` (None if numba's internals are not as expected)."""
    try:
        return tuple(disp.typeof_pyval(a) for a in args)
    except Exception:  # noqa: BLE001 - numba internals: the dispatcher then types the call itself
        return None


def cached_entry(disp: Any, sig: tuple) -> Callable[..., Any] | None:
    """The machine code of ``disp`` for ``sig`` if it is in memory or in the disk cache, else None."""
    try:
        with global_compiler_lock:
            have = disp.overloads.get(sig)
            if have is not None:
                return have.entry_point
            from numba.core.runtime import rtsys

            rtsys.initialize(disp.targetctx)  # a plugin's stage compiled with numba's refcounts calls it
            cres = disp._cache._load_overload(sig, disp.targetctx)  # not load_overload: no registry refresh
            if cres is None:
                return None
            disp._cache_hits[sig] += 1
            if not cres.objectmode:
                disp.targetctx.insert_user_function(cres.entry_point, cres.fndesc, [cres.library])
            disp.add_overload(cres)
            return cres.entry_point
    except Exception:  # noqa: BLE001 - numba internals or an unreadable entry: numba's own path decides
        return None


def load(disp: Any, args: tuple, notice: Callable[[str], None] | None, what: str = "") -> tuple[Any, dict[str, float]]:
    """The callable to step with (the compiled entry point, or ``disp`` itself) and how long getting it took.

    Parameters
    ----------
    disp
        The run's loop dispatcher (:func:`fuzzy_mujoco.sim.chain.compiled_loop`).
    args
        A call's arguments (their types pick the specialisation).
    notice
        Told before a compile (what and about how long) and after it (how long it took).
    what
        Names the chain in the notice, e.g. ``controller 'direct' on plant 'arm'``.

    Returns
    -------
    (callable, timing)
        ``timing`` has ``cache_load_s`` (from the disk cache) or ``compile_s`` (numba compiled it).
    """
    t0 = time.perf_counter()
    sig = signature(disp, args)
    entry = cached_entry(disp, sig) if sig is not None else None
    if entry is not None:
        return entry, {"cache_load_s": time.perf_counter() - t0}
    if sig is None:
        return disp, {}
    if notice is not None:
        notice(compile_message(what))
    t1 = time.perf_counter()
    try:
        disp.compile(sig)
        entry = disp.overloads[sig].entry_point
    except KeyError:  # numba keyed it otherwise: the dispatcher finds it at the first call
        entry = disp
    took = time.perf_counter() - t1
    if notice is not None:
        notice(f"compiled in {took:.1f} s; cached in numba's cache folder for later runs")
    return entry, {"compile_s": took, "cache_load_s": t1 - t0}


COMPILE_SECONDS = (10, 40)
"""What one chain's first compile takes on this project's 2-core machines (``scripts/bench.py``, cold rows):
about 10 s idle with the shared stages cached, up to 40 s for the first one on a loaded machine."""


def compile_message(what: str = "") -> str:
    lo, hi = COMPILE_SECONDS
    chain = f" for {what}" if what else ""
    return (
        f"compiling the simulation kernels{chain} with numba (once per controller; {lo}-{hi} s on 2 cores, "
        "then cached; `fuzzy-mujoco warmup` compiles every built-in ahead)..."
    )
