"""The runner: the only caller of ``mujoco.mj_step``.

Each physics step k (time t_k = k·dt):

1. read x_k from MuJoCo and build the observation (e, ė, S, v) at t_k;
2. u_k = controller.torque(obs) — from the state at the start of the step;
3. write u_k and d(t_k); they are held constant over the step (no control callback is used,
   so RK4 integrates with u held, and the controller is evaluated once per step);
   With ``sim.torque_limit`` the applied u is clipped (``u``) and the command kept (``u_cmd``);
4. record row k, call ``mj_step`` once, then ``controller.advance(dt)`` once.

The run stops early as ``diverged`` when u, an adaptive diagnostic or the state stops being
finite or the state leaves ``sim.divergence_bound``, and as ``interrupted`` when ``stop`` is
set; either way every row recorded so far is kept.
"""

from __future__ import annotations

import time
from typing import Any, Callable, Mapping

import mujoco
import numpy as np

from fuzzy_mujoco.io.result import RunResult
from fuzzy_mujoco.sim.experiment import Experiment
from fuzzy_mujoco.io.metrics import compute_metrics
from fuzzy_mujoco.io.sign_report import gain_sign_report

# |u| beyond this ends the run before MuJoCo sees it: MuJoCo resets mjData (and prints a warning)
# for a ctrl above its mjMAXVAL = 1e10, so the run could not go on meaningfully anyway.
U_MAX = 1.0e9  # N·m (arm) or the academic plant's input units


def huge_u_message(t: float) -> str:
    return f"u exceeded {U_MAX:g} at t = {t:.6g} s"


_BADCTRL = int(mujoco.mjtWarning.mjWARN_BADCTRL)
_BADQACC = int(mujoco.mjtWarning.mjWARN_BADQACC)

# Recorded every step, (n_steps, width) each; width p unless noted.
CORE_SERIES = ("e", "e_dot", "S", "v", "y", "yd", "u", "d")


class Recorder:
    """Preallocated per-step buffers; optional sinks see them in chunks as the run goes."""

    def __init__(self, n_steps: int, p: int, r: int):
        self.n = n_steps
        self.rows = 0
        self.buf: dict[str, np.ndarray] = {"t": np.empty(n_steps), "x": np.empty((n_steps, r))}
        for k in CORE_SERIES:
            self.buf[k] = np.empty((n_steps, p))

    def ensure(self, key: str, value: Any) -> None:
        if key not in self.buf:
            shape = (self.n,) + np.shape(value)
            self.buf[key] = np.full(shape, np.nan)

    def series(self) -> dict[str, np.ndarray]:
        return {k: v[: self.rows].copy() for k, v in self.buf.items()}


def plant_metrics(exp: Experiment, series: Mapping[str, np.ndarray]) -> dict[str, Any]:
    """The plant's true sign structure along the run (Lemma 2, Assumption 2): ``true_D``,
    ``D_constant``, ``min_abs_leading_minor``, ``G_definite``; from decimated recorded states."""
    if len(series["x"]) == 0:
        return {}
    rep = gain_sign_report(exp.plant.gain_matrix, series["x"])
    return {"true_D": rep["true_D"], "D_constant": rep["D_constant"],
            "min_abs_leading_minor": rep["min_abs_leading_minor"], "G_definite": rep["definite"]}


def _first_bad(values: Mapping[str, Any]) -> str | None:
    for k, v in values.items():
        if not np.all(np.isfinite(v)):
            return k
    return None


class StopFlag:
    """Set by a signal handler (SIGINT/SIGTERM) to end a run as interrupted."""

    def __init__(self) -> None:
        self.set = False
        self.reason = ""

    def __call__(self, reason: str = "interrupted") -> None:
        self.set = True
        self.reason = reason


def simulate(
    cfg: Mapping[str, Any],
    *,
    experiment: Experiment | None = None,
    sinks: tuple[Any, ...] = (),
    stop: StopFlag | None = None,
    progress: Callable[[float], None] | None = None,
    chunk: int = 2000,
) -> RunResult:
    """Run one experiment from a resolved config.

    Parameters
    ----------
    cfg
        A resolved config (:func:`fuzzy_mujoco.config.loader.load_config`).
    experiment
        Prebuilt objects (plant, controller, ...); built from ``cfg`` if omitted.
    sinks
        Objects with ``write(series, lo, hi)`` and ``close()``, fed every ``chunk`` steps
        (e.g. the rerun logger).
    stop
        Checked every step; when set the run ends as ``interrupted``.
    progress
        Called with the completed fraction every ``chunk`` steps.
    """
    exp = experiment or Experiment.from_config(cfg)
    m, d = exp.plant.model, exp.plant.data
    dt = float(cfg["sim"]["timestep"])
    n_steps = int(round(cfg["sim"]["duration"] / dt))
    bound = float(cfg["sim"]["divergence_bound"])
    info = exp.info
    out_idx = np.cumsum((0,) + info.degrees)[:-1]
    rec = Recorder(n_steps, info.p, len(info.state_names))
    buf = rec.buf
    limit = cfg["sim"]["torque_limit"]
    if limit is not None:
        limit = np.asarray(limit, float)
        buf["u_cmd"] = np.empty((n_steps, info.p))
    status, message = "completed", ""
    flushed = 0
    t0 = time.perf_counter()
    with np.errstate(all="ignore"):  # non-finite values are detected and reported below
        for k in range(n_steps):
            t = d.time
            x = exp.plant.state()
            obs = exp.tracker.observe(t, x)
            u = np.asarray(exp.controller.torque(obs), float)
            diag = exp.controller.diagnostics()
            bad = _first_bad({"u": u, **diag})
            if bad is not None:
                status, message = "diverged", f"{bad} became non-finite at t = {t:.6g} s"
                break
            if limit is None and np.max(np.abs(u)) > U_MAX:
                status, message = "diverged", huge_u_message(t)
                break
            dist = exp.disturbance(t)
            if limit is not None:
                buf["u_cmd"][k] = u
                u = np.clip(u, -limit, limit)  # the actuators saturate; the controller is not told
            exp.plant.apply(u, dist)
            buf["t"][k] = t
            buf["x"][k] = x
            buf["e"][k], buf["e_dot"][k], buf["S"][k] = obs.e, obs.e_dot, obs.S
            buf["v"][k], buf["y"][k], buf["yd"][k] = obs.v, x[out_idx], obs.yd
            buf["u"][k], buf["d"][k] = u, dist
            for key, val in diag.items():
                if k == 0:
                    rec.ensure(key, val)
                buf[key][k] = val
            rec.rows = k + 1
            mujoco.mj_step(m, d)
            exp.controller.advance(dt)
            if d.warning[_BADCTRL].number or d.warning[_BADQACC].number:
                # MuJoCo met a huge input or acceleration and reset mjData (time back to 0)
                status, message = "diverged", f"MuJoCo rejected u or q̈ as too large at t = {t + dt:.6g} s"
                break
            xn = exp.plant.state()
            if not np.all(np.isfinite(xn)):
                status, message = "diverged", f"state x became non-finite at t = {d.time:.6g} s"
                break
            if np.max(np.abs(xn)) > bound:
                j = int(np.argmax(np.abs(xn)))
                status = "diverged"
                message = f"state {info.state_names[j]} = {xn[j]:.6g} left the bound {bound:g} at t = {d.time:.6g} s"
                break
            if stop is not None and stop.set:
                status, message = "interrupted", f"{stop.reason} at t = {d.time:.6g} s"
                break
            if (k + 1) % chunk == 0:
                for s in sinks:
                    s.write(buf, flushed, rec.rows)
                flushed = rec.rows
                if progress is not None:
                    progress((k + 1) / n_steps)
    wall = time.perf_counter() - t0
    for s in sinks:
        if rec.rows > flushed:
            s.write(buf, flushed, rec.rows)
    series = rec.series()
    t_end = rec.rows * dt  # simulated time reached (rows × dt, free of summation round-off)
    metrics = compute_metrics(series, dt, status=status, t_end=t_end, message=message, torque_limit=limit)
    metrics.update(plant_metrics(exp, series))
    metrics["n_steps"] = rec.rows
    metrics["wall_time_s"] = wall
    return RunResult(status, message, series, metrics, wall)
