"""Writing ``run.rrd`` in a child process, so that rerun's import and encoding run on the other core.

Importing rerun alone costs about 0.6 s of CPU, more than a compiled 20 s run of controller 3. The CLI
starts ``python -m fuzzy_mujoco.viz.rrd_writer`` (:func:`start_early`) before it imports the simulation, so
the child imports rerun while the parent imports, validates the config and sets up; :class:`ProcessSink`
takes that child (or starts one, from :func:`fuzzy_mujoco.api.run`), :meth:`ProcessSink.attach` names the run
folder and hands over the few facts of the run the recording is laid out from
(:class:`~fuzzy_mujoco.viz.rrd_facts.RecordingFacts`: plant name, output labels, camera, the 3D scene as a
:class:`~fuzzy_mujoco.viz.rerun_scene.SceneLayout`; the options' stride and step). Each new block of rows
becomes, in the parent, the :class:`~fuzzy_mujoco.viz.rrd_batch.Batch` the recording is sent (every k-th
step, the 3D frames posed, the plant's true G(x) at the diagnostic rows), piped to the child. The child
never rebuilds the experiment: it imports rerun, numpy and the ``viz`` modules, never MuJoCo, numba, the
stages or the config loader (a debug hook, ``FUZZY_MUJOCO_RRD_MODULES=path``, writes its ``sys.modules``
there at the end). A thread in the parent does the blocking pipe writes, so the simulation never waits for
the child. The child ignores SIGINT and SIGTERM: an interrupted run still closes the recording properly.

The child starts isolated from the working folder (``python -P``, so neither the working folder nor a script
folder is put on ``sys.path``, and ``cwd`` fixed to the folder that holds the package): a ``rerun.py`` or
``numpy.py`` planted where the user runs the command is never imported. ``PYTHONPATH`` keeps its absolute
entries, led by the parent's own copy of the package, so the child runs the same code as the parent.
"""

from __future__ import annotations

import gc
import importlib.abc
import os
import pickle  # nosec B403  # pickle only on the pipe from our own parent process (see below)
import queue
import signal
import subprocess  # nosec B404  # starts only our own writer child (sys.executable -I -m ...), no shell
import sys
import threading
from pathlib import Path
from typing import IO, Any, Mapping, cast

from fuzzy_mujoco import isolated_child
from fuzzy_mujoco.errors import FuzzyMujocoError

MODULES_HOOK = "FUZZY_MUJOCO_RRD_MODULES"
"""Debug hook: a path where the child writes the names of the modules it imported (tests read it)."""

QUEUE_CHUNKS = 64
"""Chunks waiting for the pipe at most (~5 MB of Example 1's batches at 2000-step chunks): memory stays flat,
and a 20 s run never waits for the child, which is still importing rerun when the first chunks come."""


def child_command() -> list[str]:
    """``python -P -m fuzzy_mujoco.viz.rrd_writer`` (``-P``: the working folder is not on ``sys.path``)."""
    return isolated_child.child_command("fuzzy_mujoco.viz.rrd_writer")


def child_env() -> dict[str, str]:
    """The parent's environment with ``PYTHONPATH`` = the package root first (:mod:`fuzzy_mujoco.isolated_child`)."""
    return isolated_child.child_env()


_EARLY: list[subprocess.Popen] = []
"""A child started by :func:`start_early` that no :class:`ProcessSink` has taken yet (at most one)."""


def _spawn(env: Mapping[str, str] | None = None) -> subprocess.Popen:
    return subprocess.Popen(  # nosec B603  # argv is child_command(): this interpreter, isolated, our module
        child_command(),
        stdin=subprocess.PIPE,
        stdout=subprocess.DEVNULL,
        stderr=subprocess.PIPE,
        cwd=isolated_child.PACKAGE_ROOT,
        env={**child_env(), **(env or {})},
    )


def start_early(env: Mapping[str, str] | None = None) -> None:
    """Start the writer child now, for the next :class:`ProcessSink` to take: the CLI calls it before it
    imports the simulation (~0.5 s), so that the child's imports of rerun and numpy overlap the parent's.

    Until a sink takes it, the child only imports: it writes nothing before its parent names the run
    folder, so :func:`discard_early` may simply kill it. ``env`` is added to the child's environment
    (e.g. ``RUST_LOG``, which rerun reads once, as it loads)."""
    if not _EARLY:
        _EARLY.append(_spawn(env))


def discard_early() -> None:
    """End a child of :func:`start_early` that no sink took (the run failed to start, or did not save)."""
    while _EARLY:
        proc = _EARLY.pop()
        proc.kill()
        proc.wait()
        for stream in (proc.stdin, proc.stderr):
            if stream is not None:
                stream.close()


class ProcessSink:
    """A sink (``write(buf, lo, hi)``, ``close()``) that forwards rows to a ``run.rrd`` writer process.

    Parameters
    ----------
    run_dir
        The run folder (it must already hold the resolved ``config.yaml``); None to start the child
        now and name the folder later with :meth:`attach`.
    """

    def __init__(self, run_dir: str | Path | None = None):
        self._proc = _EARLY.pop() if _EARLY else _spawn()  # the CLI's early child, if it started one
        self._queue: queue.Queue = queue.Queue(maxsize=QUEUE_CHUNKS)
        self._pipe_error: BaseException | None = None
        self._thread = threading.Thread(target=self._pump, name="rrd-pipe", daemon=True)
        self._thread.start()
        self._selector: Any = None
        self._finished = False
        if run_dir is not None:
            self.attach(run_dir)

    def attach(self, run_dir: str | Path, recording_id: str | None = None, experiment: Any = None) -> ProcessSink:
        """Name the run folder (made absolute: the child's cwd is not the parent's), the recording's id
        (default: the folder's name) and the run's experiment, whose facts and options the child gets
        (None: built here from the folder's resolved ``config.yaml``)."""
        from fuzzy_mujoco.viz.rerun_log import SinkOptions
        from fuzzy_mujoco.viz.rerun_scene import ScenePoser
        from fuzzy_mujoco.viz.rrd_batch import RowSelector
        from fuzzy_mujoco.viz.rrd_facts import facts_of

        path = Path(run_dir).resolve()
        if experiment is None:
            from fuzzy_mujoco.config.loader import load_plan
            from fuzzy_mujoco.sim.experiment import Experiment

            experiment = Experiment.from_config(load_plan(path / "config.yaml"))
        facts = facts_of(experiment)
        options = SinkOptions.of(experiment.plan, recording_id=recording_id or path.name)
        timestep = options.timestep if options.timestep is not None else facts.timestep
        # the frames are posed and G evaluated here: the child gets the scene as data, never the model
        poser = ScenePoser(facts.model, facts.end_site) if facts.model is not None else None
        plant = experiment.plant if facts.diagnostics else None
        self._selector = RowSelector.of(options, timestep, poser, plant)
        facts = facts._replace(model=None, scene=poser.layout if poser is not None else None)
        self._queue.put((str(path), facts, options))
        return self

    def abort(self) -> None:
        """End the child without a recording (the run never started)."""
        self.finish()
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
        # the rows the recording is sent, copied (the engine reuses its chunk buffers once this returns; the
        # pump pickles them later): every k-th step, the frames posed, G at the plant's rows. The queue is
        # bounded, so a slow child holds the run back instead of the rows piling up in memory.
        if self._selector is None:
            raise FuzzyMujocoError("rrd writer: write before attach")
        self._queue.put((lo, hi, self._selector.select(buf, lo, hi)))

    def finish(self) -> None:
        """No more rows: the child may send its last batch and close the file while this process writes
        its own files (:meth:`close` then waits for it)."""
        if not self._finished:
            self._finished = True
            self._queue.put(None)

    def close(self) -> None:
        self.finish()
        self._thread.join()
        err = cast(IO[bytes], self._proc.stderr).read().decode(errors="replace").strip()  # stderr=PIPE
        rc = self._proc.wait()
        if rc != 0 or self._pipe_error is not None:
            last = err.splitlines()[-1] if err else f"exit code {rc}"
            raise FuzzyMujocoError(f"--rerun save: writing run.rrd failed: {last}")


class _NoPandas(importlib.abc.MetaPathFinder):
    """An import finder for which pandas does not exist (``import pandas`` raises ``ModuleNotFoundError``).

    Not ``sys.modules["pandas"] = None``: pyarrow's compiled ``import pandas`` takes that None for the
    module and fails on ``None.__version__``, an AttributeError rerun turns into a warning (~0.14 s of
    ``inspect.stack``) while dropping the value it was converting (the plot legends' corner)."""

    def find_spec(self, name: str, path: Any = None, target: Any = None) -> None:
        if name == "pandas" or name.startswith("pandas."):
            raise ModuleNotFoundError(f"No module named {name!r} (not needed to write run.rrd)", name=name)
        return None


def _main() -> int:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # the parent decides when the run ends
    signal.signal(signal.SIGTERM, signal.SIG_IGN)
    # pyarrow imports pandas (~0.7 s) the first time rerun hands it an array, only to ask whether it is a
    # DataFrame: a recording never needs it, so pyarrow is told there is none (an ImportError it expects).
    sys.meta_path.insert(0, _NoPandas())
    gc.disable()  # rerun's import makes ~1500 classes: no collection scans them meanwhile (~7 % of it)
    import rerun  # noqa: F401  (the slow part, done while the parent sets up)

    from fuzzy_mujoco.viz.rerun_log import RerunSink

    gc.freeze()  # what is imported stays; later collections scan only the run's own objects
    gc.enable()

    stdin = sys.stdin.buffer
    try:
        run_dir, facts, options = pickle.load(stdin)  # nosec B301  # stdin is a pipe written only by our parent (RrdWriter), never a file
    except EOFError:  # aborted before the run started
        return 0
    sink = RerunSink("save", path=Path(run_dir) / "run.rrd", options=options, facts=facts)
    while True:  # each block of rows passes through: the child's memory stays flat too
        try:
            lo, hi, batch = pickle.load(stdin)  # nosec B301  # stdin is a pipe written only by our parent (RrdWriter), never a file
        except EOFError:
            break
        sink.write_batch(batch, lo, hi)
    sink.close()
    if hook := os.environ.get(MODULES_HOOK):
        Path(hook).write_text("\n".join(sorted(k for k, v in sys.modules.items() if v is not None)))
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
