"""The 3D view of a run for rerun: the MJCF geometry at q = y, a ghost at q = y_d, the end point's trail.

Built from the compiled model (geom types, sizes and poses from ``mj_kinematics`` on a private MjData);
:mod:`fuzzy_mujoco.viz.rerun_log` streams it.
"""

from __future__ import annotations

from typing import Any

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


class Scene3D:
    """The compiled MuJoCo model drawn in rerun: each geom and joint in world coordinates, per frame.

    The shapes are read once from the compiled model (``geom_type``, ``geom_size``, ``geom_rgba``;
    a capsule given by ``fromto`` is compiled into a centre ``geom_pos``, an orientation ``geom_quat``
    and a half-length ``geom_size[1]`` in its body's frame) and logged static: lengths, radii, sizes
    and colours. Each frame sets ``qpos`` on a private ``MjData`` (the run's is never touched), calls
    ``mj_kinematics`` and sends the world poses (``geom_xpos``, ``geom_xmat``) of the geoms of every
    moving body as columns of the same archetype, and the joint anchors (``xanchor``) as points; once
    for q = y and once for the translucent ghost at q = y_d. The world body's geoms (the academic
    plant's rails) are static. The ``end_site`` (the plant's ``END_SITE``), if the model has one, leaves
    a trail of the last :data:`TRAIL_SECONDS`.

    World-frame poses rather than a ``Transform3D`` per body: the viewer resolves transforms
    asynchronously, and a screenshot of a long recording could catch the links at the identity.

    Parameters
    ----------
    model
        The compiled ``MjModel``; the outputs must be its joint positions (``model.nq`` = p), as
        for both plants here.
    fps
        Frames per second of simulated time.
    end_site
        The name of the site whose path is drawn (the plant's ``END_SITE``); None: no trail.
    """

    ROOT = "/scene"

    def __init__(self, model: Any, fps: float = FRAME_RATE, end_site: str | None = "end_point"):
        import mujoco

        self.mj = mujoco
        self.model = model
        self.data = mujoco.MjData(model)
        self.fps = float(fps)
        gt = mujoco.mjtGeom
        self.kinds = {
            int(gt.mjGEOM_CAPSULE): "capsule",
            int(gt.mjGEOM_CYLINDER): "cylinder",
            int(gt.mjGEOM_BOX): "box",
            int(gt.mjGEOM_SPHERE): "sphere",
            int(gt.mjGEOM_ELLIPSOID): "ellipsoid",
        }  # planes, meshes, height fields: not drawn
        self.moving = [
            g for g in range(model.ngeom) if int(model.geom_bodyid[g]) != 0 and int(model.geom_type[g]) in self.kinds
        ]
        site = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, end_site) if end_site else -1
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

        m = self.model
        rec.log(self.ROOT, rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        for g in range(m.ngeom):
            if int(m.geom_bodyid[g]) == 0 and int(m.geom_type[g]) in self.kinds:
                rec.log(
                    f"{self.ROOT}/world/{m.geom(g).name or f'geom{g}'}",
                    self._shape(rr, g, _rgba255(m.geom_rgba[g]), pose=True),
                    static=True,
                )
        for g in self.moving:
            looks = (("actual", _rgba255(m.geom_rgba[g]), 1.0), ("desired", GHOST_RGBA, GHOST_SCALE))
            for which, color, scale in looks:
                rec.log(self.geom_path(g, which), self._shape(rr, g, color, pose=False, scale=scale), static=True)
        for j in range(m.njnt):
            for which, color, scale in (("actual", (230, 230, 230), 1.0), ("desired", GHOST_RGBA, GHOST_SCALE)):
                rec.log(
                    self.joint_path(j, which),
                    rr.Points3D.from_fields(radii=[0.06 * scale], colors=[color]),
                    static=True,
                )
        if self.site is not None:
            for which, color in (("actual", TRAIL_COLOR), ("desired", TRAIL_DESIRED_COLOR)):
                rec.log(
                    f"{self.ROOT}/trail/{which}",
                    rr.LineStrips3D.from_fields(colors=[color], radii=[TRAIL_RADII[which]]),
                    static=True,
                )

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
                cls: Any = {"cylinder": rr.Cylinders3D, "box": rr.Boxes3D}.get(kind, rr.Ellipsoids3D)
                cols = cls.columns(centers=pos[:, i], quaternions=q_xyzw)
            rec.send_columns(self.geom_path(g, which), indexes=indexes, columns=cols)
        for j in range(m.njnt):
            rec.send_columns(
                self.joint_path(j, which), indexes=indexes, columns=rr.Points3D.columns(positions=anchors[:, j])
            )
        if ends is not None:
            # One segment per frame, from the previous frame's end point to this one's; the 3D view shows
            # the segments of the last TRAIL_SECONDS (a visible-time-range override), i.e. the trail.
            pts = ends + [0.0, 0.0, TRAIL_Z[which]]
            prev = self._last_end.get(which, pts[0])
            starts = np.vstack([prev[None, :], pts[:-1]])
            self._last_end[which] = pts[-1]
            rec.send_columns(
                f"{self.ROOT}/trail/{which}",
                indexes=indexes,
                columns=rr.LineStrips3D.columns(strips=np.stack([starts, pts], axis=1)),
            )


# -------------------------------------------------------------------------------------- blueprint
