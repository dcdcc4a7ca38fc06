"""The sensor stage: the state the controller sees, computed from the true state.

For each output i with position entry ``q = x[pos_i]`` and velocity entry ``v = x[vel_i]`` (the layout of
eq. 1 for r_i = 2: ``x = [y_1, ẏ_1, ..., y_p, ẏ_p]``):

- position: ``q_s = Q(q + σ_q n)``, additive Gaussian noise (``sensor.noise.std``, rad) and then encoder
  quantisation ``Q(z) = res · floor(z / res + 1/2)`` (``sensor.quantization``, rad per count; round half
  up, so the same double comes out of CPython and numba). Noise before quantisation: an encoder counts
  the true angle, and the noise stands for everything upstream of the count (vibration, backlash).
- velocity, ``sensor.velocity: measured``: ``v_s = v + σ_v n`` (its own noise, not quantised);
- velocity, ``sensor.velocity: difference``: ``w_k = (q_s,k − q_s,k−1) / T`` with T the sampling period
  of the sensor (the controller period), filtered by an exactly discretised first-order low-pass of
  cutoff f_c (``sensor.velocity_cutoff``, Hz): ``v_s ← v_s + β (w_k − v_s)``, ``β = 1 − exp(−2π f_c T)``
  (``null``: β = 1, the raw difference). The first sample primes the filter: ``v_s = 0`` and
  ``q_s,−1 = q_s,0``; a real drive does not know the initial velocity either (the paper's x(0) has ẏ = 0).
  Velocity noise is not used in this mode.

  This is the continuous-time estimator ``V(s) = ω_c/(s + ω_c) · s Q(s)`` (ω_c = 2π f_c) discretised exactly
  for a position that moves linearly over each period (ramp-invariant), so its DC gain is 1 at every T and
  the cutoff is a physical fact in Hz, not a number of steps. One encoder count (a step of ``res`` in q_s)
  gives ``v_k = res·(β/T)·(1 − β)^(k−1)``: its area is ``res`` exactly and its energy
  ``Σ v_k² T = (res² ω_c / 2)·tanh(a/2)/(a/2)`` with a = ω_c T (:func:`count_energy`), which moves by less
  than 3.3 % for a ≤ 0.63 (f_c T ≤ 0.1), whereas the raw difference's ``res²/T`` scales with 1/T
  (tests/study/test_conditions.py).

Each noise draw is ``normal(seed, STREAM_SENSOR + j, k)`` for state entry j at call k, which is the
physics step index when the chain calls the stage once per step (:mod:`fuzzy_mujoco.sim.rng`). So the
sensed series is a pure function of (seed, step), whatever the chunking. The stage allocates nothing;
its state lives in arrays of :class:`SensorParams`.
"""

from __future__ import annotations

import math
import numbers
from collections import namedtuple
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import stage as _stage
from fuzzy_mujoco.sim.rng import STREAM_SENSOR, normal_key, stream_key

VELOCITY_MODES = ("measured", "difference")

SensorParams = namedtuple("SensorParams", "pos vel std res keys diff beta inv_dt q_prev v_filt primed k")
SensorParams.__doc__ = """Parameters and state of :func:`sense` (the state arrays are written in place).

pos, vel : int64 arrays (p,)
    Indices of each output's position and velocity in x.
std : float64 array (nx,)
    Noise standard deviation per state entry (rad, rad/s); 0 draws nothing.
res : float64 array (p,)
    Encoder resolution per output (rad); 0 means no quantisation.
keys : int64 array (nx,)
    Stream keys ``stream_key(seed, STREAM_SENSOR + j)``, precomputed.
diff : int
    1 for ``velocity: difference``, 0 for ``measured``.
beta : float
    Low-pass coefficient ``1 − exp(−2π f_c T)`` of the difference mode (1: no filter).
inv_dt : float
    1 / T (1/s), T the sensor's sampling period (the interval between calls).
q_prev, v_filt : float64 (p,)
    State of the difference mode: last quantised position, filtered velocity.
primed, k : int64 (1,)
    1 after the first call; the number of calls so far, which is the physics step index k when the
    chain calls the stage once per step from step 0 (the noise counter).
"""


@_stage
def sense(p, x, out):
    """Write the sensed state of true state ``x`` (nx,) into ``out`` (nx,); the chain's sensor stage.

    Call once per physics step (T = sim.timestep) or once per controller update (T = the period); the
    noise of call k is ``normal(seed, STREAM_SENSOR + j, k)``. Entries of x that are neither a
    position nor a velocity of an output are copied with their noise.
    """
    k = p.k[0]
    for j in range(x.shape[0]):
        out[j] = x[j]
        if p.std[j] != 0.0:
            out[j] += p.std[j] * normal_key(p.keys[j], k)
    first = p.primed[0] == 0
    for i in range(p.pos.shape[0]):
        jq, jv = p.pos[i], p.vel[i]
        q = out[jq]
        if p.res[i] > 0.0:
            q = p.res[i] * math.floor(q / p.res[i] + 0.5)
            out[jq] = q
        if p.diff == 1:
            if first:
                p.v_filt[i] = 0.0
            else:
                w = (q - p.q_prev[i]) * p.inv_dt
                p.v_filt[i] += p.beta * (w - p.v_filt[i])
            p.q_prev[i] = q
            out[jv] = p.v_filt[i]
    p.primed[0] = 1
    p.k[0] = k + 1


def count_energy(res: float, cutoff_hz: float | None, period: float) -> float:
    """Closed form of ``Σ_k v_k² T`` (rad²/s) for the difference estimator's response to one encoder count.

    Parameters
    ----------
    res : float
        One count (rad).
    cutoff_hz : float or None
        f_c (Hz) of the low-pass; None: the raw difference (energy ``res²/T``).
    period : float
        T, the sampling period (s).
    """
    if cutoff_hz is None:
        return res * res / period
    a = 2.0 * math.pi * cutoff_hz * period
    return res * res * math.pi * cutoff_hz * math.tanh(a / 2.0) / (a / 2.0)


def _per_entry(value: Any, n: int, key: str, what: str) -> np.ndarray:
    """A finite non-negative number or a list of n of them, as a float64 array (n,)."""
    items = value if isinstance(value, (list, tuple)) else [value] * n
    if len(items) != n:
        raise ConfigError(f"expected one number or a list of {n} ({what}), got {len(items)} values", key=key)
    out = np.empty(n)
    for j, v in enumerate(items):
        if isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) or v < 0:
            raise ConfigError(f"expected finite numbers >= 0 ({what}), got {v!r}", key=key)
        out[j] = float(v)
    return out


def state_indices(degrees: Sequence[int]) -> tuple[np.ndarray, np.ndarray]:
    """Position and velocity indices of each output in x = [y_1, ẏ_1, ..., y_p, ẏ_p, ...] (eq. 1)."""
    pos, vel, off = [], [], 0
    for r in degrees:
        if r < 2:
            raise ConfigError(f"the sensor stage needs relative degree >= 2 per output, got {r}", key="sensor")
        pos.append(off)
        vel.append(off + 1)
        off += r
    return np.array(pos, np.int64), np.array(vel, np.int64)


def make_sensor(
    section: Mapping[str, Any] | None, degrees: Sequence[int], dt: float, seed: int | None = None
) -> SensorParams | None:
    """Build the sensor stage from the ``sensor`` config section; None when it is the identity.

    Parameters
    ----------
    section : mapping or None
        ``{noise: {std, seed}, quantization, velocity, velocity_cutoff}`` (see docs/realism.md and the README key table).
    degrees : sequence of int
        Relative degree r_i of each output; x has sum(r_i) entries.
    dt : float
        Sampling period T of the sensor (s): the interval between calls of :func:`sense`.
    seed : int, optional
        Overrides ``sensor.noise.seed`` (a sweep passes :func:`fuzzy_mujoco.sim.rng.derive_seed`).
    """
    section = dict(section or {})
    noise = dict(section.get("noise") or {})
    pos, vel = state_indices(degrees)
    nx, p = int(sum(degrees)), len(degrees)
    std = _per_entry(noise.get("std", 0.0), nx, "sensor.noise.std", "rad and rad/s per state entry")
    seed = noise.get("seed", 0) if seed is None else seed
    if isinstance(seed, bool) or not isinstance(seed, numbers.Integral) or not 0 <= int(seed) < 2**63:
        raise ConfigError(f"expected an integer in [0, 2^63), got {seed!r}", key="sensor.noise.seed")
    quant = section.get("quantization")
    res = np.zeros(p) if quant is None else _per_entry(quant, p, "sensor.quantization", "rad per count")
    mode = section.get("velocity", "measured")
    if mode not in VELOCITY_MODES:
        raise ConfigError(f"expected one of {', '.join(VELOCITY_MODES)}, got {mode!r}", key="sensor.velocity")
    cutoff = section.get("velocity_cutoff")
    if cutoff is None:
        beta = 1.0
    elif (
        isinstance(cutoff, bool)
        or not isinstance(cutoff, numbers.Real)
        or not float(cutoff) > 0
        or not math.isfinite(cutoff)
    ):
        raise ConfigError(f"expected a finite cutoff > 0 in Hz or null, got {cutoff!r}", key="sensor.velocity_cutoff")
    else:
        beta = 1.0 - math.exp(-2.0 * math.pi * float(cutoff) * dt)
    diff = int(mode == "difference")
    if diff:
        std[vel] = 0.0  # the difference mode has no velocity channel to add noise to
    if not std.any() and not res.any() and not diff:
        return None
    keys = np.array([stream_key(int(seed), STREAM_SENSOR + j) for j in range(nx)], np.int64)
    return SensorParams(
        pos,
        vel,
        std,
        res,
        keys,
        diff,
        float(beta),
        1.0 / float(dt),
        np.zeros(p),
        np.zeros(p),
        np.zeros(1, np.int64),
        np.zeros(1, np.int64),
    )
