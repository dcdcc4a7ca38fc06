"""``reference.type: file``: a CSV of samples of y_d, read as hostile input, and its spline table.

Format: optional ``#`` comment lines, then a header naming the columns, then one row of numbers per
sample, comma-separated::

    t, yd1, yd2                                   (derivatives by a cubic smoothing spline)
    t, yd1, yd2, yd1_dot, yd2_dot, yd1_ddot, yd2_ddot   (derivatives given: quintic Hermite)

Limits: at most :data:`MAX_BYTES` bytes and :data:`MAX_ROWS` rows; every number finite; t strictly
increasing; at least 4 rows. Every error is one line naming the file, the line and what was expected.
Nothing in the file is executed; the file is only read.

The smoothing spline is Reinsch's: it minimises ``Σ (y_i − g(t_i))² + α ∫ g''(t)² dt`` over natural
cubic splines g with knots at the samples (Green & Silverman 1994, ch. 2): with the banded matrices Q
(n × (n−2)) and R ((n−2) × (n−2)), solve ``(R + α QᵀQ) γ = Qᵀ y`` and set ``g = y − α Q γ``; γ are the
second derivatives at the interior knots (zero at both ends). α = 0 interpolates. α
(``reference.smoothing``) has units of s³ for a time in s. The natural end conditions make ÿ_d = 0 at the
first and last samples, so the derivatives near the ends are only first-order accurate when the true
ÿ_d is not zero there: start and end the file at rest, or give the derivative columns.
"""

from __future__ import annotations

import math
import os
import stat
from pathlib import Path

import numpy as np
from numba import njit

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim.trajectories import REF_HERMITE, REF_SPLINE

MAX_BYTES = 64 * 1024 * 1024
MAX_ROWS = 1_000_000
KEY = "reference.file"


def _fail(path: Path, line: int | None, message: str) -> ConfigError:
    return ConfigError(message, key=KEY, source=f"{path}:{line}" if line else str(path))


def _header(path: Path, line: int, text: str, p: int) -> bool:
    """True if the header gives derivative columns; ConfigError unless it is one of the two forms."""
    names = [c.strip().lower() for c in text.split(",")]
    plain = ["t"] + [f"yd{i + 1}" for i in range(p)]
    full = plain + [f"yd{i + 1}_dot" for i in range(p)] + [f"yd{i + 1}_ddot" for i in range(p)]
    if names == plain:
        return False
    if names == full:
        return True
    raise _fail(
        path,
        line,
        f"expected the header {', '.join(plain)} (optionally followed by "
        f"{', '.join(full[p + 1 :])}), got {text.strip()[:80]!r}",
    )


def read_reference_csv(path: str | os.PathLike, p: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """Read the file: times (N,), values (N, p or 3p) and whether the derivative columns are given."""
    path = Path(path)
    try:
        st = os.stat(path)
    except OSError as exc:
        raise _fail(path, None, f"cannot read: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise _fail(path, None, "expected a regular file")
    if st.st_size > MAX_BYTES:
        raise _fail(path, None, f"expected at most {MAX_BYTES} bytes, got {st.st_size}")
    with open(path, "rb") as fh:
        raw = fh.read(MAX_BYTES + 1)
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as exc:
        raise _fail(path, None, f"expected UTF-8 text (bad byte at offset {exc.start})") from None
    derivs: bool | None = None
    ncol = 0
    rows: list[list[float]] = []
    for lineno, line in enumerate(text.splitlines(), 1):
        s = line.strip()
        if not s or s.startswith("#"):
            continue
        if derivs is None:
            derivs = _header(path, lineno, s, p)
            ncol = 1 + (3 * p if derivs else p)
            continue
        cells = s.split(",")
        if len(cells) != ncol:
            raise _fail(path, lineno, f"expected {ncol} comma-separated numbers, got {len(cells)}")
        try:
            row = [float(c) for c in cells]
        except ValueError:
            raise _fail(path, lineno, f"expected numbers, got {s[:80]!r}") from None
        if not all(math.isfinite(v) for v in row):
            raise _fail(path, lineno, "expected finite numbers")
        if rows and row[0] <= rows[-1][0]:
            raise _fail(path, lineno, f"expected t > {rows[-1][0]!r} (strictly increasing), got {row[0]!r}")
        rows.append(row)
        if len(rows) > MAX_ROWS:
            raise _fail(path, lineno, f"expected at most {MAX_ROWS} rows")
    if derivs is None or len(rows) < 4:
        raise _fail(path, None, f"expected a header and at least 4 rows, got {len(rows)} rows")
    data = np.array(rows)
    return data[:, 0].copy(), data[:, 1:].copy(), bool(derivs)


@njit(cache=True)
def _reinsch(t, y, alpha):
    """Values g (n,) and second derivatives γ (n,) of the smoothing spline (banded LDLᵀ, no dense matrix)."""
    n = t.shape[0]
    N = n - 2
    h = t[1:] - t[:-1]
    u, w, v = 1.0 / h[:-1], -1.0 / h[:-1] - 1.0 / h[1:], 1.0 / h[1:]  # column m of Q: rows m, m+1, m+2
    d = (h[:-1] + h[1:]) / 3.0 + alpha * (u * u + w * w + v * v)
    e = np.zeros(N)
    f = np.zeros(N)
    for m in range(N - 1):
        e[m] = h[m + 1] / 6.0 + alpha * (w[m] * u[m + 1] + v[m] * w[m + 1])
    for m in range(N - 2):
        f[m] = alpha * v[m] * u[m + 2]
    b = u * y[:-2] + w * y[1:-1] + v * y[2:]
    D, l1, l2 = np.zeros(N), np.zeros(N), np.zeros(N)
    for i in range(N):  # A = L D Lᵀ, L unit lower with two sub-diagonals l1, l2
        Di = d[i]
        if i >= 1:
            Di -= l1[i - 1] ** 2 * D[i - 1]
        if i >= 2:
            Di -= l2[i - 2] ** 2 * D[i - 2]
        D[i] = Di
        ei = e[i] - (l2[i - 1] * l1[i - 1] * D[i - 1] if i >= 1 else 0.0)
        l1[i] = ei / Di
        l2[i] = f[i] / Di
    z = b.copy()
    for i in range(N):
        if i >= 1:
            z[i] -= l1[i - 1] * z[i - 1]
        if i >= 2:
            z[i] -= l2[i - 2] * z[i - 2]
    for i in range(N):
        z[i] /= D[i]
    for i in range(N - 1, -1, -1):
        if i + 1 < N:
            z[i] -= l1[i] * z[i + 1]
        if i + 2 < N:
            z[i] -= l2[i] * z[i + 2]
    gamma = np.zeros(n)
    gamma[1:-1] = z
    g = y.copy()
    for m in range(N):  # g = y − α Q γ
        g[m] -= alpha * u[m] * z[m]
        g[m + 1] -= alpha * w[m] * z[m]
        g[m + 2] -= alpha * v[m] * z[m]
    return g, gamma


def smoothing_spline(t: np.ndarray, y: np.ndarray, alpha: float) -> tuple[np.ndarray, np.ndarray]:
    """Knot values g and second derivatives γ of Reinsch's smoothing spline of (t, y), α ≥ 0 (s³)."""
    return _reinsch(np.ascontiguousarray(t, float), np.ascontiguousarray(y, float), float(alpha))


def reference_table(path: str | os.PathLike, p: int, alpha: float) -> tuple[int, np.ndarray, np.ndarray]:
    """(kind, knots, table (p, 3, N)) of :mod:`fuzzy_mujoco.sim.trajectories` for the file at ``path``."""
    t, vals, derivs = read_reference_csv(path, p)
    table = np.zeros((p, 3, t.shape[0]))
    for i in range(p):
        if derivs:
            table[i] = vals[:, i], vals[:, p + i], vals[:, 2 * p + i]
        else:
            table[i, 0], table[i, 1] = smoothing_spline(t, vals[:, i], alpha)
    return (REF_HERMITE if derivs else REF_SPLINE), t, table
