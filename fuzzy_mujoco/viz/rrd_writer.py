"""Writing ``run.rrd`` in a child process, so that rerun's import and encoding run on the other core.

Importing rerun alone costs about 0.25 s, more than a compiled 20 s run of controller 3; in the
simulating process that would add ~40 % to the run. :class:`ProcessSink` starts
``python -m fuzzy_mujoco.viz.rrd_writer`` as early as the CLI knows it will save (the child imports rerun
while the parent validates the config and sets up), :meth:`ProcessSink.attach` then names the run
folder (the child rebuilds the experiment from its resolved ``config.yaml``), and each new block of
rows is streamed to it through a pipe. A thread in the parent does the blocking
pipe writes, so the simulation never waits for the child. The child ignores SIGINT and SIGTERM: an
interrupted run still closes the recording properly.

The child starts isolated from the working folder (``python -P``, so neither the working folder nor a script
folder is put on ``sys.path``, and ``cwd`` fixed to the folder that holds the package): a ``rerun.py`` or
``numpy.py`` planted where the user runs the command is never imported. ``PYTHONPATH`` keeps its absolute
entries, led by the parent's own copy of the package, so the child runs the same code as the parent.
"""

from __future__ import annotations

import os
import pickle  # nosec B403  # pickle only on the pipe from our own parent process (see below)
import queue
import signal
import subprocess  # nosec B404  # starts only our own writer child (sys.executable -I -m ...), no shell
import sys
import threading
from pathlib import Path
from typing import IO, Any, Mapping, cast

import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError

QUEUE_CHUNKS = 32
"""Chunks waiting for the pipe at most (~13 MB of Example 1's rows at 2000-step chunks): memory stays flat."""

PACKAGE_ROOT = Path(__file__).resolve().parent.parent.parent
"""The folder that holds the ``fuzzy_mujoco`` package the parent runs: the child's cwd and first path entry."""


def child_command() -> list[str]:
    """``python -P -m fuzzy_mujoco.viz.rrd_writer`` (``-P``: the working folder is not on ``sys.path``)."""
    return [sys.executable, "-P", "-m", "fuzzy_mujoco.viz.rrd_writer"]


def child_env() -> dict[str, str]:
    """The parent's environment with ``PYTHONPATH`` = the package root, then the absolute entries only
    (an empty or relative entry would mean the working folder again)."""
    kept = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and os.path.isabs(p)]
    entries = [str(PACKAGE_ROOT)] + [p for p in kept if p != str(PACKAGE_ROOT)]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(entries)}


class ProcessSink:
    """A sink (``write(buf, lo, hi)``, ``close()``) that forwards rows to a ``run.rrd`` writer process.

    Parameters
    ----------
    run_dir
        The run folder (it must already hold the resolved ``config.yaml``); None to start the child
        now and name the folder later with :meth:`attach`.
    """

    def __init__(self, run_dir: str | Path | None = None):
        self._proc = subprocess.Popen(  # nosec B603  # argv is child_command(): this interpreter, isolated, our module
            child_command(),
            stdin=subprocess.PIPE,
            stdout=subprocess.DEVNULL,
            stderr=subprocess.PIPE,
            cwd=PACKAGE_ROOT,
            env=child_env(),
        )
        self._queue: queue.Queue = queue.Queue(maxsize=QUEUE_CHUNKS)
        self._pipe_error: BaseException | None = None
        self._thread = threading.Thread(target=self._pump, name="rrd-pipe", daemon=True)
        self._thread.start()
        if run_dir is not None:
            self.attach(run_dir)

    def attach(self, run_dir: str | Path, recording_id: str | None = None) -> ProcessSink:
        """Name the run folder whose ``config.yaml`` the child builds its recording from (made absolute:
        the child's cwd is not the parent's) and the recording's id (default: the folder's name)."""
        path = Path(run_dir).resolve()
        self._queue.put((str(path), recording_id or path.name))
        return self

    def abort(self) -> None:
        """End the child without a recording (the run never started)."""
        self._queue.put(None)
        self._thread.join()
        self._proc.wait()

    def _pump(self) -> None:
        stdin = cast(IO[bytes], self._proc.stdin)  # stdin=PIPE: never None
        try:
            while (item := self._queue.get()) is not None:
                pickle.dump(item, stdin, protocol=pickle.HIGHEST_PROTOCOL)
            stdin.close()
        except BaseException as exc:  # the child died; close() reports its stderr
            self._pipe_error = exc
            while self._queue.get() is not None:
                pass

    def write(self, buf: Mapping[str, Any], lo: int, hi: int) -> None:
        # copies: the engine reuses its chunk buffers once this returns; the pump pickles them later. The
        # queue is bounded, so a slow child holds the run back instead of the rows piling up in memory.
        self._queue.put((lo, hi, {k: np.array(v[lo:hi]) for k, v in buf.items()}))

    def close(self) -> None:
        self._queue.put(None)
        self._thread.join()
        err = cast(IO[bytes], self._proc.stderr).read().decode(errors="replace").strip()  # stderr=PIPE
        rc = self._proc.wait()
        if rc != 0 or self._pipe_error is not None:
            last = err.splitlines()[-1] if err else f"exit code {rc}"
            raise FuzzyMujocoError(f"--rerun save: writing run.rrd failed: {last}")


def _main() -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when the run ends
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    import rerun  # noqa: F401  (the slow part, done while the parent sets up)

    from fuzzy_mujoco.config.loader import load_plan
    from fuzzy_mujoco.io.chunk_rows import chunk_window
    from fuzzy_mujoco.sim.experiment import Experiment
    from fuzzy_mujoco.viz.rerun_log import RerunSink, SinkOptions

    stdin = sys.stdin.buffer
    try:
        run_dir, recording_id = pickle.load(stdin)  # nosec B301  # stdin is a pipe written only by our parent (RrdWriter), never a file
    except EOFError:  # aborted before the run started
        return 0
    plan = load_plan(Path(run_dir) / "config.yaml")
    exp = Experiment.from_config(plan)  # the 3D scene and the plant's D come from it (None: scalar streams only)
    options = SinkOptions.of(plan, recording_id=recording_id)
    sink = RerunSink("save", path=Path(run_dir) / "run.rrd", experiment=exp, options=options)
    while True:  # each block of rows passes through: the child's memory stays flat too
        try:
            lo, hi, rows = pickle.load(stdin)  # nosec B301  # stdin is a pipe written only by our parent (RrdWriter), never a file
        except EOFError:
            break
        sink.write(chunk_window(rows, lo), lo, hi)
    sink.close()
    return 0


if __name__ == "__main__":
    try:
        code = _main()
    except Exception as exc:  # one line for the parent's error message
        print(f"{exc.__class__.__name__}: {exc}", file=sys.stderr)
        sys.exit(1)
    from fuzzy_mujoco.process_exit import quick_exit

    quick_exit(code)  # the recording is closed: the parent need not wait for the teardown (~0.3 s)
    sys.exit(code)
