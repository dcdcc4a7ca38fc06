#!/usr/bin/env python
"""Where a chain's first compile spends its time: numba's phases per compiled function, CPU seconds.

One ``fm.run`` in this process into a fresh ``NUMBA_CACHE_DIR`` (unless one is given), compiled in one
process (``FUZZY_MUJOCO_COMPILE_JOBS=1``: the CPU time of a one-process compile is the figure least moved
by other load). Each numba compile is timed exclusive of the compiles it triggers (a stage's helpers),
and split into typing, lowering (numba building LLVM IR in Python), the CPython and C wrappers'
lowering, parsing and function passes (``add_ir_module``), the library's module passes
(``final_opt``) and machine-code emission (``emit``).

Usage::

    python scripts/compile_profile.py [--top 12] [KEY=VALUE ...]     # e.g. controller.type=nussbaum
    NUMBA_CACHE_DIR=/tmp/c python scripts/compile_profile.py ...       # a cache with the shared stages

Run it against another checkout with ``PYTHONPATH=that/checkout`` (the before/after of docs/speed.md).
"""

from __future__ import annotations

import argparse
import collections
import os
import sys
import tempfile
import time

os.environ.setdefault("NUMBA_CACHE_DIR", tempfile.mkdtemp(prefix="fm-compile-profile-"))
os.environ["FUZZY_MUJOCO_COMPILE_JOBS"] = "1"

from numba.core import codegen, compiler, lowering, typed_passes  # noqa: E402

KEYS = ("typing", "lower", "pywrap", "cwrap", "ir+fpass", "final_opt", "emit")
TIMES: dict[str, dict[str, float]] = collections.defaultdict(lambda: collections.defaultdict(float))
_STACK: list[float] = []


def _timed(cls: type, name: str, key: str, lib_of) -> None:
    orig = getattr(cls, name)

    def wrapper(self, *a, **k):
        t = time.process_time()
        try:
            return orig(self, *a, **k)
        finally:
            TIMES[lib_of(self)][key] += time.process_time() - t

    setattr(cls, name, wrapper)


def _exclusive(mod, name: str, key: str, name_of) -> None:
    """Time ``mod.name`` exclusive of nested calls of itself (or of another function timed so)."""
    orig = getattr(mod, name)

    def wrapper(*a, **k):
        _STACK.append(0.0)
        t = time.process_time()
        try:
            return orig(*a, **k)
        finally:
            dt = time.process_time() - t
            nested = _STACK.pop()
            TIMES[name_of(*a)][key] += dt - nested
            if _STACK:
                _STACK[-1] += dt

    setattr(mod, name, wrapper)


def install() -> None:
    lib = lambda s, *a: s.name  # noqa: E731
    _timed(codegen.CPUCodeLibrary, "add_ir_module", "ir+fpass", lib)
    _timed(codegen.CPUCodeLibrary, "_optimize_final_module", "final_opt", lib)
    _timed(codegen.JITCodeLibrary, "_finalize_specific", "emit", lib)
    low = lambda s, *a: s.library.name  # noqa: E731
    _timed(lowering.Lower, "lower_normal_function", "lower", low)
    _timed(lowering.Lower, "create_cpython_wrapper", "pywrap", low)
    _timed(lowering.Lower, "create_cfunc_wrapper", "cwrap", low)
    _exclusive(typed_passes, "type_inference_stage", "typing", lambda tc, tg, interp, *a: interp.func_id.func_qualname)
    _exclusive(compiler, "compile_extra", "compile", lambda tc, tg, func, *a: func.__qualname__)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--top", type=int, default=12, help="rows of functions shown (by exclusive compile time)")
    ap.add_argument("overrides", nargs="*", help="config overrides, as --set takes them")
    args = ap.parse_args(argv)
    install()
    import fuzzy_mujoco as fm

    c0, t0 = time.process_time(), time.perf_counter()
    fm.run(None, args.overrides, out=os.path.join(tempfile.mkdtemp(prefix="fm-compile-profile-run-"), "r"))
    cpu, wall = time.process_time() - c0, time.perf_counter() - t0
    load = "load average {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())
    print(
        f"# scripts/compile_profile.py {' '.join(args.overrides)}: fm.run CPU {cpu:.2f} s, wall {wall:.2f} s ({load})"
    )
    print(f"{'function':34s}{'compile':>9s}" + "".join(f"{k:>10s}" for k in KEYS))
    rows = sorted(TIMES.items(), key=lambda kv: -kv[1].get("compile", 0.0))
    total: dict[str, float] = collections.defaultdict(float)
    for _, d in rows:
        for k in ("compile", *KEYS):
            total[k] += d.get(k, 0.0)
    for name, d in [*rows[: args.top], ("TOTAL", total)]:
        print(f"{name[:34]:34s}{d.get('compile', 0.0):9.2f}" + "".join(f"{d.get(k, 0.0):10.2f}" for k in KEYS))
    return 0


if __name__ == "__main__":
    sys.exit(main())
