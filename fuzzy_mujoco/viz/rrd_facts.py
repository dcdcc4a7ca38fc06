"""What a recording needs to know of a run, apart from its rows: the few facts the ``run.rrd`` writer
child gets from its parent instead of rebuilding the experiment.

:func:`facts_of` reads them from the parent's :class:`~fuzzy_mujoco.sim.experiment.Experiment` (the plant's
name, output labels, camera and end site, the compiled ``MjModel`` for the 3D scene, which the parent
turns into a :class:`~fuzzy_mujoco.viz.rerun_scene.SceneLayout` for the child); the plant's true G(x) is
evaluated in the parent at the plant-diagnostic rows (:func:`gains`) and the frames are posed there
(:mod:`fuzzy_mujoco.viz.rrd_batch`), so the child imports only rerun, numpy and the ``viz`` modules: no
MuJoCo, no numba, no stages, no config loader.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

PLANT_G = "plant_G"
"""Rows key of the plant's true G(x) (n, p, p), NaN except at the plant-diagnostic rows (never streamed)."""


class RecordingFacts(NamedTuple):
    """The run's facts a :class:`~fuzzy_mujoco.viz.rerun_log.RerunSink` lays its recording out from.

    Attributes
    ----------
    plant_name
        ``plant.type`` (the blueprint names the error panels after the links of the arm).
    labels
        What the figures call each output (``link 1``, ...); None: the blueprint asks the plant registry.
    camera
        (eye, target) of the 3D view, m; None: the blueprint asks the plant registry.
    model
        The compiled ``MjModel`` when the outputs are its joint positions (the 3D scene); None: no scene.
    end_site
        The plant's ``END_SITE`` (the trail).
    diagnostics
        Stream the plant's D and leading minors (the sink has the plant, or the rows carry :data:`PLANT_G`).
    timestep
        Physics step (s).
    scene
        The 3D scene as data (:class:`~fuzzy_mujoco.viz.rerun_scene.SceneLayout`) instead of ``model``: the
        writer child's, whose frames come posed from its parent (so it never imports MuJoCo).
    """

    plant_name: str = ""
    labels: tuple[str, ...] | None = None
    camera: tuple[list[float], list[float]] | None = None
    model: Any = None
    end_site: str | None = None
    diagnostics: bool = False
    timestep: float | None = None
    scene: Any = None


def facts_of(experiment: Any) -> RecordingFacts:
    """The facts of an experiment (None: an empty set, scalar streams only)."""
    if experiment is None:
        return RecordingFacts()
    from fuzzy_mujoco.viz.plot_text import output_label
    from fuzzy_mujoco.viz.rerun_scene import plant_camera

    plant = getattr(experiment, "plant", None)
    p = getattr(getattr(experiment, "info", None), "p", None)
    name = getattr(plant, "name", "")
    model = getattr(plant, "model", None)
    timestep = getattr(getattr(getattr(experiment, "plan", None), "sim", None), "timestep", None)
    return RecordingFacts(
        plant_name=name,
        labels=tuple(output_label(name, i) for i in range(p)) if p else None,
        camera=plant_camera(name),
        model=model if model is not None and model.nq == p else None,
        end_site=getattr(type(plant), "END_SITE", None),
        diagnostics=plant is not None,
        timestep=timestep,
    )


def stride(rate: float, timestep: float | None) -> int:
    """Rows between two samples at ``rate`` per second of simulated time (0: no step known)."""
    return max(1, int(round(1.0 / (rate * timestep)))) if timestep else 0


def gains(plant: Any, x: np.ndarray) -> np.ndarray | None:
    """The plant's true G at the states ``x`` (n, r), (n, p, p); NaN rows where G cannot be evaluated (a
    plugin plant without G, a non-finite state near divergence). None if no row can.

    One call of the plant's vectorised ``gain_matrices`` when it has one (the built-in plants: the same G
    to round-off, 200x cheaper than the arm's per-state ``gain_matrix``), else ``gain_matrix`` per row."""
    many = getattr(plant, "gain_matrices", None)
    if many is not None and len(x):
        try:
            Gs = np.asarray(many(x), dtype=float)
        except Exception:  # nosec B110  # a state near divergence: the per-row path below keeps the others
            Gs = None
        if Gs is not None and Gs.ndim == 3 and Gs.shape[0] == len(x) and Gs.shape[1] == Gs.shape[2]:
            Gs = Gs.copy()
            Gs[~np.all(np.isfinite(Gs), axis=(1, 2))] = np.nan
            return Gs if np.isfinite(Gs).any() else None
    out: np.ndarray | None = None
    for k in range(len(x)):
        try:
            G = np.asarray(plant.gain_matrix(x[k]), dtype=float)
        except Exception:  # nosec B112  # a plant without G(x) just logs no G for that frame
            continue
        if G.ndim != 2 or G.shape[0] != G.shape[1] or not np.all(np.isfinite(G)):
            continue
        if out is None:
            out = np.full((len(x), *G.shape), np.nan)
        if G.shape == out.shape[1:]:
            out[k] = G
    return out


def diagnostics_of(G: np.ndarray | None) -> tuple[np.ndarray | None, np.ndarray | None]:
    """(D diagonal, leading minors), each (n, p), of the stack G (n, p, p) whose NaN rows stay NaN:
    :func:`minors_and_D` on the finite rows. (None, None) if none is."""
    if G is None or G.ndim != 3 or not len(G):
        return None, None
    ok = np.all(np.isfinite(G), axis=(1, 2))
    if not ok.any():
        return None, None
    minors_ok, D_ok = minors_and_D(G[ok])
    n, p = len(G), minors_ok.shape[1]
    minors, D = np.full((n, p), np.nan), np.full((n, p), np.nan)
    minors[ok], D[ok] = minors_ok, D_ok
    return D, minors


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
