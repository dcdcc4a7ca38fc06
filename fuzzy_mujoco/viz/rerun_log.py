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

import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io.chunk_rows import chunk_window
from fuzzy_mujoco.viz.rerun_blueprint import build_blueprint
from fuzzy_mujoco.viz.rerun_scene import FRAME_RATE, TRAIL_SECONDS, Scene3D, _colors  # noqa: F401  (re-exported)

PLANT_RATE = 10.0
"""Samples per second of simulated time of the plant's true D and leading minors (each costs G(x), its
minors and an LDU factorisation, ≈ 0.1 ms; 10 Hz resolves the arm's D and Δ_k(q2) well)."""

MAX_PENDING_ROWS = 50_000
"""Most rows held for one send: the pending rows are copies (the chunk buffers are reused), and this
bound keeps the sink's memory flat however fast the engine is (~10 MB for Example 1's series)."""

FLUSH_SECONDS = 0.25
"""Least wall time between two sends to rerun: a live viewer updates four times a second, and a fast
engine (a 20 s run in 0.2 s) sends a few large batches instead of one per 2000-step chunk."""

# series key → (entity path, per-output series name prefix)
STREAMS: dict[str, tuple[str, str]] = {
    "e": ("/errors/e", "e"),
    "e_dot": ("/errors/e_dot", "ė"),
    "S": ("/errors/S", "S"),
    "y": ("/outputs/y", "y"),
    "yd": ("/outputs/yd", "y_d"),
    "u": ("/control/u", "u"),
    "d": ("/control/d", "d"),
    "theta_norm": ("/adaptation/theta_norm", "‖θ‖"),
    "k0": ("/adaptation/k0", "k0"),
    "n_active": ("/adaptation/n_active", "active rules"),
    "zeta": ("/nussbaum/zeta", "ζ"),
    "N": ("/nussbaum/N", "N(ζ)"),
    "zeta_dot": ("/nussbaum/zeta_dot", "ζ̇"),
}
# Not streamed (``timeseries.npz`` has them): the timeline itself, the state x (y and ė carry it) and v
# (eq. 27); each streamed column costs about 0.1 µs per step, which matters next to a compiled engine.
NOT_STREAMED = ("t", "x", "v")


def minors_and_D(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Leading principal minors Δ_k and the diagonal of D of eq. 57 for a stack of matrices at once.

    The vectorised form of :func:`fuzzy_mujoco.paper.decomposition.leading_principal_minors` and
    :func:`~fuzzy_mujoco.paper.decomposition.sign_pattern_D` (tests hold them equal): ``D_kk = sign(Δ_k/Δ_{k-1})``
    with Δ_0 = 1, and D is NaN from the first minor that is zero by the same tolerance
    (``|Δ_k| <= MINOR_RTOL·‖G‖₂^k``), where Lemma 2 does not apply.

    Parameters
    ----------
    G
        (n, p, p) finite matrices.

    Returns
    -------
    minors, D : np.ndarray
        Both (n, p).
    """
    from fuzzy_mujoco.paper.decomposition import MINOR_RTOL

    G = np.asarray(G, float)
    p = G.shape[-1]
    with np.errstate(divide="ignore", invalid="ignore", over="ignore"):
        minors = np.stack([np.linalg.det(G[:, :k, :k]) for k in range(1, p + 1)], axis=1)
        norm = np.linalg.norm(G, 2, axis=(1, 2))
        scale = norm[:, None] ** np.arange(1, p + 1)
    zero = ~(np.abs(minors) > MINOR_RTOL * scale)  # also NaN
    prev = np.concatenate([np.ones((len(G), 1)), minors[:, :-1]], axis=1)
    D = np.sign(minors) * np.sign(prev)
    D[np.cumsum(zero, axis=1) > 0] = np.nan
    return minors, D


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
        plan the step. Without it only the scalar streams are sent.
    options
        :class:`SinkOptions` (stride, identifiers, rates, flush times).
    """

    def __init__(
        self,
        mode: str,
        path: str | Path | None = None,
        url: str | None = None,
        experiment: Any = None,
        options: SinkOptions | None = None,
    ):
        import rerun as rr

        opts = options or SinkOptions()
        self.flush_timeout = opts.flush_timeout
        self.rr = rr
        self.every = max(1, int(opts.every))
        self.experiment = experiment
        timestep = opts.timestep
        if timestep is None and experiment is not None:
            timestep = experiment.plan.sim.timestep
        fps, plant_rate = opts.fps, opts.plant_rate
        self.frame_every = max(1, int(round(1.0 / (fps * timestep)))) if timestep else 0
        self.plant_every = max(1, int(round(1.0 / (plant_rate * timestep)))) if timestep else 0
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
        p = getattr(getattr(experiment, "info", None), "p", None)
        model = getattr(self.plant, "model", None)
        if model is not None and self.frame_every and timestep and model.nq == p:
            end_site = getattr(type(self.plant), "END_SITE", None)  # the plant says which site's path to draw
            self.scene = Scene3D(model, fps=1.0 / (self.frame_every * timestep), end_site=end_site)
        self.flush_seconds = float(opts.flush_seconds)
        self._named: set[str] = set()
        self._started = False
        self._pending: list[tuple[int, dict[str, np.ndarray]]] = []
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

    def _streams(self, buf: Mapping[str, Any]) -> list[tuple[str, str, str]]:
        """(key, path, prefix) of every buffer key that is streamed, in a stable order."""
        out = [(k, path, prefix) for k, (path, prefix) in STREAMS.items() if k in buf]
        for k in buf:
            if k not in STREAMS and k not in NOT_STREAMED and np.issubdtype(_dtype(buf[k]), np.number):
                out.append((k, f"/adaptation/{k}", k))
        return out

    def _start(self, buf: Mapping[str, Any]) -> None:
        """First data: the blueprint (now that the diagnostics are known) and the static geometry."""
        self._started = True
        p = int(np.shape(buf["e"])[1]) if "e" in buf else 1
        plant_name = getattr(self.plant, "name", "")
        extra = tuple(
            path
            for k, path, _ in self._streams(buf)
            if (path.startswith("/adaptation/") and k != "theta_norm") or k == "zeta_dot"
        )
        try:
            self.rec.send_blueprint(
                build_blueprint(
                    p,
                    nussbaum="zeta" in buf and "N" in buf,
                    scene=self.scene is not None,
                    plant_name=plant_name,
                    extra=extra,
                )
            )
        except Exception as exc:  # a viewer that went away must not end the run
            raise FuzzyMujocoError(f"rerun: cannot send the blueprint: {exc}") from None
        if self.scene is not None:
            self.scene.log_static(self.rec)
        if self.plant is not None:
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

    def _plant_diagnostics(self, x: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(D diagonal, leading minors), each (n, p), of the true G at the states ``x`` (n, r).

        :func:`minors_and_D` on the stacked ``plant.gain_matrix(x_k)``; rows whose G cannot be
        evaluated (non-finite states near divergence) are NaN. (None, None) if no row can.
        """
        n = x.shape[0]
        Gs, ok = [], np.zeros(n, bool)
        plant: Any = self.plant
        for k in range(n):
            try:
                G = np.asarray(plant.gain_matrix(x[k]), dtype=float)
            except Exception:  # a plugin plant without G, or a state near divergence  # nosec B112  # a plant without G(x) just logs no G for that frame
                continue
            if G.ndim == 2 and G.shape[0] == G.shape[1] and np.all(np.isfinite(G)):
                Gs.append(G)
                ok[k] = True
        if not Gs:
            return None, None
        minors_ok, D_ok = minors_and_D(np.stack(Gs))
        minors, D = np.full((n, minors_ok.shape[1]), np.nan), np.full((n, minors_ok.shape[1]), np.nan)
        minors[ok], D[ok] = minors_ok, D_ok
        return D, minors

    # the sink protocol ------------------------------------------------------------------------------
    def write(self, buf: Mapping[str, Any], lo: int, hi: int) -> None:
        """Take rows [lo, hi) (``buf[key][lo:hi]``); send what is pending at most every ``flush_seconds``.

        The first rows go out at once (a live viewer shows the layout and the start of the run);
        later ones are copied and coalesced until ``flush_seconds`` of wall time have passed since the
        last send (or :data:`MAX_PENDING_ROWS` are held), so a fast engine pays the per-call overhead of
        a few large batches rather than of one per chunk, in bounded memory. :meth:`close` sends the
        rest. ``buf`` need hold rows [lo, hi) only during this call (the engine's chunk rows).
        """
        if not self._started:
            self._start(buf)
        if hi <= lo:
            return
        self._pending.append((lo, {k: np.array(v[lo:hi]) for k, v in buf.items()}))
        self._pending_rows += hi - lo
        now = time.monotonic()
        if now - self._last_send >= self.flush_seconds or self._pending_rows >= MAX_PENDING_ROWS:
            self._flush_pending()
            self._last_send = now

    def _flush_pending(self) -> None:
        if not self._pending:
            return
        lo = self._pending[0][0]
        parts = [rows for _, rows in self._pending]
        rows = {k: np.concatenate([p[k] for p in parts]) if len(parts) > 1 else parts[0][k] for k in parts[0]}
        self._pending, self._pending_rows = [], 0
        self._send(chunk_window(rows, lo), lo, lo + len(rows["t"]))

    def _send(self, buf: Mapping[str, Any], lo: int, hi: int) -> None:
        """Send rows [lo, hi): scalars every k-th step, the 3D scene and the plant's D at their rates."""
        rr = self.rr
        start = lo + (-lo) % self.every
        rows = slice(start, hi, self.every)  # a view of the buffers, no copy
        idx = np.arange(start, hi, self.every)
        if idx.size:
            indexes = [rr.TimeColumn("sim_time", duration=buf["t"][rows]), rr.TimeColumn("step", sequence=idx)]
            for key, path, prefix in self._streams(buf):
                vals = np.asarray(buf[key][rows], float).reshape(len(idx), -1)
                self._names(key, path, prefix, vals.shape[1])
                self.rec.send_columns(path, indexes=indexes, columns=rr.Scalars.columns(scalars=vals))
        if self.scene is not None and "y" in buf:
            frames = np.arange(lo + (-lo) % self.frame_every, hi, self.frame_every)
            if frames.size:
                indexes = [rr.TimeColumn("sim_time", duration=buf["t"][frames]), rr.TimeColumn("step", sequence=frames)]
                self.scene.send(self.rec, indexes, buf["y"][frames], "actual")
                if "yd" in buf:
                    self.scene.send(self.rec, indexes, buf["yd"][frames], "desired")
        if self.plant is not None and self.plant_every and "x" in buf:
            prows = np.arange(lo + (-lo) % self.plant_every, hi, self.plant_every)
            if prows.size:
                D, minors = self._plant_diagnostics(buf["x"][prows])
                if minors is not None:
                    indexes = [
                        rr.TimeColumn("sim_time", duration=buf["t"][prows]),
                        rr.TimeColumn("step", sequence=prows),
                    ]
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


def _dtype(v: Any) -> np.dtype:
    return v.dtype if hasattr(v, "dtype") else np.asarray(v).dtype
