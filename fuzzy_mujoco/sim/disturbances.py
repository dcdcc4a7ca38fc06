"""The disturbance stage: a sum of typed terms d(t) = Σ_j d_j(t), one value per input channel.

Each term enters where the existing disturbance does (the arm: ``qfrc_applied``, a joint torque in N·m,
unaffected by the gear). Kinds, per channel c with amplitude A_c:

- ``square``: +A over the first half of each period and −A over the second (Section 5: ±1, 2π s);
  ``phase`` is a fraction of a period (:func:`fuzzy_mujoco.sim.references.square_wave`, the one home of
  the wave);
- ``sinusoid``: ``A sin(2π t / period + phase)``, phase in rad (:func:`~fuzzy_mujoco.sim.references.sine_wave`);
- ``impulse``: a rectangular pulse of height A (N·m) on ``[time, time + width)``, so its impulse is
  A·width (N·m·s);
- ``step``: A for t ≥ ``time``;
- ``white``: ``std_c · n_k`` with n_k = ``normal(seed, STREAM_DISTURBANCE + 64 j + c, k)`` at call k
  (the physics step index: the chain calls the stage once per step from step 0), held over the step. This is discrete white noise of variance std² per step: its power spectral
  density is std²·h, so the same std at a smaller step disturbs less; pass ``std = σ_c / sqrt(h)`` for a
  step-independent density σ_c² (N²·m²·s).

With one ``square`` or ``sinusoid`` term the value is the same double as the Section 5 wave of
:func:`fuzzy_mujoco.sim.references.disturbance` (0.0 + x = x). The stage allocates nothing.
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
from fuzzy_mujoco.sim.references import sine_wave, square_wave
from fuzzy_mujoco.sim.rng import STREAM_DISTURBANCE, normal_key, stream_key

KINDS = ("square", "sinusoid", "impulse", "step", "white")
D_SQUARE, D_SINUSOID, D_IMPULSE, D_STEP, D_WHITE = range(5)
MAX_TERMS = 64

DistParams = namedtuple("DistParams", "kind amp period phase time width keys k")
DistParams.__doc__ = """Terms of :func:`disturbance_sum`: kind int64 (J,); amp, period, phase float64 (J, nch)
(amp is the std of a white term); time, width float64 (J,) (s); keys int64 (J, nch) stream keys;
k int64 (1,) the number of calls so far (the physics step index: the white noise counter)."""


@_stage
def disturbance_sum(p, t, out):
    """Write d(t) (time ``t``, s) into ``out`` (nch,); the chain's disturbance stage, once per step."""
    k = p.k[0]
    p.k[0] = k + 1
    for c in range(out.shape[0]):
        out[c] = 0.0
    for j in range(p.kind.shape[0]):
        kind = p.kind[j]
        for c in range(out.shape[0]):
            a = p.amp[j, c]
            if kind == D_SQUARE:
                v = square_wave(t, a, p.period[j, c], p.phase[j, c])
            elif kind == D_SINUSOID:
                v = sine_wave(t, a, p.period[j, c], p.phase[j, c])
            elif kind == D_IMPULSE:
                v = a if p.time[j] <= t < p.time[j] + p.width[j] else 0.0
            elif kind == D_STEP:
                v = a if t >= p.time[j] else 0.0
            else:
                v = a * normal_key(p.keys[j, c], k) if a != 0.0 else 0.0
            out[c] += v


def _vec(value: Any, n: int, key: str, positive: bool = False) -> np.ndarray:
    items = value if isinstance(value, (list, tuple)) else [value] * n
    if len(items) != n:
        raise ConfigError(f"expected one number or a list of {n}, got {len(items)} values", key=key)
    for v in items:
        if (
            isinstance(v, bool)
            or not isinstance(v, numbers.Real)
            or not math.isfinite(v)
            or (positive and not float(v) > 0)
        ):
            raise ConfigError(f"expected finite numbers{' > 0' if positive else ''}, got {v!r}", key=key)
    return np.array([float(v) for v in items])


def _term(term: Mapping[str, Any], j: int, nch: int, prefix: str, seed: int | None):
    kind = term.get("type")
    if kind not in KINDS:
        raise ConfigError(f"expected one of {', '.join(KINDS)}, got {kind!r}", key=f"{prefix}.type")
    code = KINDS.index(kind)
    amp_key = "std" if code == D_WHITE else "amplitude"
    amp = _vec(term.get(amp_key, 1.0), nch, f"{prefix}.{amp_key}")
    if code == D_WHITE and np.any(amp < 0):
        raise ConfigError("expected std >= 0", key=f"{prefix}.std")
    period = _vec(term.get("period", 2 * math.pi), nch, f"{prefix}.period", positive=True)
    phase = _vec(term.get("phase", 0.0), nch, f"{prefix}.phase")
    time = float(_vec(term.get("time", 0.0), 1, f"{prefix}.time")[0])
    width = float(_vec(term.get("width", 1e-3), 1, f"{prefix}.width", positive=code == D_IMPULSE)[0])
    s = term.get("seed", 0) if seed is None else seed
    if isinstance(s, bool) or not isinstance(s, numbers.Integral) or not 0 <= int(s) < 2**63:
        raise ConfigError(f"expected an integer in [0, 2^63), got {s!r}", key=f"{prefix}.seed")
    keys = [stream_key(int(s), STREAM_DISTURBANCE + 64 * j + c) for c in range(nch)]
    return code, amp, period, phase, time, width, keys


def make_disturbance(
    cfg: Mapping[str, Any] | Sequence[Mapping[str, Any]] | None,
    nch: int,
    seed: int | None = None,
    key: str = "disturbance",
) -> DistParams | None:
    """Build the stage from one term (a mapping) or a list of terms (summed); None if there are none.

    ``type: none`` terms are dropped. ``seed`` overrides every white term's ``seed`` (a sweep passes
    :func:`fuzzy_mujoco.sim.rng.derive_seed`); terms still differ through their stream ids.
    """
    if cfg is None:
        return None
    items = [cfg] if isinstance(cfg, Mapping) else cfg
    if not isinstance(items, (list, tuple)) or len(items) > MAX_TERMS:
        raise ConfigError(f"expected a mapping or a list of at most {MAX_TERMS} mappings", key=key)
    terms = []
    for j, term in enumerate(items):
        prefix = key if isinstance(cfg, Mapping) else f"{key}[{j}]"
        if not isinstance(term, Mapping):
            raise ConfigError(f"expected a mapping, got {term!r}"[:200], key=prefix)
        if term.get("type") == "none":
            continue
        terms.append(_term(term, j, nch, prefix, seed))
    if not terms:
        return None
    cols = list(zip(*terms))
    return DistParams(
        np.array(cols[0], np.int64),
        np.stack(cols[1]),
        np.stack(cols[2]),
        np.stack(cols[3]),
        np.array(cols[4]),
        np.array(cols[5]),
        np.array(cols[6], np.int64),
        np.zeros(1, np.int64),
    )
