"""The rows a recording is sent, chosen from a chunk: every k-th step of the scalar streams, the 3D
scene's frames (posed) and the plant's true G at their own rates.

:class:`RowSelector` turns a sink's ``write(buf, lo, hi)`` rows into a :class:`Batch`, which is all that
:class:`~fuzzy_mujoco.viz.rerun_log.RerunSink` sends. In the simulating process it runs for a live viewer
(``spawn``, ``connect``), and for ``--rerun save`` it runs in the parent
(:class:`~fuzzy_mujoco.viz.rrd_writer.ProcessSink`): the writer child is piped the batches only (with
``output.rerun_every: 5``, a fifth of the rows of a 20 s run at 0.2 ms), and needs neither MuJoCo (the
frames come posed) nor the plant (G comes evaluated).
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any, NamedTuple

import numpy as np

from fuzzy_mujoco.viz.rerun_scene import Poses, ScenePoser
from fuzzy_mujoco.viz.rrd_facts import PLANT_G, gains, stride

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
NOT_STREAMED = ("t", "x", "v", PLANT_G)


def stream_of(key: str) -> tuple[str, str]:
    """(entity path, series name prefix) of a streamed key: :data:`STREAMS`, else ``/adaptation/<key>``."""
    return STREAMS.get(key, (f"/adaptation/{key}", key))


class Part(NamedTuple):
    """Rows of one rate: their steps, their simulated times (s) and values (key → (n, ...))."""

    steps: np.ndarray
    t: np.ndarray
    values: dict[str, np.ndarray]


class Batch(NamedTuple):
    """What a recording is sent of rows [lo, hi): scalar streams, 3D frames, the plant's G."""

    scalars: Part
    """Every k-th step; values: each streamed key's (n, width) floats, in a stable order."""
    frames: Part | None = None
    """The scene's frames; values: ``actual.<field>`` and ``desired.<field>`` of :class:`Poses`."""
    plant: Part | None = None
    """The plant-diagnostic rows; values: ``G`` (n, p, p), NaN where G cannot be evaluated."""

    @property
    def rows(self) -> int:
        """Rows of the scalar streams (a bound on what a sink holds)."""
        return len(self.scalars.steps)


def poses_of(part: Part, which: str) -> Poses:
    """The :class:`Poses` of ``which`` (actual | desired) in a frames part."""
    v = part.values
    return Poses(v[f"{which}.starts"], v[f"{which}.quats"], v[f"{which}.anchors"], v.get(f"{which}.ends"))


def concat(batches: list[Batch]) -> Batch:
    """One batch of consecutive ones (a sink's pending sends)."""
    if len(batches) == 1:
        return batches[0]

    def join(parts: list[Part | None]) -> Part | None:
        ps = [p for p in parts if p is not None]
        if not ps:
            return None
        return Part(
            np.concatenate([p.steps for p in ps]),
            np.concatenate([p.t for p in ps]),
            {k: np.concatenate([p.values[k] for p in ps]) for k in ps[0].values},
        )

    scalars = join([b.scalars for b in batches])
    return Batch(scalars, join([b.frames for b in batches]), join([b.plant for b in batches]))  # type: ignore[arg-type]


def _dtype(v: Any) -> np.dtype:
    return v.dtype if hasattr(v, "dtype") else np.asarray(v).dtype


def streamed(buf: Mapping[str, Any]) -> list[str]:
    """The keys of ``buf`` that are streamed, in a stable order (:data:`STREAMS`' first, then the
    controller's other numeric diagnostics)."""
    keys = [k for k in STREAMS if k in buf]
    keys += [k for k in buf if k not in STREAMS and k not in NOT_STREAMED and np.issubdtype(_dtype(buf[k]), np.number)]
    return keys


class RowSelector:
    """Chooses and copies the rows a recording is sent (:class:`Batch`), from a chunk's rows.

    Parameters
    ----------
    every
        Scalar streams: every k-th step (``output.rerun_every``).
    frame_every, plant_every
        Steps between two 3D frames and between two plant-diagnostic rows (0: none).
    poser
        Poses the frames (None: no scene).
    plant
        The plant whose G(x) is evaluated at the plant-diagnostic rows (None: the rows' ``plant_G``, if any).
    """

    def __init__(self, every: int, frame_every: int, plant_every: int, poser: ScenePoser | None, plant: Any):
        self.every, self.frame_every, self.plant_every = max(1, int(every)), frame_every, plant_every
        self.poser, self.plant = poser, plant

    @classmethod
    def of(cls, options: Any, timestep: float | None, poser: ScenePoser | None, plant: Any) -> RowSelector:
        """The selector of a sink's :class:`~fuzzy_mujoco.viz.rerun_log.SinkOptions` and physics step (s)."""
        frames = stride(options.fps, timestep) if poser is not None else 0
        return cls(options.every, frames, stride(options.plant_rate, timestep), poser, plant)

    @staticmethod
    def _steps(lo: int, hi: int, every: int) -> np.ndarray:
        return np.arange(lo + (-lo) % every, hi, every)

    def select(self, buf: Mapping[str, Any], lo: int, hi: int) -> Batch:
        """The :class:`Batch` of rows [lo, hi) of ``buf`` (``buf[key][steps]``, valid during the call)."""
        idx = self._steps(lo, hi, self.every)
        rows = slice(lo + (-lo) % self.every, hi, self.every)  # a strided view of the chunk: one copy per key
        values = {}
        for key in streamed(buf):
            v = np.array(buf[key][rows], float)
            values[key] = v.reshape(len(idx), int(np.prod(v.shape[1:], dtype=int)))
        t = buf["t"]
        batch = Batch(Part(idx, np.array(t[rows], float), values))
        if self.poser is not None and self.frame_every and "y" in buf:
            frames = self._steps(lo, hi, self.frame_every)
            if frames.size:
                poses = {"actual": self.poser.poses(buf["y"][frames])}
                if "yd" in buf:
                    poses["desired"] = self.poser.poses(buf["yd"][frames])
                fvals = {f"{w}.{f}": a for w, p in poses.items() for f, a in p._asdict().items() if a is not None}
                batch = batch._replace(frames=Part(frames, np.asarray(t[frames], float), fvals))
        has_g = PLANT_G in buf or (self.plant is not None and "x" in buf)
        if self.plant_every and has_g:
            prows = self._steps(lo, hi, self.plant_every)
            if prows.size:
                G: np.ndarray | None
                if PLANT_G in buf:
                    G = np.asarray(buf[PLANT_G][prows], float)
                else:
                    G = gains(self.plant, np.asarray(buf["x"][prows]))
                if G is not None:
                    batch = batch._replace(plant=Part(prows, np.asarray(t[prows], float), {"G": G}))
        return batch
