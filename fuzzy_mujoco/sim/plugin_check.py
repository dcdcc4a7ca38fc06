"""Guards around a plugin's compiled stages: checked before they run, blamed when they fail.

A compiled stage is machine code working on raw arrays: a write past the end of ``u`` or ``diag``
corrupts the process (or succeeds silently). So before a third-party controller's first compiled run:

1. its stages' signatures are checked with :func:`inspect.signature` (the chain calls
   ``torque(params, state, t, sig, u, diag)`` and ``advance(params, state, sig, dt)``);
2. it runs :data:`TRIAL_STEPS` updates *interpreted* (the same source in CPython over numpy arrays of
   exactly the sizes the chain gives, so an out-of-bounds write is an IndexError, not corruption), on the
   run's own first signals; u must have p entries and be finite, the diagnostics too, and ``torque`` must
   leave the adaptive state alone (two calls, the same u, the state unchanged);
3. its stages are compiled on their own (numba types them), so a stage that cannot compile is reported
   before the loop is built: under ``sim.engine: auto`` the run falls back to the interpreted chain with
   a notice, under ``compiled`` it is a :class:`~fuzzy_mujoco.errors.PluginError`;
4. on the compiled path its stages are recompiled with numba's ``boundscheck=True``, so an index that
   only goes wrong later in the run raises IndexError there (``scripts/bench.py --controller`` measures
   the cost) instead of writing out of bounds.

The verdict of 1-3 is cached per process and on disk by a hash of the plugin's source files and the
sizes it was checked with. An exception out of the loop (a plugin's stage raised, or a bounds check
fired) ends the run as ``failed`` at that time, keeping every row computed before it
(:func:`fault_of`).
"""

from __future__ import annotations

import copy
import hashlib
import inspect
import os
import types as pytypes
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit
from numba.core.dispatcher import Dispatcher

from fuzzy_mujoco.controllers.controller import ADVANCE_SIGNATURE, TORQUE_SIGNATURE, ControllerStages
from fuzzy_mujoco.errors import PluginError, one_line
from fuzzy_mujoco.jit import _FAST, _INLINE, interpreted, stabilise
from fuzzy_mujoco.plugin_origin import blame, is_builtin, origin_of

TRIAL_STEPS = 5
"""Controller updates of the interpreted trial before the first compiled run."""
SIGNATURES = {"torque": (TORQUE_SIGNATURE, 6), "advance": (ADVANCE_SIGNATURE, 4)}

_VERDICTS: dict[str, bool] = {}


def _verdict_dir() -> Path:
    base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(os.path.expanduser("~"), ".cache", "fuzzy_mujoco")
    return Path(base) / "plugin_verdicts"


def source_hash(cls: type, stages: ControllerStages, sizes: tuple[int, ...]) -> str:
    """sha256 of the source files of the class and of its stages, and of the sizes they were checked with."""
    h = hashlib.sha256(repr(sizes).encode())
    files = set()
    for obj in (cls, stages.torque, stages.advance):
        fn = getattr(obj, "py_func", obj)
        h.update(f"{getattr(fn, '__module__', '')}.{getattr(fn, '__qualname__', '')}".encode())
        try:
            files.add(inspect.getfile(fn))
        except TypeError:
            h.update(repr(fn).encode())
    for f in sorted(files):
        try:
            h.update(Path(f).read_bytes())
        except OSError:
            h.update(f.encode())
    return h.hexdigest()[:32]


def _signature_problem(stage: str, fn: Any) -> str | None:
    expected, n = SIGNATURES[stage]
    py = getattr(fn, "py_func", fn)
    if not callable(py):
        return f"{stage} is {type(fn).__name__}, not a function"
    try:
        sig = inspect.signature(py)
    except (TypeError, ValueError):
        return None  # a builtin without a signature: the trial run decides
    try:
        sig.bind(*range(n))
    except TypeError:
        return f"{stage} is {getattr(py, '__name__', stage)}{sig}, which the chain cannot call with {n} arguments"
    return None


@dataclass
class Verdict:
    """What :func:`verify_controller` decided: run compiled or not, and why not."""

    compiled: bool
    notice: str = ""


def _trial(ctrl: Any, st: ControllerStages, sig0: np.ndarray, n_diag: int, org: Any) -> None:
    """:data:`TRIAL_STEPS` interpreted updates on copies of the state; PluginError at the first fault.

    Read-only is checked by what it does, not by the bytes: a stage may keep scratch memory in its state
    (the built-ins do), but torque twice then advance must give the same u and the same state as torque
    once then advance.
    """
    p = ctrl.info.p
    torque, advance = interpreted(st.torque), interpreted(st.advance)
    params, state = st.params, copy.deepcopy(st.state)

    def step(s: Any, t: float, calls: int) -> tuple[np.ndarray, np.ndarray]:
        for _ in range(calls):
            u, diag = np.zeros(p), np.zeros(n_diag)
            try:
                torque(params, s, t, sig0.copy(), u, diag)
            except Exception as exc:  # noqa: BLE001 - the plugin's fault, reported as its own
                raise org.error(_raised(exc), "torque", _torque_expected(p, n_diag)) from None
        try:
            advance(params, s, sig0.copy(), 1e-3)  # as the chain does, by a step of 1 ms
        except Exception as exc:  # noqa: BLE001
            raise org.error(_raised(exc), "advance", ADVANCE_SIGNATURE) from None
        return u, diag

    for k in range(TRIAL_STEPS):
        t = k * 1e-3
        once, twice = copy.deepcopy(state), copy.deepcopy(state)
        u, diag = step(once, t, 1)
        u2, _ = step(twice, t, 2)
        if not np.all(np.isfinite(u)):
            raise org.error(f"u = {np.array2string(u, precision=4)} is not finite at t = {t:g} s", "torque")
        if not np.all(np.isfinite(diag)):
            raise org.error(f"a diagnostic is not finite at t = {t:g} s", "torque")
        if not (np.array_equal(u, u2) and _same(once, twice)):
            raise org.error(
                "changed the adaptive state (torque twice then advance differs from torque once then advance)",
                "torque",
                "torque to read the state only (advance updates it)",
            )
        state = once


def _torque_expected(p: int, n_diag: int) -> str:
    return f"{TORQUE_SIGNATURE} writing u[0..{p - 1}] and diag[0..{n_diag - 1}] (its declared diagnostics)"


def _raised(exc: BaseException) -> str:
    tb = exc.__traceback__
    line = ""
    while tb is not None:
        if "fuzzy_mujoco" not in tb.tb_frame.f_code.co_filename:
            line = f" ({Path(tb.tb_frame.f_code.co_filename).name}, line {tb.tb_lineno})"
        tb = tb.tb_next
    return f"raised {type(exc).__name__}: {one_line(str(exc))}{line}"


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, np.ndarray):
        return isinstance(b, np.ndarray) and a.shape == b.shape and np.array_equal(a, b, equal_nan=True)
    if isinstance(a, tuple) and isinstance(b, tuple):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return bool(a == b) if not isinstance(a, float) or a == a else b != b


def _compile_problem(fn: Any, args: tuple) -> str | None:
    """Why numba cannot compile ``fn`` for these arguments (its first error line), or None."""
    from numba import typeof

    if not isinstance(fn, Dispatcher):
        return "it is a plain function, not an @stage (from fuzzy_mujoco.controllers import stage)"
    try:
        fn.compile(tuple(typeof(a) for a in args))
    except Exception as exc:  # noqa: BLE001 - numba's typing/lowering errors, reported in one line
        text = str(exc).replace("\\n", "\n")
        first = next((ln.strip() for ln in text.splitlines() if ln.strip() and "Failed in" not in ln), text)
        return f"does not compile: {type(exc).__name__}: {one_line(first)[:240]}"
    return None


def verify_controller(exp: Any, st: ControllerStages, sig0: np.ndarray, *, compiled: bool, fallback: bool) -> Verdict:
    """Check a third-party controller's stages before a run (see the module docstring).

    Parameters
    ----------
    exp
        The experiment (its controller and plant shape).
    st
        The controller's stages, as ``build()`` returned them.
    sig0
        The signal vector of the first step (its exact size: the chain's).
    compiled
        Whether the run is to be compiled.
    fallback
        ``sim.engine: auto``: a stage that cannot compile runs interpreted (with a notice) instead of failing.
    """
    ctrl = exp.controller
    org = origin_of("controller", type(ctrl))
    for stage, fn in (("torque", st.torque), ("advance", st.advance)):
        bad = _signature_problem(stage, fn)
        if bad:
            raise org.error(bad, stage, SIGNATURES[stage][0])
    n_diag = _n_diag(st, org)
    key = source_hash(type(ctrl), st, (ctrl.info.p, len(sig0), n_diag, int(compiled)))
    marker = _verdict_dir() / f"{key}.ok"
    if not (_VERDICTS.get(key) or marker.exists()):
        _trial(ctrl, st, sig0, n_diag, org)
    if compiled and not all(is_builtin(getattr(f, "py_func", f)) for f in (st.torque, st.advance)):
        u, diag = np.zeros(ctrl.info.p), np.zeros(n_diag)
        for stage, fn, args in (
            ("torque", st.torque, (st.params, st.state, 0.0, sig0, u, diag)),
            ("advance", st.advance, (st.params, st.state, sig0, 1e-3)),
        ):
            why = _compile_problem(fn, args)
            if why and fallback:
                return Verdict(False, f"{org.error(why, stage).where()}: {why}; running the interpreted chain")
            if why:
                raise org.error(why, stage, SIGNATURES[stage][0] + " as an @stage numba can compile")
    _VERDICTS[key] = True
    try:
        marker.parent.mkdir(parents=True, exist_ok=True)
        marker.touch()
    except OSError:  # a read-only cache: the check runs again next time, nothing else changes
        pass
    return Verdict(compiled)


def _n_diag(st: ControllerStages, org: Any) -> int:
    try:
        return sum(int(np.prod(s, dtype=int)) for _, s in st.diagnostics)
    except Exception:  # noqa: BLE001
        raise org.error(
            f"diagnostics = {st.diagnostics!r:.80}", "build", "((name, shape), ...), e.g. (('theta', (2,)),)"
        ) from None


_BC: dict[int, Dispatcher] = {}


def bounds_checked(fn: Any) -> Any:
    """A plugin stage recompiled with ``boundscheck=True`` (and the plugin's own dispatchers it calls)."""
    if not isinstance(fn, Dispatcher) or is_builtin(fn.py_func):
        return fn
    found = _BC.get(id(fn))
    if found is not None:
        return found
    py = fn.py_func
    g = dict(py.__globals__)
    twin = pytypes.FunctionType(py.__code__, g, py.__name__, py.__defaults__, py.__closure__)
    twin.__qualname__ = py.__qualname__ + "__boundscheck"
    twin.__module__ = py.__module__
    for name, val in list(g.items()):
        if isinstance(val, Dispatcher) and name in py.__code__.co_names:
            g[name] = bounds_checked(val)
    opts = {k: v for k, v in fn.targetoptions.items() if k != "nopython"}
    opts.update(boundscheck=True, cache=True, **_FAST, **_INLINE)
    out = stabilise(njit(**opts)(twin))
    _BC[id(fn)] = out
    return out


@dataclass
class Fault:
    """An exception out of the loop, as a ``failed`` run: the rows done and the one-line message."""

    rows: int
    message: str


def fault_of(exc: Exception, exp: Any, lo: int, hi: int, t_lo: float, dt: float, compiled: bool) -> Fault:
    """The :class:`Fault` of an exception raised in steps lo..hi-1, or re-raise it when it is not a plugin's.

    The steps done are read from the simulated time (each ``mj_step`` advances it by dt): the loop
    records a step's row just before its ``mj_step``, so exactly those rows are in the chunk buffers.
    """
    third = [
        origin_of(kind, type(obj))
        for kind, obj in (("controller", exp.controller), ("plant", exp.plant))
        if not is_builtin(type(obj))
    ]
    err = exc if isinstance(exc, PluginError) else blame(exc, candidates=third)
    if err is None:
        if not third or not compiled:
            raise exc
        what = "a compiled stage" + (" (rerun with sim.engine: interpreted to see its line)" if compiled else "")
        err = third[0].error(f"raised {type(exc).__name__}: {one_line(str(exc))} in {what}")
    rows = lo + int(round((float(exp.plant.data.time) - t_lo) / dt))
    rows = min(max(rows, lo), hi)
    return Fault(rows, f"{err} at t = {float(exp.plant.data.time):.6g} s")
