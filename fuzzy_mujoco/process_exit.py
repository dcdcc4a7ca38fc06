"""Ending a process without the interpreter's teardown, for the console script and the rrd writer child."""

from __future__ import annotations

import atexit
import os
import sys
import threading


def quick_exit(code: int | None) -> None:
    """End the process now with ``code`` when nothing but the interpreter's teardown is left to do.

    Tearing down the interpreter after a run (freeing numba's and LLVM's objects, module by module, and a
    last garbage collection) costs ~0.3 s of CPU, a third of a cached run, and as much of the ``--rerun save`` writer's exit (scripts/bench_speed.py). What
    Python's exit does that matters is done here in its order: wait for threads (if any non-daemon thread
    is alive, return and let Python exit as usual), run the ``atexit`` handlers (logging, multiprocessing,
    Ray, coverage, ``weakref.finalize``), flush stdout and stderr; then ``os._exit``. Skipped: destructors of
    objects still alive (every file this package writes is closed by then).
    """
    if any(t.is_alive() and not t.daemon for t in threading.enumerate() if t is not threading.main_thread()):
        return
    atexit._run_exitfuncs()
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except (OSError, ValueError, AttributeError):  # closed or replaced: nothing left to flush
            pass
    os._exit(0 if code is None else code if isinstance(code, int) and 0 <= code <= 255 else 1)
