"""Scalar figures of a run, computed from its time series (one entry per output)."""

from __future__ import annotations

import math
from typing import Any, Mapping

import numpy as np

TAIL_FRACTION = 0.25  # "the last 25% of the run"
TRACKING_TOLERANCE = 0.05
"""Default ``metrics.tracking_tolerance``: a run tracks when every output's tail RMS error is at most this
(rad for the arm, the plant's own units otherwise). The paper's Figs. 2-7 settle to a few hundredths."""


def _per_output(a: np.ndarray) -> list[float]:
    return [float(v) for v in np.atleast_1d(a)]


def compute_metrics(
    series: Mapping[str, np.ndarray], dt: float, *, status: str, t_end: float, message: str = "",
    torque_limit: np.ndarray | None = None, tracking_tolerance: float = TRACKING_TOLERANCE,
) -> dict[str, Any]:
    """Metrics of a run.

    Parameters
    ----------
    series
        The recorded rows (``t``, ``e``, ``u``, ``theta_norm``, ...), one per physics step.
    dt
        Physics step (s); integrals are rectangle sums over the steps (u is held over each step).
    status, t_end, message
        How the run ended and the simulated time reached (s).

    Returns
    -------
    dict
        ``status``, ``t_end``, and per output: ``rms_error``, ``rms_error_tail`` (rows with
        t ≥ t_end - 25 % of t_end), ``iae`` = ∫|e|dt, ``ise`` = ∫e²dt, ``max_abs_error_tail``,
        ``max_abs_torque``, ``max_abs_torque_after_first_step`` (the peak once the t = 0 kick of
        S(0) ≠ 0 is over), ``control_energy`` = ∫u²dt, ``theta_norm_max``,
        ``theta_norm_final`` (when the controller has θ), ``zeta_final``,
        ``nussbaum_max_abs`` (when it has ζ), ``k0_final`` (when k0 adapts), ``saturated_fraction``
        (with a torque limit: the fraction of steps whose commanded |u_i| exceeded it), and the
        verdict of :func:`tracking_verdict` (``tracking``, ``tracking_tolerance``).
    """
    with np.errstate(all="ignore"):  # a diverged run's huge values give inf, reported as such
        out = _metrics(series, dt, status, t_end, message, torque_limit)
    out.update(tracking_verdict(out, tracking_tolerance))
    return out


def tracking_verdict(metrics: Mapping[str, Any], tolerance: float = TRACKING_TOLERANCE) -> dict[str, Any]:
    """Whether the run tracks: it completed and every output's tail RMS error is at most ``tolerance``.

    Parameters
    ----------
    metrics
        At least ``status`` and ``rms_error_tail`` (one per output, in the output's units).
    tolerance
        ``metrics.tracking_tolerance`` of the config (rad for the arm).

    Returns
    -------
    dict
        ``tracking`` (bool) and ``tracking_tolerance`` (float). A diverged or interrupted run, or one
        without a finite tail error, does not track.
    """
    tail = metrics.get("rms_error_tail")
    ok = (metrics.get("status") == "completed" and tail is not None and len(tail) > 0
          and all(v is not None and math.isfinite(v) and v <= tolerance for v in tail))
    return {"tracking": bool(ok), "tracking_tolerance": float(tolerance)}


def _metrics(series: Mapping[str, np.ndarray], dt: float, status: str, t_end: float, message: str,
             torque_limit: np.ndarray | None) -> dict[str, Any]:
    out: dict[str, Any] = {"status": status, "message": message, "t_end": float(t_end)}
    t, e, u = series["t"], series["e"], series["u"]
    n = len(t)
    if n == 0:
        return out
    tail = t >= (1.0 - TAIL_FRACTION) * t_end
    if not np.any(tail):
        tail = np.zeros(n, bool)
        tail[-1] = True
    out["rms_error"] = _per_output(np.sqrt(np.mean(e**2, axis=0)))
    out["rms_error_tail"] = _per_output(np.sqrt(np.mean(e[tail] ** 2, axis=0)))
    out["iae"] = _per_output(np.sum(np.abs(e), axis=0) * dt)
    out["ise"] = _per_output(np.sum(e**2, axis=0) * dt)
    out["max_abs_error_tail"] = _per_output(np.max(np.abs(e[tail]), axis=0))
    out["max_abs_torque"] = _per_output(np.max(np.abs(u), axis=0))
    # u(0) is set by S(0) ≠ 0 and θ's S-dependent part (issue 12: 68 N·m in Example 1, |u| ≤ 15 from t = 2 s)
    out["max_abs_torque_after_first_step"] = _per_output(np.max(np.abs(u[1:]), axis=0)) if n > 1 else None
    out["control_energy"] = _per_output(np.sum(u**2, axis=0) * dt)
    if "theta_norm" in series:
        out["theta_norm_max"] = _per_output(np.max(series["theta_norm"], axis=0))
        out["theta_norm_final"] = _per_output(series["theta_norm"][-1])
    if "zeta" in series:
        out["zeta_final"] = float(np.ravel(series["zeta"])[-1])
        out["nussbaum_max_abs"] = float(np.max(np.abs(series["N"])))
    if torque_limit is not None and "u_cmd" in series:
        out["saturated_fraction"] = _per_output(np.mean(np.abs(series["u_cmd"]) > torque_limit, axis=0))
    if "k0" in series:
        out["k0_final"] = _per_output(series["k0"][-1])
    return out
