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
``/scene/trail/actual``                 the last :data:`TRAIL_SECONDS` of the ``end_point`` site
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
from typing import Any, Mapping

import numpy as np

from .errors import FuzzyMujocoError

FRAME_RATE = 30.0
"""Frames per second of simulated time for the 3D scene and the plant's D and leading minors."""

PLANT_RATE = 10.0
"""Samples per second of simulated time of the plant's true D and leading minors (each costs G(x), its
minors and an LDU factorisation, ≈ 0.1 ms; 10 Hz resolves the arm's D and Δ_k(q2) well)."""

FLUSH_SECONDS = 0.25
"""Least wall time between two sends to rerun: a live viewer updates four times a second, and a fast
engine (a 20 s run in 0.2 s) sends a few large batches instead of one per 2000-step chunk."""

TRAIL_SECONDS = 4.0
"""Length of the end point's trail (s of simulated time)."""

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

# Colours: output 1 blue, output 2 orange (then matplotlib's cycle); in panels (a), (b): e blue, ė red.
PALETTE = [(31, 119, 180), (255, 127, 14), (44, 160, 44), (214, 39, 40), (148, 103, 189), (140, 86, 75)]
E_COLOR, E_DOT_COLOR = (31, 119, 180), (214, 39, 40)
GHOST_RGBA = (60, 200, 90, 70)
GHOST_SCALE = 1.6  # the ghost's radii and half-sizes, × the model's: a sheath around the arm, no z-fighting
# The actual trail: a thin red line just above the plane; the desired one: a wide translucent green band below,
# so that good tracking reads as a red line inside a green band.
TRAIL_COLOR, TRAIL_DESIRED_COLOR = (230, 60, 60), (60, 200, 90, 120)
TRAIL_RADII = {"actual": 0.008, "desired": 0.025}
TRAIL_Z = {"actual": 0.01, "desired": -0.01}
# Initial 3D camera per plant: (eye position, look target), m. The arm reaches 2 m around the shoulder.
CAMERAS = {"arm": ([0.0, -2.4, 4.6], [0.0, 0.2, 0.0]), "academic": ([0.0, -1.3, 2.0], [0.0, 0.0, 0.0])}


def _colors(width: int, light: bool = False) -> list[tuple[int, int, int]]:
    """One colour per series; ``light`` mixes them with white (y_d beside y)."""
    cols = [PALETTE[i % len(PALETTE)] for i in range(width)]
    return [tuple((c + 2 * 255) // 3 for c in col) for col in cols] if light else cols


# --------------------------------------------------------------------------------------------- 3D
def _quat_xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions are (w, x, y, z); rerun's are (x, y, z, w)."""
    q = np.asarray(q_wxyz, float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _rgba255(rgba: np.ndarray) -> tuple[int, ...]:
    return tuple(int(round(255 * c)) for c in rgba)


class Scene3D:
    """The compiled MuJoCo model drawn in rerun: each geom and joint in world coordinates, per frame.

    The shapes are read once from the compiled model (``geom_type``, ``geom_size``, ``geom_rgba``;
    a capsule given by ``fromto`` is compiled into a centre ``geom_pos``, an orientation ``geom_quat``
    and a half-length ``geom_size[1]`` in its body's frame) and logged static: lengths, radii, sizes
    and colours. Each frame sets ``qpos`` on a private ``MjData`` (the run's is never touched), calls
    ``mj_kinematics`` and sends the world poses (``geom_xpos``, ``geom_xmat``) of the geoms of every
    moving body as columns of the same archetype, and the joint anchors (``xanchor``) as points; once
    for q = y and once for the translucent ghost at q = y_d. The world body's geoms (the academic
    plant's rails) are static. The ``end_point`` site, if the model has one, leaves a trail of the
    last :data:`TRAIL_SECONDS`.

    World-frame poses rather than a ``Transform3D`` per body: the viewer resolves transforms
    asynchronously, and a screenshot of a long recording could catch the links at the identity.

    Parameters
    ----------
    model
        The compiled ``MjModel``; the outputs must be its joint positions (``model.nq`` = p), as
        for both plants here.
    fps
        Frames per second of simulated time.
    """

    ROOT = "/scene"

    def __init__(self, model: Any, fps: float = FRAME_RATE):
        import mujoco

        self.mj = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        self.fps = float(fps)
        gt = mujoco.mjtGeom
        self.kinds = {int(gt.mjGEOM_CAPSULE): "capsule", int(gt.mjGEOM_CYLINDER): "cylinder",
                      int(gt.mjGEOM_BOX): "box", int(gt.mjGEOM_SPHERE): "sphere",
                      int(gt.mjGEOM_ELLIPSOID): "ellipsoid"}  # planes, meshes, height fields: not drawn
        self.moving = [g for g in range(model.ngeom)
                       if int(model.geom_bodyid[g]) != 0 and int(model.geom_type[g]) in self.kinds]
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "end_point")
        self.site = site if site >= 0 else None
        self._last_end: dict[str, np.ndarray] = {}

    def _body(self, b: int) -> str:
        return self.model.body(b).name or f"body{b}"

    def geom_path(self, g: int, which: str) -> str:
        m = self.model
        return f"{self.ROOT}/{which}/{self._body(int(m.geom_bodyid[g]))}/{m.geom(g).name or f'geom{g}'}"

    def joint_path(self, j: int, which: str) -> str:
        m = self.model
        return f"{self.ROOT}/{which}/{self._body(int(m.jnt_bodyid[j]))}/joint_{m.joint(j).name or f'joint{j}'}"

    # static ---------------------------------------------------------------------------------------
    def _shape(self, rr: Any, g: int, color: tuple[int, ...], pose: bool, scale: float = 1.0) -> Any:
        """The archetype of geom g: its shape and colour, and (``pose``) its pose in ``geom_pos``/``geom_quat``.

        ``scale`` thickens it (radii and half-sizes; a capsule's or cylinder's length is kept).
        """
        m = self.model
        kind, size = self.kinds[int(m.geom_type[g])], m.geom_size[g].copy()
        if kind in ("capsule", "cylinder"):
            size[0] *= scale
        else:
            size *= scale
        extra: dict[str, Any] = {}
        if pose:
            pos, quat = m.geom_pos[g], m.geom_quat[g]
            extra = {"quaternions": [_quat_xyzw(quat)]}
            if kind == "capsule":
                axis = np.empty(3)
                self.mj.mju_rotVecQuat(axis, np.array([0.0, 0.0, float(size[1])]), quat)
                extra["translations"] = [pos - axis]
            else:
                extra["centers"] = [pos]
        if kind == "capsule":  # rerun's capsule runs from its translation to +z·length
            return rr.Capsules3D.from_fields(lengths=[2 * size[1]], radii=[size[0]], colors=[color],
                                             fill_mode="solid", **extra)
        if kind == "cylinder":
            return rr.Cylinders3D.from_fields(lengths=[2 * size[1]], radii=[size[0]], colors=[color],
                                              fill_mode="solid", **extra)
        half = [size[0]] * 3 if kind == "sphere" else size
        cls = rr.Boxes3D if kind == "box" else rr.Ellipsoids3D
        return cls.from_fields(half_sizes=[half], colors=[color], fill_mode="solid", **extra)

    def log_static(self, rec: Any) -> None:
        """Log what does not move: world geoms whole; shapes, sizes and colours of the others."""
        import rerun as rr

        m = self.model
        rec.log(self.ROOT, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for g in range(m.ngeom):
            if int(m.geom_bodyid[g]) == 0 and int(m.geom_type[g]) in self.kinds:
                rec.log(f"{self.ROOT}/world/{m.geom(g).name or f'geom{g}'}",
                        self._shape(rr, g, _rgba255(m.geom_rgba[g]), pose=True), static=True)
        for g in self.moving:
            looks = (("actual", _rgba255(m.geom_rgba[g]), 1.0), ("desired", GHOST_RGBA, GHOST_SCALE))
            for which, color, scale in looks:
                rec.log(self.geom_path(g, which), self._shape(rr, g, color, pose=False, scale=scale), static=True)
        for j in range(m.njnt):
            for which, color, scale in (("actual", (230, 230, 230), 1.0), ("desired", GHOST_RGBA, GHOST_SCALE)):
                rec.log(self.joint_path(j, which), rr.Points3D.from_fields(radii=[0.06 * scale], colors=[color]),
                        static=True)
        if self.site is not None:
            for which, color in (("actual", TRAIL_COLOR), ("desired", TRAIL_DESIRED_COLOR)):
                rec.log(f"{self.ROOT}/trail/{which}",
                        rr.LineStrips3D.from_fields(colors=[color], radii=[TRAIL_RADII[which]]), static=True)

    # frames ---------------------------------------------------------------------------------------
    def poses(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray | None]:
        """World poses for each row of ``q`` (n, nq).

        Returns
        -------
        (geom positions (n, ng, 3), geom quaternions wxyz (n, ng, 4), geom z axes (n, ng, 3), joint
        anchors (n, njnt, 3), end point (n, 3) or None), geoms in the order of ``self.moving``.
        """
        m, d, mj = self.model, self.data, self.mj
        n, ng = q.shape[0], len(self.moving)
        pos, quat, zaxis = np.empty((n, ng, 3)), np.empty((n, ng, 4)), np.empty((n, ng, 3))
        anchors = np.empty((n, m.njnt, 3))
        ends = np.empty((n, 3)) if self.site is not None else None
        ids = self.moving
        for k in range(n):
            d.qpos[:] = q[k]
            mj.mj_kinematics(m, d)
            pos[k] = d.geom_xpos[ids]
            zaxis[k] = d.geom_xmat[ids][:, 2::3]  # the third column of each row-major 3x3
            for i, g in enumerate(ids):
                mj.mju_mat2Quat(quat[k, i], d.geom_xmat[g])
            anchors[k] = d.xanchor
            if ends is not None:
                ends[k] = d.site_xpos[self.site]
        return pos, quat, zaxis, anchors, ends

    def send(self, rec: Any, indexes: list, q: np.ndarray, which: str) -> None:
        """Send ``len(q)`` frames (``q`` of shape (n, nq)) for ``which`` = actual | desired."""
        import rerun as rr

        m = self.model
        pos, quat, zaxis, anchors, ends = self.poses(np.asarray(q, float))
        for i, g in enumerate(self.moving):
            kind = self.kinds[int(m.geom_type[g])]
            q_xyzw = _quat_xyzw(quat[:, i])
            if kind == "capsule":
                start = pos[:, i] - float(m.geom_size[g][1]) * zaxis[:, i]  # rerun's capsule runs along +z
                cols = rr.Capsules3D.columns(translations=start, quaternions=q_xyzw)
            else:
                cls = {"cylinder": rr.Cylinders3D, "box": rr.Boxes3D}.get(kind, rr.Ellipsoids3D)
                cols = cls.columns(centers=pos[:, i], quaternions=q_xyzw)
            rec.send_columns(self.geom_path(g, which), indexes=indexes, columns=cols)
        for j in range(m.njnt):
            rec.send_columns(self.joint_path(j, which), indexes=indexes,
                             columns=rr.Points3D.columns(positions=anchors[:, j]))
        if ends is not None:
            # One segment per frame, from the previous frame's end point to this one's; the 3D view shows
            # the segments of the last TRAIL_SECONDS (a visible-time-range override), i.e. the trail.
            pts = ends + [0.0, 0.0, TRAIL_Z[which]]
            prev = self._last_end.get(which, pts[0])
            starts = np.vstack([prev[None, :], pts[:-1]])
            self._last_end[which] = pts[-1]
            rec.send_columns(f"{self.ROOT}/trail/{which}", indexes=indexes,
                             columns=rr.LineStrips3D.columns(strips=np.stack([starts, pts], axis=1)))


# -------------------------------------------------------------------------------------- blueprint
def _visible(width: int, i: int) -> list[bool]:
    return [j == i for j in range(width)]


def build_blueprint(p: int, *, nussbaum: bool, scene: bool, plant_name: str = "arm",
                    extra: tuple[str, ...] = ()) -> Any:
    """The default layout: the panels of Figs. 2-7 in a grid of two columns, the 3D view beside.

    Parameters
    ----------
    p
        Number of outputs: one error panel per output ((a), (b), ...).
    nussbaum
        Add panels N(ζ) and ζ (Figs. 4 and 7, (e) and (f)).
    scene
        Add the 3D view (and tabs with the other streams below it).
    plant_name
        ``arm`` names the error panels after the links, as the paper does.
    extra
        Paths of further streams, each a tab under the 3D view (e.g. ``/adaptation/k0``).
    """
    import rerun as rr
    import rerun.blueprint as rrb

    letters = "abcdefghijklmnopqrstuvwxyz"
    legend = rrb.PlotLegend(corner="RightTop", visible=True)
    panels = []
    for i in range(p):
        who = f"link {i + 1}" if plant_name == "arm" else f"output {i + 1}"
        panels.append(rrb.TimeSeriesView(
            name=f"({letters[i]}) e{i + 1} and ė{i + 1}, {who}",
            origin="/errors", contents=["/errors/e", "/errors/e_dot"], plot_legend=legend,
            overrides={
                "/errors/e": rr.SeriesLines(visible_series=_visible(p, i), colors=[E_COLOR] * p),
                "/errors/e_dot": rr.SeriesLines(visible_series=_visible(p, i), colors=[E_DOT_COLOR] * p),
            },
        ))
    k = p
    panels.append(rrb.TimeSeriesView(name=f"({letters[k]}) control u", origin="/control",
                                     contents="/control/u", plot_legend=legend))
    panels.append(rrb.TimeSeriesView(name=f"({letters[k + 1]}) ‖θ‖", origin="/adaptation",
                                     contents="/adaptation/theta_norm", plot_legend=legend))
    if nussbaum:
        panels.append(rrb.TimeSeriesView(name=f"({letters[k + 2]}) N(ζ)", origin="/nussbaum",
                                         contents="/nussbaum/N", plot_legend=legend))
        panels.append(rrb.TimeSeriesView(name=f"({letters[k + 3]}) ζ", origin="/nussbaum",
                                         contents="/nussbaum/zeta", plot_legend=legend))
    grid = rrb.Grid(*panels, grid_columns=2, name="Figs. 2-7")
    tabs = [
        rrb.TimeSeriesView(name="y and y_d", origin="/outputs", plot_legend=legend),
        rrb.TimeSeriesView(name="S", origin="/errors", contents="/errors/S", plot_legend=legend),
        rrb.TimeSeriesView(name="disturbance d", origin="/control", contents="/control/d", plot_legend=legend),
        rrb.TimeSeriesView(name="true D and minors", origin="/plant", contents=["/plant/D", "/plant/minors"],
                           plot_legend=legend),
    ]
    titles = {"/nussbaum/zeta_dot": "ζ̇", "/adaptation/k0": "k0",
              "/adaptation/n_active": "active rules"}
    tabs += [rrb.TimeSeriesView(name=titles.get(path, path.rsplit("/", 1)[-1]), origin=path, plot_legend=legend)
             for path in extra]
    side: list[Any] = []
    if scene:
        eye, target = CAMERAS.get(plant_name, CAMERAS["arm"])
        trail_range = rrb.VisibleTimeRanges(timeline="sim_time",
                                            start=rrb.TimeRangeBoundary.cursor_relative(seconds=-TRAIL_SECONDS),
                                            end=rrb.TimeRangeBoundary.cursor_relative(seconds=0.0))
        side.append(rrb.Spatial3DView(
            name="3D: actual (solid) and desired (ghost)", origin=Scene3D.ROOT,
            eye_controls=rrb.EyeControls3D(position=eye, look_target=target, eye_up=[0.0, 0.0, 1.0]),
            overrides={f"{Scene3D.ROOT}/trail/{which}": trail_range for which in ("actual", "desired")},
            line_grid=rrb.LineGrid3D(visible=True),
        ))
    side.append(rrb.Tabs(*tabs))
    right = rrb.Vertical(*side, row_shares=[3, 2] if scene else None)
    return rrb.Blueprint(
        rrb.Horizontal(grid, right, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="sim_time", play_state="following"),
    )


# ------------------------------------------------------------------------------------------- sink
def minors_and_D(G: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Leading principal minors Δ_k and the diagonal of D of eq. 57 for a stack of matrices at once.

    The vectorised form of :func:`fuzzy_mujoco.decomposition.leading_principal_minors` and
    :func:`~fuzzy_mujoco.decomposition.sign_pattern_D` (tests hold them equal): ``D_kk = sign(Δ_k/Δ_{k-1})``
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
    from .decomposition import MINOR_RTOL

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
    every
        Stream every k-th step only (scalar streams).
    application_id, recording_id
        rerun identifiers.
    experiment
        The run's :class:`fuzzy_mujoco.experiment.Experiment`: its compiled model gives the 3D
        scene, its plant the true G(x) (for D and the leading minors), its info the series names.
        Without it only the scalar streams are sent.
    timestep
        Physics step (s), to turn ``fps`` into a stride of rows.
    fps
        Frames per second of simulated time for the 3D scene.
    plant_rate
        Samples per second of simulated time for the plant's D and leading minors.
    flush_seconds
        Least wall time between two sends (:meth:`write`); 0 sends every chunk as it comes.
    """

    def __init__(self, mode: str, path: str | Path | None = None, url: str | None = None, every: int = 1,
                 application_id: str = "fuzzy_mujoco", recording_id: str | None = None,
                 experiment: Any = None, timestep: float | None = None, fps: float = FRAME_RATE,
                 plant_rate: float = PLANT_RATE, flush_seconds: float = FLUSH_SECONDS):
        import rerun as rr

        self.rr = rr
        self.every = max(1, int(every))
        self.experiment = experiment
        if timestep is None and experiment is not None:
            timestep = float(experiment.cfg["sim"]["timestep"])
        self.frame_every = max(1, int(round(1.0 / (fps * timestep)))) if timestep else 0
        self.plant_every = max(1, int(round(1.0 / (plant_rate * timestep)))) if timestep else 0
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        try:
            if mode == "save":
                self.rec.save(str(path))
            elif mode == "spawn":
                self.rec.spawn()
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
        if model is not None and self.frame_every and model.nq == p:
            self.scene = Scene3D(model, fps=1.0 / (self.frame_every * timestep))
        self.flush_seconds = float(flush_seconds)
        self._named: set[str] = set()
        self._started = False
        self._buf: Mapping[str, np.ndarray] | None = None
        self._pending: list[int] | None = None
        self._last_send = -math.inf

    # helpers ----------------------------------------------------------------------------------------
    def _names(self, key: str, path: str, prefix: str, width: int, names: list[str] | None = None) -> None:
        if key in self._named:
            return
        if names is None:
            names = [prefix] if width == 1 else [f"{prefix}{i + 1}" for i in range(width)]
        colors = _colors(width, light=key == "yd")
        # MinMax keeps the peaks (u at t = 0) when the viewer aggregates thousands of points per pixel.
        self.rec.log(path, self.rr.SeriesLines(names=names, colors=colors, aggregation_policy="MinMax"),
                     static=True)
        self._named.add(key)

    def _streams(self, buf: Mapping[str, np.ndarray]) -> list[tuple[str, str, str]]:
        """(key, path, prefix) of every buffer key that is streamed, in a stable order."""
        out = [(k, path, prefix) for k, (path, prefix) in STREAMS.items() if k in buf]
        for k in buf:
            if k not in STREAMS and k not in NOT_STREAMED and np.issubdtype(np.asarray(buf[k]).dtype, np.number):
                out.append((k, f"/adaptation/{k}", k))
        return out

    def _start(self, buf: Mapping[str, np.ndarray]) -> None:
        """First data: the blueprint (now that the diagnostics are known) and the static geometry."""
        self._started = True
        p = int(np.shape(buf["e"])[1]) if "e" in buf else 1
        plant_name = getattr(self.plant, "name", "")
        extra = tuple(path for k, path, _ in self._streams(buf)
                      if (path.startswith("/adaptation/") and k != "theta_norm") or k == "zeta_dot")
        try:
            self.rec.send_blueprint(build_blueprint(p, nussbaum="zeta" in buf and "N" in buf,
                                                    scene=self.scene is not None, plant_name=plant_name,
                                                    extra=extra))
        except Exception as exc:  # a viewer that went away must not end the run
            raise FuzzyMujocoError(f"rerun: cannot send the blueprint: {exc}") from None
        if self.scene is not None:
            self.scene.log_static(self.rec)
        if self.plant is not None:
            self.rec.log("/plant/D", self.rr.SeriesLines(names=[f"D{i + 1}{i + 1}" for i in range(p)],
                                                         colors=_colors(p)), static=True)
            self.rec.log("/plant/minors", self.rr.SeriesLines(names=[f"Δ{i + 1}" for i in range(p)],
                                                              colors=_colors(p)), static=True)

    def _plant_diagnostics(self, x: np.ndarray) -> tuple[np.ndarray | None, np.ndarray | None]:
        """(D diagonal, leading minors), each (n, p), of the true G at the states ``x`` (n, r).

        :func:`minors_and_D` on the stacked ``plant.gain_matrix(x_k)``; rows whose G cannot be
        evaluated (non-finite states near divergence) are NaN. (None, None) if no row can.
        """
        n = x.shape[0]
        Gs, ok = [], np.zeros(n, bool)
        for k in range(n):
            try:
                G = np.asarray(self.plant.gain_matrix(x[k]), float)
            except Exception:  # a plugin plant without G, or a state near divergence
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
    def write(self, buf: Mapping[str, np.ndarray], lo: int, hi: int) -> None:
        """Take rows [lo, hi) of the recorder's buffers; send what is pending at most every ``flush_seconds``.

        The first rows go out at once (a live viewer shows the layout and the start of the run);
        later ones are coalesced until ``flush_seconds`` of wall time have passed since the last send,
        so a fast engine pays the per-call overhead of a few large batches rather than of one per
        runner chunk. :meth:`close` sends the rest. The buffers must keep rows [lo, hi) until then
        (the runner's preallocated per-run arrays do).
        """
        if not self._started:
            self._start(buf)
        self._buf = buf
        if self._pending is None:
            self._pending = [lo, hi]
        else:
            self._pending[1] = hi
        now = time.monotonic()
        if now - self._last_send >= self.flush_seconds:
            self._flush_pending()
            self._last_send = now

    def _flush_pending(self) -> None:
        if self._pending is not None and self._buf is not None:
            lo, hi = self._pending
            self._pending = None
            self._send(self._buf, lo, hi)

    def _send(self, buf: Mapping[str, np.ndarray], lo: int, hi: int) -> None:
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
                indexes = [rr.TimeColumn("sim_time", duration=buf["t"][frames]),
                           rr.TimeColumn("step", sequence=frames)]
                self.scene.send(self.rec, indexes, buf["y"][frames], "actual")
                if "yd" in buf:
                    self.scene.send(self.rec, indexes, buf["yd"][frames], "desired")
        if self.plant is not None and self.plant_every and "x" in buf:
            rows = np.arange(lo + (-lo) % self.plant_every, hi, self.plant_every)
            if rows.size:
                D, minors = self._plant_diagnostics(buf["x"][rows])
                if minors is not None:
                    indexes = [rr.TimeColumn("sim_time", duration=buf["t"][rows]), rr.TimeColumn("step", sequence=rows)]
                    self.rec.send_columns("/plant/D", indexes=indexes, columns=rr.Scalars.columns(scalars=D))
                    self.rec.send_columns("/plant/minors", indexes=indexes,
                                          columns=rr.Scalars.columns(scalars=minors))

    def close(self) -> None:
        """Send the pending rows, flush everything and finish the file, so that it reads back whole."""
        self._flush_pending()
        if not self._started:  # no row was ever recorded: still store a layout
            try:
                self.rec.send_blueprint(build_blueprint(1, nussbaum=False, scene=False))
            except Exception:
                pass
        self.rec.flush()
        self.rec.disconnect()


def make_sink(cfg: Mapping[str, Any], run_dir: Path, experiment: Any, started: Any = None) -> Any:
    """The rerun sink of a run: mode, URL and decimation from ``output.*``; ``run.rrd`` in ``run_dir``.

    ``save`` writes from a child process (:class:`fuzzy_mujoco.rrd_writer.ProcessSink`, which needs the
    resolved ``config.yaml`` in ``run_dir``; ``started`` is one the caller began early); ``spawn`` and
    ``connect`` stream from this process and start here, so a missing viewer or server is reported
    before the run starts.
    """
    from .config import rerun_stride

    out = cfg["output"]
    if out["rerun"] == "save":
        from .rrd_writer import ProcessSink

        return started.attach(run_dir) if started is not None else ProcessSink(run_dir)
    return RerunSink(out["rerun"], path=Path(run_dir) / "run.rrd", url=out["rerun_url"], every=rerun_stride(cfg),
                     recording_id=Path(run_dir).name, experiment=experiment, timestep=float(cfg["sim"]["timestep"]))
