"""The 3D view of a run for rerun: the MJCF geometry at q = y, a ghost at q = y_d, the end point's trail.

Built from the compiled model (geom types, sizes and poses from ``mj_kinematics`` on a private MjData,
:class:`ScenePoser`); :mod:`fuzzy_mujoco.viz.rerun_log` streams it. The model's :class:`SceneLayout` and the
frames' :class:`Poses` are plain data, so the ``run.rrd`` writer child draws the scene without MuJoCo.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

FRAME_RATE = 30.0
"""Frames per second of simulated time for the 3D scene."""

TRAIL_SECONDS = 4.0
"""Length of the end point's trail (s of simulated time)."""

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
DEFAULT_CAMERA = ([0.0, -2.4, 4.6], [0.0, 0.2, 0.0])
"""(eye, target), m, of a plant that declares no ``CAMERA`` (or cannot be loaded here)."""


def plant_camera(plant_name: str) -> tuple[list[float], list[float]]:
    """The initial 3D camera (eye position, look target), m: the plant's ``CAMERA``, else the default."""
    from fuzzy_mujoco.plants.plant import known_plant

    cam = getattr(known_plant(plant_name), "CAMERA", None)
    return (list(cam[0]), list(cam[1])) if cam else DEFAULT_CAMERA


def _colors(width: int, light: bool = False) -> list[tuple[int, int, int]]:
    """One colour per series; ``light`` mixes them with white (y_d beside y)."""
    cols = [PALETTE[i % len(PALETTE)] for i in range(width)]
    if not light:
        return cols
    return [((r + 2 * 255) // 3, (g + 2 * 255) // 3, (b + 2 * 255) // 3) for r, g, b in cols]


# --------------------------------------------------------------------------------------------- 3D
def _quat_xyzw(q_wxyz: np.ndarray) -> np.ndarray:
    """MuJoCo quaternions are (w, x, y, z); rerun's are (x, y, z, w)."""
    q = np.asarray(q_wxyz, float)
    return np.concatenate([q[..., 1:], q[..., :1]], axis=-1)


def _rgba255(rgba: np.ndarray) -> tuple[int, ...]:
    return tuple(int(round(255 * c)) for c in rgba)


class GeomLook(NamedTuple):
    """One drawn geom of the model, as data (no MuJoCo needed to draw it).

    Attributes
    ----------
    path
        ``<body>/<geom>`` below ``/scene/actual`` and ``/scene/desired`` (a moving geom), or the geom's name
        below ``/scene/world``.
    kind
        ``capsule``, ``cylinder``, ``box``, ``sphere`` or ``ellipsoid``.
    size
        MuJoCo's ``geom_size`` (m): radius and half-length, or half-sizes.
    rgba
        Colour, 0-255.
    pose
        A world geom's fixed pose as archetype fields (``quaternions`` and ``translations`` or ``centers``);
        None for a moving geom (its pose comes with each frame).
    """

    path: str
    kind: str
    size: tuple[float, ...]
    rgba: tuple[int, ...]
    pose: dict[str, Any] | None = None


class SceneLayout(NamedTuple):
    """What the 3D view draws, as plain data: :func:`layout_of` reads it from the compiled model in the
    simulating process, and the ``run.rrd`` writer child draws from it without importing MuJoCo."""

    world: tuple[GeomLook, ...] = ()
    moving: tuple[GeomLook, ...] = ()
    joints: tuple[str, ...] = ()
    """``<body>/joint_<joint>`` of each joint (its anchor, as a point)."""
    trail: bool = False
    """The model has the plant's ``END_SITE`` (its path is drawn)."""


class Poses(NamedTuple):
    """World poses of n frames, geoms in the order of :attr:`SceneLayout.moving` (what rerun is sent)."""

    starts: np.ndarray
    """(n, ng, 3): a capsule's start point (rerun's capsule runs from it along its +z), another geom's centre."""
    quats: np.ndarray
    """(n, ng, 4): orientations, quaternions (x, y, z, w)."""
    anchors: np.ndarray
    """(n, njnt, 3): joint anchors."""
    ends: np.ndarray | None
    """(n, 3): the end site (None: the model has none)."""


KINDS = ("capsule", "cylinder", "box", "sphere", "ellipsoid")
"""The geom types drawn (planes, meshes, height fields are not)."""


class ScenePoser:
    """Poses of the compiled model's geoms and joints at given joint positions (MuJoCo, on a private
    ``MjData``: the run's is never touched), and the model's :class:`SceneLayout`.

    Parameters
    ----------
    model
        The compiled ``MjModel``; the outputs must be its joint positions (``model.nq`` = p).
    end_site
        The name of the site whose path is drawn (the plant's ``END_SITE``); None: no trail.
    """

    def __init__(self, model: Any, end_site: str | None = "end_point"):
        import mujoco

        self.mj = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        gt = mujoco.mjtGeom
        types = [gt.mjGEOM_CAPSULE, gt.mjGEOM_CYLINDER, gt.mjGEOM_BOX, gt.mjGEOM_SPHERE, gt.mjGEOM_ELLIPSOID]
        self.kinds = {int(t): k for t, k in zip(types, KINDS)}
        self.moving = [
            g for g in range(model.ngeom) if int(model.geom_bodyid[g]) != 0 and int(model.geom_type[g]) in self.kinds
        ]
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, end_site) if end_site else -1
        self.site = site if site >= 0 else None
        self.half_length = np.array(
            [
                float(model.geom_size[g][1]) if self.kinds[int(model.geom_type[g])] == "capsule" else 0.0
                for g in self.moving
            ]
        )
        self.layout = self._layout()

    def _body(self, b: int) -> str:
        return self.model.body(b).name or f"body{b}"

    def _look(self, g: int, world: bool) -> GeomLook:
        m = self.model
        kind, size = self.kinds[int(m.geom_type[g])], m.geom_size[g]
        name = m.geom(g).name or f"geom{g}"
        pose = None
        if world:
            pos, quat = m.geom_pos[g], m.geom_quat[g]
            pose = {"quaternions": [_quat_xyzw(quat)]}
            if kind == "capsule":
                axis = np.empty(3)
                self.mj.mju_rotVecQuat(axis, np.array([0.0, 0.0, float(size[1])]), quat)
                pose["translations"] = [pos - axis]
            else:
                pose["centers"] = [np.array(pos)]
        path = name if world else f"{self._body(int(m.geom_bodyid[g]))}/{name}"
        return GeomLook(path, kind, tuple(float(v) for v in size), _rgba255(m.geom_rgba[g]), pose)

    def _layout(self) -> SceneLayout:
        m = self.model
        world = tuple(
            self._look(g, True)
            for g in range(m.ngeom)
            if int(m.geom_bodyid[g]) == 0 and int(m.geom_type[g]) in self.kinds
        )
        joints = tuple(
            f"{self._body(int(m.jnt_bodyid[j]))}/joint_{m.joint(j).name or f'joint{j}'}" for j in range(m.njnt)
        )
        moving = tuple(self._look(g, False) for g in self.moving)
        return SceneLayout(world=world, moving=moving, joints=joints, trail=self.site is not None)

    def poses(self, q: np.ndarray) -> Poses:
        """The :class:`Poses` of each row of ``q`` (n, nq): ``mj_kinematics`` per row.

        ~8 µs a row (the 20 s of Example 1: 1200 rows, 10 ms): MjData's arrays are fetched once (each
        attribute access makes a new array object), the orientations converted after the loop."""
        m, d, mj = self.model, self.data, self.mj
        q = np.asarray(q, float)
        n, ng = q.shape[0], len(self.moving)
        ids = np.asarray(self.moving, dtype=np.intp)
        qpos, xpos, xmat, xanchor = d.qpos, d.geom_xpos, d.geom_xmat, d.xanchor
        site_xpos = d.site_xpos
        pos, mat = np.empty((n, ng, 3)), np.empty((n, ng, 9))
        anchors = np.empty((n, m.njnt, 3))
        ends = np.empty((n, 3)) if self.site is not None else None
        kinematics = mj.mj_kinematics
        for k in range(n):
            qpos[:] = q[k]
            kinematics(m, d)
            pos[k] = xpos[ids]
            mat[k] = xmat[ids]
            anchors[k] = xanchor
            if ends is not None:
                ends[k] = site_xpos[self.site]
        quat = np.empty((n, ng, 4))
        for k in range(n):
            for i in range(ng):
                mj.mju_mat2Quat(quat[k, i], mat[k, i])
        zaxis = mat[:, :, 2::3]  # the third column of each row-major 3x3
        starts = pos - self.half_length[None, :, None] * zaxis  # capsules run along +z from their start
        return Poses(starts, _quat_xyzw(quat), anchors, ends)


class Scene3D:
    """The compiled MuJoCo model drawn in rerun: each geom and joint in world coordinates, per frame.

    The shapes are read once from the compiled model (``geom_type``, ``geom_size``, ``geom_rgba``;
    a capsule given by ``fromto`` is compiled into a centre ``geom_pos``, an orientation ``geom_quat``
    and a half-length ``geom_size[1]`` in its body's frame) and logged static: lengths, radii, sizes
    and colours. Each frame's world poses (:class:`ScenePoser`: ``mj_kinematics`` at q, ``geom_xpos``,
    ``geom_xmat``) of the geoms of every moving body are sent as columns of the same archetype, and the
    joint anchors (``xanchor``) as points; once for q = y and once for the translucent ghost at q = y_d.
    The world body's geoms (the academic plant's rails) are static. The ``end_site`` (the plant's
    ``END_SITE``), if the model has one, leaves a trail of the last :data:`TRAIL_SECONDS`.

    World-frame poses rather than a ``Transform3D`` per body: the viewer resolves transforms
    asynchronously, and a screenshot of a long recording could catch the links at the identity.

    Parameters
    ----------
    model
        The compiled ``MjModel`` (the outputs must be its joint positions, ``model.nq`` = p), posed here;
        None: draw ``layout`` from poses computed elsewhere (the ``run.rrd`` writer child's, without MuJoCo).
    fps
        Frames per second of simulated time.
    end_site
        The name of the site whose path is drawn (the plant's ``END_SITE``); None: no trail.
    layout
        The :class:`SceneLayout` when ``model`` is None.
    """

    ROOT = "/scene"

    def __init__(
        self,
        model: Any = None,
        fps: float = FRAME_RATE,
        end_site: str | None = "end_point",
        layout: SceneLayout | None = None,
    ):
        self.poser = ScenePoser(model, end_site) if model is not None else None
        self.site = self.poser.site if self.poser is not None else None
        self.layout = self.poser.layout if self.poser is not None else (layout or SceneLayout())
        self.fps = float(fps)
        self._last_end: dict[str, np.ndarray] = {}

    # static ---------------------------------------------------------------------------------------
    @staticmethod
    def _shape(rr: Any, look: GeomLook, color: tuple[int, ...], pose: bool, scale: float = 1.0) -> Any:
        """The archetype of a geom: its shape and colour, and (``pose``) its fixed world pose.

        ``scale`` thickens it (radii and half-sizes; a capsule's or cylinder's length is kept).
        """
        kind, size = look.kind, np.array(look.size, float)
        if kind in ("capsule", "cylinder"):
            size[0] *= scale
        else:
            size *= scale
        extra: dict[str, Any] = dict(look.pose) if pose and look.pose else {}
        if kind == "capsule":  # rerun's capsule runs from its translation to +z·length
            return rr.Capsules3D.from_fields(
                lengths=[2 * size[1]], radii=[size[0]], colors=[color], fill_mode="solid", **extra
            )
        if kind == "cylinder":
            return rr.Cylinders3D.from_fields(
                lengths=[2 * size[1]], radii=[size[0]], colors=[color], fill_mode="solid", **extra
            )
        half = [size[0]] * 3 if kind == "sphere" else size
        cls = rr.Boxes3D if kind == "box" else rr.Ellipsoids3D
        return cls.from_fields(half_sizes=[half], colors=[color], fill_mode="solid", **extra)

    def log_static(self, rec: Any) -> None:
        """Log what does not move: world geoms whole; shapes, sizes and colours of the others."""
        import rerun as rr

        lay, root = self.layout, self.ROOT
        rec.log(root, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for look in lay.world:
            rec.log(f"{root}/world/{look.path}", self._shape(rr, look, look.rgba, pose=True), static=True)
        for look in lay.moving:
            for which, color, scale in (("actual", look.rgba, 1.0), ("desired", GHOST_RGBA, GHOST_SCALE)):
                rec.log(
                    f"{root}/{which}/{look.path}", self._shape(rr, look, color, pose=False, scale=scale), static=True
                )
        for joint in lay.joints:
            for which, color, scale in (("actual", (230, 230, 230), 1.0), ("desired", GHOST_RGBA, GHOST_SCALE)):
                rec.log(
                    f"{root}/{which}/{joint}",
                    rr.Points3D.from_fields(radii=[0.06 * scale], colors=[color]),
                    static=True,
                )
        if lay.trail:
            for which, color in (("actual", TRAIL_COLOR), ("desired", TRAIL_DESIRED_COLOR)):
                rec.log(
                    f"{root}/trail/{which}",
                    rr.LineStrips3D.from_fields(colors=[color], radii=[TRAIL_RADII[which]]),
                    static=True,
                )

    # frames ---------------------------------------------------------------------------------------
    def send(self, rec: Any, indexes: list, poses: Poses | np.ndarray, which: str) -> None:
        """Send the frames of ``poses`` (or of joint positions q (n, nq), posed here) for ``which`` =
        actual | desired."""
        import rerun as rr

        if not isinstance(poses, Poses):
            if self.poser is None:
                raise TypeError("this scene has no model to pose joint positions: pass Poses")
            poses = self.poser.poses(poses)
        root = self.ROOT
        for i, look in enumerate(self.layout.moving):
            if look.kind == "capsule":
                cols = rr.Capsules3D.columns(translations=poses.starts[:, i], quaternions=poses.quats[:, i])
            else:
                cls: Any = {"cylinder": rr.Cylinders3D, "box": rr.Boxes3D}.get(look.kind, rr.Ellipsoids3D)
                cols = cls.columns(centers=poses.starts[:, i], quaternions=poses.quats[:, i])
            rec.send_columns(f"{root}/{which}/{look.path}", indexes=indexes, columns=cols)
        for j, joint in enumerate(self.layout.joints):
            rec.send_columns(
                f"{root}/{which}/{joint}", indexes=indexes, columns=rr.Points3D.columns(positions=poses.anchors[:, j])
            )
        if poses.ends is not None and self.layout.trail:
            # One segment per frame, from the previous frame's end point to this one's; the 3D view shows
            # the segments of the last TRAIL_SECONDS (a visible-time-range override), i.e. the trail.
            pts = poses.ends + [0.0, 0.0, TRAIL_Z[which]]
            prev = self._last_end.get(which, pts[0])
            starts = np.vstack([prev[None, :], pts[:-1]])
            self._last_end[which] = pts[-1]
            rec.send_columns(
                f"{root}/trail/{which}",
                indexes=indexes,
                columns=rr.LineStrips3D.columns(strips=np.stack([starts, pts], axis=1)),
            )


# -------------------------------------------------------------------------------------- blueprint
