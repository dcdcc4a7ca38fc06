"""Counter-based random numbers: every draw is a pure function of (seed, stream, step).

A stage of the signal chain that needs noise (sensor noise, white disturbances) never holds a generator
state. Draw k of stream s under seed σ is ``normal(σ, s, k)``, so

- the compiled loop and its interpreted twin (``fn.py_func``) give bit-identical numbers (the hash below
  uses only integer operations whose low 32 bits are the same in CPython's unbounded ints and in numba's
  wrapping int64, plus ``math.log``/``math.sqrt``/``math.cos`` of the same doubles);
- the numbers do not depend on how the run is cut into chunks, on the order in which stages draw, or on
  whether another stage is switched on;
- a sweep gives run i its own seed with :func:`derive_seed` (seed, i), never by sharing a generator.

The hash is a sponge over 32-bit words: each input word is xor-ed into the state, which is then mixed by
``lowbias32`` (Chris Wellons' integer hash, a bijection on 32 bits with very low avalanche bias). Two
32-bit outputs give a 53-bit uniform in the open interval (0, 1) and two uniforms give a standard normal
by Box-Muller (the cosine branch only, so one normal costs four words). This is a statistical generator
for simulation noise, not a cryptographic one.

Stream ids: each stage owns a block of ``STREAM_BLOCK`` ids (:data:`STREAM_SENSOR`,
:data:`STREAM_DISTURBANCE`) and uses block + channel, so two stages never share a stream.
"""

from __future__ import annotations

import math

from fuzzy_mujoco.jit import helper as _jit

MASK32 = 0xFFFFFFFF
STREAM_BLOCK = 1 << 16
STREAM_SENSOR = 1 * STREAM_BLOCK
"""Sensor noise of state entry j uses stream ``STREAM_SENSOR + j``."""
STREAM_DISTURBANCE = 2 * STREAM_BLOCK
"""White disturbance number j of the list, channel c uses ``STREAM_DISTURBANCE + 64 j + c``."""
_TWO_PI = 2.0 * math.pi
_INV_2_53 = 1.0 / 9007199254740992.0  # 2^-53


@_jit
def hash32(x):
    """``lowbias32``: a bijective 32-bit mix of the low 32 bits of ``x`` (returned in [0, 2^32))."""
    x = int(x) & MASK32
    x ^= x >> 16
    x = (x * 0x7FEB352D) & MASK32  # < 2^63: exact in int64 and in Python ints
    x ^= x >> 15
    x = (x * 0x846CA68B) & MASK32  # may wrap in int64; the low 32 bits are still exact
    x ^= x >> 16
    return x


@_jit
def stream_key(seed, stream):
    """32-bit key of (seed, stream); ``seed`` is any integer (its low 64 bits are used)."""
    s = int(seed)
    h = hash32((s & MASK32) ^ 0x243F6A88)
    h = hash32(h ^ ((s >> 32) & MASK32))
    return hash32(h ^ (int(stream) & MASK32))


@_jit
def word(key, step, lane):
    """32-bit word ``lane`` of draw ``step`` (a non-negative integer below 2^63) under ``key``."""
    k = int(step)
    h = hash32(int(key) ^ (k & MASK32))
    h = hash32(h ^ ((k >> 32) & MASK32))
    return hash32(h ^ (int(lane) & MASK32) ^ 0x9E3779B9)


@_jit
def uniform_key(key, step, lane):
    """Uniform double in the open interval (0, 1) from words ``lane`` and ``lane + 1``: 53 random bits."""
    a = word(key, step, lane) >> 5  # 27 bits
    b = word(key, step, lane + 1) >> 6  # 26 bits
    return (float(a * 67108864 + b) + 0.5) * _INV_2_53


@_jit
def normal_key(key, step):
    """Standard normal of draw ``step`` under ``key`` (Box-Muller, cosine branch)."""
    u1 = uniform_key(key, step, 0)
    u2 = uniform_key(key, step, 2)
    return math.sqrt(-2.0 * math.log(u1)) * math.cos(_TWO_PI * u2)


@_jit
def uniform(seed, stream, step):
    """Uniform double in (0, 1): a pure function of (seed, stream, step)."""
    return uniform_key(stream_key(seed, stream), step, 0)


@_jit
def normal(seed, stream, step):
    """Standard normal: a pure function of (seed, stream, step)."""
    return normal_key(stream_key(seed, stream), step)


def derive_seed(seed: int, index: int) -> int:
    """Seed of run ``index`` of a sweep whose config seed is ``seed`` (a non-negative int below 2^63).

    Two runs of a sweep never share a stream, and run i's numbers do not depend on how many runs there
    are. Index 0 is not the config seed itself, so a sweep's first run differs from a plain run.
    """
    lo = int(stream_key(seed, 0x5EED0000 ^ (int(index) & MASK32)))
    hi = int(stream_key(seed ^ 0x7F4A7C15, lo ^ (int(index) >> 32)))
    return ((hi & 0x7FFFFFFF) << 32) | lo
