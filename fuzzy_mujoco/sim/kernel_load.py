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

import os
import pickle  # nosec B403 - only between this process and the child it starts, over a pipe
import subprocess  # nosec B404 - the child is this interpreter running this module
import sys
import time
from importlib import import_module
from typing import Any, Callable

from numba.core.compiler_lock import global_compiler_lock

from fuzzy_mujoco import isolated_child
from fuzzy_mujoco.sim.entry_memo import _remember
from fuzzy_mujoco.sim.entry_memo import entry_point as entry_point  # the memo of entry points: its own module
from fuzzy_mujoco.sim.entry_memo import known_entry as known_entry


def _mentions_nrt(data: Any, depth: int = 0) -> bool:
    """Whether a cache entry's payload names NRT's symbols: the machine code and the bitcode (bytes, in
    nested tuples) hold every symbol the entry calls; the rest is its descriptor, signature and constants."""
    if isinstance(data, (bytes, bytearray)):
        return b"NRT_" in data
    if isinstance(data, str):
        return "NRT_" in data
    if isinstance(data, (tuple, list)) and depth < 8:
        return any(_mentions_nrt(x, depth + 1) for x in data)
    if isinstance(data, dict) and depth < 8:
        return any(_mentions_nrt(x, depth + 1) for x in data.values())
    return False  # the descriptors, signature and environment (constants): code is in the bytes above


def load_entry(cache: Any, sig: Any, target_context: Any) -> Any:
    """numba's ``Cache._load_overload`` that initialises numba's runtime (NRT) only for an entry whose code
    calls it: a chain's own code is compiled without reference counting (``_nrt=False``), and NRT's
    initialisation compiles its atomic helpers with LLVM (~25 ms of a cached run). A plugin's stage
    compiled with NRT names ``NRT_*`` symbols in its object code, and gets it as before."""
    if not cache._enabled:
        return None
    data = cache._cache_file.load(cache._index_key(sig, target_context.codegen()))
    if data is None:
        return None
    if _mentions_nrt(data):
        from numba.core.runtime import rtsys

        rtsys.initialize(target_context)
    return cache._impl.rebuild(target_context, data)


def _load_without_refresh(self: Any, sig: Any, target_context: Any) -> Any:
    """numba's ``Cache.load_overload`` without its ``target_context.refresh()`` (see the module docstring).

    A compile still refreshes the contexts itself (numba's ``CompilerBase.__init__``), so code compiled
    later in the process is typed with every registry as before. numba's runtime (NRT) is initialised
    for the entries that call it (:func:`load_entry`)."""
    with self._guard_against_spurious_io_errors():
        return load_entry(self, sig, target_context)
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
            cres = load_entry(disp._cache, sig, disp.targetctx)  # no registry refresh, NRT only if called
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
        _remember(disp, args, entry)
        return entry, {"cache_load_s": time.perf_counter() - t0}
    if sig is None:
        return disp, {}
    if notice is not None:
        notice(compile_message(what, first=_shared_stages_missing(args)))
    t1 = time.perf_counter()
    try:
        precompile_stages(args)
        disp.compile(sig)
        entry = disp.overloads[sig].entry_point
        _remember(disp, args, entry)
    except KeyError:  # numba keyed it otherwise: the dispatcher finds it at the first call
        entry = disp
    took = time.perf_counter() - t1
    if notice is not None:
        notice(f"compiled in {took:.1f} s; cached in numba's cache folder for later runs")
    return entry, {"compile_s": took, "cache_load_s": t1 - t0}


COMPILE_SECONDS = (3, 5)
"""What compiling one chain takes on an idle 2-core machine (s, wall, in two processes): a further
controller (the stages every chain shares already cached) and the first chain after install (nothing
cached); measured by ``scripts/bench_speed.py`` (cold section), docs/speed.md. A busy machine takes longer:
:func:`compile_message` scales the figure by the load."""


def _shared_stages_missing(args: tuple) -> bool:
    """Whether the stage every chain shares (``mj_step``) is neither in memory nor in the disk cache: the
    first chain compiled into this cache (True too when ``args`` are not a chain's)."""
    try:
        disp, sig = stage_signatures(args)[-1]
        return cached_entry(disp, sig) is None
    except Exception:  # noqa: BLE001 - not a chain's arguments: assume the longer compile
        return True


def compile_message(what: str = "", first: bool = True) -> str:
    """The notice before a compile: what, and about how long (:data:`COMPILE_SECONDS`, scaled by the
    1-minute load average when the machine is busier than its cores)."""
    est = COMPILE_SECONDS[1] if first else COMPILE_SECONDS[0]
    chain = f" for {what}" if what else ""
    try:
        cores, load = len(os.sched_getaffinity(0)), os.getloadavg()[0]
    except (AttributeError, OSError):
        cores, load = os.cpu_count() or 1, 0.0
    factor = (load + 1.0) / max(cores, 1)
    when = f"about {est:.0f} s"
    if factor > 1.2:
        when += f" idle, ~{est * factor:.0f} s at this load ({load:.1f} on {cores} cores)"
    return (
        f"compiling the simulation kernels{chain} with numba, once per controller, then cached ({when}; "
        "`fuzzy-mujoco warmup` compiles every built-in ahead)..."
    )


JOBS_ENV = "FUZZY_MUJOCO_COMPILE_JOBS"
"""``1`` compiles a chain in one process (the default uses a second one when the machine has 2+ cores)."""


def stage_signatures(args: tuple) -> list[tuple[Any, tuple]]:
    """(stage dispatcher, argument types) of each stage call of :func:`fuzzy_mujoco.sim.chain.run_chain`,
    from a call's arguments ``(chain, params, state, scratch, buffers, lo, hi)``: the types numba's typing
    of the loop gives them (tests/test_parallel_compile.py checks them against the loop's own). Mirrors
    the loop's call sites; where it does not, the loop simply compiles what it needs itself."""
    from numba import typeof, types

    chain, prm, cstate, scr = args[:4]
    lp, f64 = prm.loop, types.float64
    ty = typeof
    return [
        (chain.events, (ty(prm.events), types.int64)),
        (chain.reference, (ty(prm.reference), f64, ty(scr.yd))),
        (chain.sensor, (ty(prm.sensor), ty(scr.x), ty(scr.xs))),
        (chain.torque, (ty(prm.controller), ty(cstate), f64, ty(scr.sig), ty(scr.u), ty(scr.diag))),
        (chain.advance, (ty(prm.controller), ty(cstate), ty(scr.sig), f64)),
        (chain.actuator, (ty(prm.actuator), ty(scr.u), ty(scr.ua))),
        (chain.disturbance, (ty(prm.disturbance), f64, ty(scr.d))),
        (chain.forces, (ty(prm.plant), ty(scr.x), ty(scr.ua), ty(scr.d), ty(lp.ctrl), ty(lp.qfrc))),
        (chain.step, (ty(lp.fn), ty(lp.m_addr), ty(lp.d_addr))),
    ]


def _importable(disp: Any) -> tuple[str, str] | None:
    """(module, qualified name) under which another process imports this very dispatcher, else None."""
    f = getattr(disp, "py_func", None)
    mod, qual = getattr(f, "__module__", None), getattr(f, "__qualname__", "")
    if not isinstance(mod, str) or mod == "__main__" or "<" in qual:
        return None
    obj: Any = sys.modules.get(mod)
    for part in qual.split("."):
        obj = getattr(obj, part, None)
    return (mod, qual) if obj is disp else None


def _jobs() -> int:
    """Processes for a compile: ``FUZZY_MUJOCO_COMPILE_JOBS`` if set, else 2 when a core is free (the
    1-minute load average below the cores less one half: on a busy machine a second process only adds
    its start-up and the helpers both processes compile), never more than the cores."""
    try:
        cores = len(os.sched_getaffinity(0))
    except (AttributeError, OSError):
        cores = os.cpu_count() or 1
    asked = os.environ.get(JOBS_ENV)
    if asked is None:
        try:
            return 2 if cores >= 2 and os.getloadavg()[0] < cores - 0.5 else 1
        except OSError:
            return 1
    try:
        return max(1, min(int(asked), cores))
    except ValueError:
        return 1


MIN_OTHER_STAGES = 3
"""A second process compiles the torque stage only while this one has at least this many other stages to
compile: the child's start (~1.5 s of imports and numba's set-up) is more than a further controller's
``advance`` (~0.3 s), so a further controller (the shared stages cached) compiles in one process."""


def child_worth_it(calls: list[tuple[Any, tuple]], torque: Any) -> bool:
    """Whether the stages still to compile (``calls``: (dispatcher, signature)) include the torque stage
    and at least :data:`MIN_OTHER_STAGES` others for this process to compile meanwhile."""
    return any(d is torque for d, _ in calls) and sum(d is not torque for d, _ in calls) >= MIN_OTHER_STAGES


def precompile_stages(args: tuple) -> None:
    """Compile the loop's stages before the loop, the controller's torque in a second process when there
    is a core for it (its share of a chain's compile is the largest: 20-35 %), the rest here meanwhile.

    Each stage lands in numba's disk cache (the child's too), where the loop's compile finds it; so this
    only changes when, and in which process, a stage compiles, never its machine code. Best effort: a
    stage another process cannot import (a closure, a script's), an unpicklable type, a failing child, or
    a signature the loop does not use only means the loop compiles that stage itself, as before."""
    try:
        calls = [(d, sig) for d, sig in stage_signatures(args) if sig not in getattr(d, "overloads", {sig: 0})]
    except Exception:  # noqa: BLE001 - numba internals or an unusual chain: the loop's compile does it all
        return
    seen: set[tuple[int, tuple]] = set()
    calls = [c for c in calls if (id(c[0]), c[1]) not in seen and not seen.add((id(c[0]), c[1]))]  # type: ignore[func-returns-value]
    calls = [c for c in calls if cached_entry(*c) is None]  # what is on disk loads now (as the loop would)
    child = None
    torque = args[0].torque
    where = _importable(torque)
    if _jobs() > 1 and where is not None and child_worth_it(calls, torque):
        child = _start_child([(*where, sig) for d, sig in calls if d is torque])
        if child is not None:
            calls = [c for c in calls if c[0] is not torque]
    for d, sig in calls:
        try:
            d.compile(sig)
        except Exception:  # noqa: BLE001  # nosec B110 - the loop's compile meets the same stage and reports properly
            pass
    if child is not None:
        try:
            child.wait(timeout=600)
        except subprocess.TimeoutExpired:
            child.kill()


def _start_child(jobs: list[tuple[str, str, tuple]]) -> subprocess.Popen | None:
    try:
        payload = pickle.dumps((isolated_child.absolute_path(list(sys.path)), jobs))
        # -P, in the package's folder: a module planted in the user's working folder is never imported
        child = subprocess.Popen(  # nosec B603 - this interpreter, this module, no shell
            isolated_child.child_command(__name__),
            cwd=isolated_child.PACKAGE_ROOT,
            env=isolated_child.child_env(),
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.DEVNULL,
        )
        if child.stdin is None:  # stdin=PIPE always opens one; a plain raise survives python -O
            child.kill()
            raise OSError("the compile child has no stdin pipe")
        child.stdin.write(payload)
        child.stdin.close()
        return child
    except Exception:  # noqa: BLE001 - no child: this process compiles everything
        return None


def _child_main() -> int:
    """``python -m fuzzy_mujoco.sim.kernel_load``: compile the (module, qualname, signature) list on stdin."""
    path, jobs = pickle.loads(sys.stdin.buffer.read())  # nosec B301 - written by the parent process
    sys.path[:] = path
    from fuzzy_mujoco.jit import stabilise

    for mod, qual, sig in jobs:
        obj: Any = import_module(mod)
        for part in qual.split("."):
            obj = getattr(obj, part)
        stabilise(obj).compile(sig)
    return 0


if __name__ == "__main__":
    sys.exit(_child_main())
