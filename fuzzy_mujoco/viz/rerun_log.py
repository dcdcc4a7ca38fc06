"""Streaming a run to rerun: the paper's signals on the ``sim_time`` and ``step`` timelines.

Columns are sent in chunks as the run goes (one ``send_columns`` per entity per chunk, never
one log call per step), so a live viewer follows the run and saving costs little. ``every``
(``output.rerun_every``) decimates the scalar streams; ``timeseries.npz`` keeps every step. The 3D
scene is sent at :data:`FRAME_RATE` frames per second of simulated time and the plant diagnostics
(D, leading minors) at :data:`PLANT_RATE` samples per second, whatever ``every`` is.

Entity paths (scalar streams have one series per output, named ``e1``, ``e2``, ...):

======================================  ===================================================================
``/errors/e``                           e_i = y_di - y_i (eq. 3)
``/errors/e_dot``                       ė_i
``/errors/S``                           S_i (eq. 7)
``/outputs/y``                          y_i
``/outputs/yd``                         y_di
``/control/u``                          u_i (N·m for the arm)
``/control/d``                          d_i, the disturbance
``/adaptation/theta_norm``              ‖θ_i‖
``/adaptation/k0``                      k0i when it adapts (Remark 9(b))
``/adaptation/n_active``                number of active fuzzy rules, when the controller reports it
``/adaptation/<key>``                   any other diagnostic the controller reports
``/nussbaum/zeta``                      ζ (eq. 69), controller 3
``/nussbaum/N``                         N(ζ) (eq. 68), controller 3
``/nussbaum/zeta_dot``                  ζ̇, controller 3
``/plant/D``                            diagonal of the true D of eq. 57, sign(Δ_k/Δ_{k-1}) (at PLANT_RATE)
``/plant/minors``                       leading principal minors Δ_k of the true G(x) (at PLANT_RATE)
``/scene/actual/<body>/<geom>``         each geom of the MuJoCo model at q = y (links as capsules)
``/scene/actual/<body>/joint_<joint>``  the joint anchors, as points
``/scene/desired/...``                  the same, a translucent ghost at q = y_d
``/scene/world``                        the world body's geoms (the academic plant's rails)
``/scene/trail/actual``                 the last :data:`TRAIL_SECONDS` of the plant's ``END_SITE``
``/scene/trail/desired``                the same for the desired configuration
======================================  ===================================================================

The default blueprint (:func:`build_blueprint`) lays the panels out like Figs. 2-7 of the paper,
(a) e1 and ė1, (b) e2 and ė2, (c) u, (d) ‖θ‖, (e) N(ζ), (f) ζ, beside the 3D view; the per-output
panels select one series of ``/errors/e`` and ``/errors/e_dot`` with a ``visible_series`` override,
so nothing is logged twice.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any, Mapping, NamedTuple

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.viz.rerun_blueprint import build_blueprint
from fuzzy_mujoco.viz.rerun_scene import FRAME_RATE, TRAIL_SECONDS, Scene3D, _colors  # noqa: F401  (re-exported)
from fuzzy_mujoco.viz.rrd_batch import NOT_STREAMED, STREAMS, Batch, RowSelector, concat, poses_of, stream_of  # noqa: F401
from fuzzy_mujoco.viz.rrd_facts import (  # noqa: F401  (minors_and_D re-exported)
    PLANT_G,
    RecordingFacts,
    diagnostics_of,
    facts_of,
    gains,
    minors_and_D,
    stride,
)

PLANT_RATE = 10.0
"""Samples per second of simulated time of the plant's true D and leading minors (each costs G(x), its
minors and an LDU factorisation, ≈ 0.1 ms; 10 Hz resolves the arm's D and Δ_k(q2) well)."""

MAX_PENDING_ROWS = 50_000
"""Most rows held for one send: the pending rows are copies (the chunk buffers are reused), and this
bound keeps the sink's memory flat however fast the engine is (~10 MB for Example 1's series)."""

FLUSH_SECONDS = 0.25
"""Least wall time between two sends to rerun: a live viewer updates four times a second, and a fast
engine (a 20 s run in 0.2 s) sends a few large batches instead of one per 2000-step chunk."""


class SinkOptions(NamedTuple):
    """How a :class:`RerunSink` streams (a run's own: the plan gives ``every`` and the step).

    Attributes
    ----------
    every
        Stream every k-th step only (scalar streams): ``output.rerun_every``.
    application_id, recording_id
        rerun identifiers.
    timestep
        Physics step (s), to turn ``fps`` into a stride of rows; None: the experiment's plan's.
    fps
        Frames per second of simulated time for the 3D scene.
    plant_rate
        Samples per second of simulated time for the plant's D and leading minors.
    flush_seconds
        Least wall time between two sends (:meth:`RerunSink.write`); 0 sends every chunk as it comes.
    flush_timeout
        Longest wait (s) for the last data to leave in :meth:`RerunSink.close` (None: as long as it takes,
        for ``save``).
    """

    every: int = 1
    application_id: str = "fuzzy_mujoco"
    recording_id: str | None = None
    timestep: float | None = None
    fps: float = FRAME_RATE
    plant_rate: float = PLANT_RATE
    flush_seconds: float = FLUSH_SECONDS
    flush_timeout: float | None = None

    @classmethod
    def of(cls, plan: Any, **fields: Any) -> SinkOptions:
        """The options of a run's plan (``every`` = ``output.rerun_every``, its step), with ``fields`` changed."""
        return cls(every=plan.output.rerun_every, timestep=plan.sim.timestep)._replace(**fields)


class RerunSink:
    """Sends recorded rows to a rerun recording.

    Parameters
    ----------
    mode
        ``save`` (headless, to ``path``), ``spawn`` (the bundled viewer) or ``connect``
        (a running viewer at ``url``).
    path
        The ``.rrd`` file for ``save``.
    url
        gRPC URL for ``connect`` (rerun's default when None).
    experiment
        The run's :class:`fuzzy_mujoco.sim.experiment.Experiment`: its compiled model gives the 3D
        scene, its plant the true G(x) (for D and the leading minors), its info the series names, its
        plan the step. Without it (and without ``facts``) only the scalar streams are sent.
    options
        :class:`SinkOptions` (stride, identifiers, rates, flush times).
    facts
        :class:`~fuzzy_mujoco.viz.rrd_facts.RecordingFacts` instead of ``experiment`` (the writer child's:
        the plant's G then comes with the rows as ``plant_G``); None: :func:`facts_of` the experiment.
    """

    def __init__(
        self,
        mode: str,
        path: str | Path | None = None,
        url: str | None = None,
        experiment: Any = None,
        options: SinkOptions | None = None,
        facts: RecordingFacts | None = None,
    ):
        import rerun as rr

        opts = options or SinkOptions()
        self.flush_timeout = opts.flush_timeout
        self.rr = rr
        self.every = max(1, int(opts.every))
        self.experiment = experiment
        self.facts = facts if facts is not None else facts_of(experiment)
        timestep = opts.timestep if opts.timestep is not None else self.facts.timestep
        self.frame_every = stride(opts.fps, timestep)
        self.plant_every = stride(opts.plant_rate, timestep)
        self.rec = rr.RecordingStream(opts.application_id, recording_id=opts.recording_id)
        try:
            if mode == "save":
                self.rec.save(str(path))
            elif mode == "spawn":  # our own spawn: the viewer binds 127.0.0.1, not rerun's 0.0.0.0
                from fuzzy_mujoco.viz.viewer import spawn_viewer

                self.rec.connect_grpc(spawn_viewer())
            elif mode == "connect":
                self.rec.connect_grpc(url) if url else self.rec.connect_grpc()
            else:
                raise FuzzyMujocoError(f"--rerun: unknown mode {mode!r}; expected off, save, spawn or connect")
        except FuzzyMujocoError:
            raise
        except Exception as exc:  # the viewer binary or the server may be missing
            raise FuzzyMujocoError(f"--rerun {mode}: cannot start rerun: {exc}") from None
        self.scene: Scene3D | None = None
        self.plant = getattr(experiment, "plant", None)
        if self.frame_every and timestep:  # the plant says which site to trail
            fps = 1.0 / (self.frame_every * timestep)
            if self.facts.model is not None:
                self.scene = Scene3D(self.facts.model, fps=fps, end_site=self.facts.end_site)
            elif self.facts.scene is not None:  # the writer child's: the frames come posed
                self.scene = Scene3D(fps=fps, layout=self.facts.scene)
        poser = self.scene.poser if self.scene is not None else None
        self.selector = RowSelector(self.every, self.frame_every if poser else 0, self.plant_every, poser, self.plant)
        self.flush_seconds = float(opts.flush_seconds)
        self._named: set[str] = set()
        self._started = False
        self._pending: list[tuple[int, int, Batch]] = []
        self._pending_rows = 0
        self._last_send = -math.inf

    # helpers ----------------------------------------------------------------------------------------
    def _names(self, key: str, path: str, prefix: str, width: int, names: list[str] | None = None) -> None:
        if key in self._named:
            return
        if names is None:
            names = [prefix] if width == 1 else [f"{prefix}{i + 1}" for i in range(width)]
        colors = _colors(width, light=key == "yd")
        # MinMax keeps the peaks (u at t = 0) when the viewer aggregates thousands of points per pixel.
        self.rec.log(path, self.rr.SeriesLines(names=names, colors=colors, aggregation_policy="MinMax"), static=True)
        self._named.add(key)

    def _start(self, batch: Batch) -> None:
        """First data: the blueprint (now that the diagnostics are known) and the static geometry."""
        self._started = True
        values = batch.scalars.values
        p = int(values["e"].shape[1]) if "e" in values else 1
        plant_name = self.facts.plant_name
        extra = tuple(
            stream_of(k)[0]
            for k in values
            if (stream_of(k)[0].startswith("/adaptation/") and k != "theta_norm") or k == "zeta_dot"
        )
        try:
            self.rec.send_blueprint(
                build_blueprint(
                    p,
                    nussbaum="zeta" in values and "N" in values,
                    scene=self.scene is not None,
                    plant_name=plant_name,
                    extra=extra,
                    labels=self.facts.labels,
                    camera=self.facts.camera,
                )
            )
        except Exception as exc:  # a viewer that went away must not end the run
            raise FuzzyMujocoError(f"rerun: cannot send the blueprint: {exc}") from None
        if self.scene is not None:
            self.scene.log_static(self.rec)
        if self.facts.diagnostics:
            self.rec.log(
                "/plant/D",
                self.rr.SeriesLines(names=[f"D{i + 1}{i + 1}" for i in range(p)], colors=_colors(p)),
                static=True,
            )
            self.rec.log(
                "/plant/minors",
                self.rr.SeriesLines(names=[f"Δ{i + 1}" for i in range(p)], colors=_colors(p)),
                static=True,
            )

    # the sink protocol ------------------------------------------------------------------------------
    def write(self, buf: Mapping[str, Any], lo: int, hi: int) -> None:
        """Take rows [lo, hi) (``buf[key][lo:hi]``); send what is pending at most every ``flush_seconds``.

        The rows sent (every k-th step, the 3D frames posed, the plant's G: :class:`RowSelector`) are
        chosen and copied now; the first go out at once (a live viewer shows the layout and the start of
        the run); later ones are coalesced until ``flush_seconds`` of wall time have passed since the
        last send (or :data:`MAX_PENDING_ROWS` rows are held), so a fast engine pays the per-call
        overhead of a few large batches rather than of one per chunk, in bounded memory. :meth:`close`
        sends the rest. ``buf`` need hold rows [lo, hi) only during this call (the engine's chunk rows).
        """
        self.write_batch(self.selector.select(buf, lo, hi), lo, hi)

    def write_batch(self, batch: Batch, lo: int, hi: int) -> None:
        """Take the :class:`Batch` of rows [lo, hi) (chosen elsewhere: the writer child's); as :meth:`write`."""
        if not self._started:
            self._start(batch)
        if hi <= lo:
            return
        self._pending.append((lo, hi, batch))
        self._pending_rows += hi - lo
        now = time.monotonic()
        if now - self._last_send >= self.flush_seconds or self._pending_rows >= MAX_PENDING_ROWS:
            self._flush_pending()
            self._last_send = now

    def _flush_pending(self) -> None:
        if not self._pending:
            return
        lo, hi = self._pending[0][0], self._pending[-1][1]
        batch = concat([b for _, _, b in self._pending])
        self._pending, self._pending_rows = [], 0
        self._send(batch, lo, hi)

    def _send(self, batch: Batch, lo: int, hi: int) -> None:
        """Send the batch of rows [lo, hi): scalars every k-th step, the 3D scene and the plant's D at their rates."""
        rr = self.rr
        sc = batch.scalars
        if sc.steps.size:
            indexes = [rr.TimeColumn("sim_time", duration=sc.t), rr.TimeColumn("step", sequence=sc.steps)]
            for key, vals in sc.values.items():
                path, prefix = stream_of(key)
                self._names(key, path, prefix, vals.shape[1])
                self.rec.send_columns(path, indexes=indexes, columns=rr.Scalars.columns(scalars=vals))
        fr = batch.frames
        if self.scene is not None and fr is not None and fr.steps.size:
            indexes = [rr.TimeColumn("sim_time", duration=fr.t), rr.TimeColumn("step", sequence=fr.steps)]
            for which in ("actual", "desired"):
                if f"{which}.starts" in fr.values:
                    self.scene.send(self.rec, indexes, poses_of(fr, which), which)
        pl = batch.plant
        if self.facts.diagnostics and pl is not None and pl.steps.size:
            D, minors = diagnostics_of(pl.values["G"])
            if minors is not None:
                indexes = [rr.TimeColumn("sim_time", duration=pl.t), rr.TimeColumn("step", sequence=pl.steps)]
                self.rec.send_columns("/plant/D", indexes=indexes, columns=rr.Scalars.columns(scalars=D))
                self.rec.send_columns("/plant/minors", indexes=indexes, columns=rr.Scalars.columns(scalars=minors))

    def close(self) -> None:
        """Send the pending rows, flush everything and finish the file, so that it reads back whole."""
        self._flush_pending()
        if not self._started:  # no row was ever recorded: still store a layout
            try:
                self.rec.send_blueprint(build_blueprint(1, nussbaum=False, scene=False))
            except Exception:  # nosec B110  # an older viewer without blueprints still gets the data
                pass
        try:
            if self.flush_timeout is None:
                self.rec.flush()
            else:
                self.rec.flush(timeout_sec=self.flush_timeout)
            self.rec.disconnect()
        except Exception as exc:  # e.g. "gRPC has been unable to connect": one line, never a traceback
            raise FuzzyMujocoError(f"the rerun viewer did not take the recording: {str(exc).splitlines()[0]}") from None
