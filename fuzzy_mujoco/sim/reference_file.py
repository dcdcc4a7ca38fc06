"""``reference.type: file``: a CSV of samples of y_d, read as hostile input, and its spline table.

Format: optional ``#`` comment lines, then a header naming the columns, then one row of numbers per
sample, comma-separated::

    t, yd1, yd2                                   (derivatives by a cubic smoothing spline)
    t, yd1, yd2, yd1_dot, yd2_dot, yd1_ddot, yd2_ddot   (derivatives given: quintic Hermite)

Limits: at most :data:`MAX_BYTES` bytes, :data:`MAX_ROWS` lines in all (comment, blank and header lines
count) and :data:`MAX_LINE` bytes a line; every number finite; t strictly increasing; at least 4 rows.
The file is read a line at a time, so the work and the memory are bounded by those limits (a file of
63 MB of ``##`` lines stops at line 1,000,001 in ~0.5 s, in a few MB). Every error is one line naming
the file, the line and what was expected. Nothing in the file is executed; the file is only read. A file
is parsed once per process (:func:`reference_table`).

The smoothing spline is Reinsch's: it minimises ``Σ (y_i − g(t_i))² + α ∫ g''(t)² dt`` over natural
cubic splines g with knots at the samples (Green & Silverman 1994, ch. 2): with the banded matrices Q
(n × (n−2)) and R ((n−2) × (n−2)), solve ``(R + α QᵀQ) γ = Qᵀ y`` and set ``g = y − α Q γ``; γ are the
second derivatives at the interior knots (zero at both ends). α = 0 interpolates. α
(``reference.smoothing``) has units of s³ for a time in s. The natural end conditions make ÿ_d = 0 at the
first and last samples, so the derivatives near the ends are only first-order accurate when the true
ÿ_d is not zero there: start and end the file at rest, or give the derivative columns.
"""

from __future__ import annotations

import hashlib
import math
import os
import stat
from array import array
from collections import OrderedDict
from pathlib import Path
from typing import Any

import numpy as np
from numba import njit

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim.trajectories import REF_HERMITE, REF_SPLINE

MAX_BYTES = 64 * 1024 * 1024
MAX_ROWS = 1_000_000
"""At most this many lines in all: comment, blank and header lines count as rows do."""
MAX_LINE = 4096
"""At most this many bytes in a line (a row of 7 numbers in repr form is under 200)."""
KEY = "reference.file"
_BLOCK = 1 << 20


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


def _stat(path: Path) -> os.stat_result:
    """The file's stat; ConfigError unless it is a regular file of at most MAX_BYTES bytes."""
    try:
        st = os.stat(path)
    except OSError as exc:
        raise _fail(path, None, f"cannot read: {exc.strerror}") from None
    if not stat.S_ISREG(st.st_mode):
        raise _fail(path, None, "expected a regular file")
    if st.st_size > MAX_BYTES:
        raise _fail(path, None, f"expected at most {MAX_BYTES} bytes, got {st.st_size}")
    return st


def _lines(path: Path, sha: Any):
    """(line number, decoded line) of the file, each counted and bounded, its bytes fed to ``sha``.

    Reads one line at a time (at most MAX_LINE + 1 bytes), so the work and the memory are bounded by the
    limits, not by the file: a file of 63 MB of comment lines stops at line MAX_ROWS + 1.
    """
    total = 0
    with open(path, "rb") as fh:
        for lineno in range(1, MAX_ROWS + 2):
            raw = fh.readline(MAX_LINE + 1)
            if not raw:
                return
            if lineno > MAX_ROWS:
                raise _fail(path, lineno, f"expected at most {MAX_ROWS} lines (comment and blank lines included)")
            total += len(raw)
            if total > MAX_BYTES:  # grew since its stat
                raise _fail(path, None, f"expected at most {MAX_BYTES} bytes")
            if len(raw) > MAX_LINE and not raw.endswith(b"\n"):
                raise _fail(path, lineno, f"expected lines of at most {MAX_LINE} bytes")
            sha.update(raw)
            try:
                yield lineno, raw.decode("utf-8")
            except UnicodeDecodeError as exc:
                raise _fail(path, lineno, f"expected UTF-8 text (bad byte at column {exc.start + 1})") from None


def _parse(path: Path, p: int) -> tuple[np.ndarray, np.ndarray, bool, bytes]:
    """Times (N,), values (N, p or 3p), whether the derivative columns are given, and the SHA-256 of the
    bytes parsed."""
    sha = hashlib.sha256()
    derivs: bool | None = None
    ncol, n, last = 0, 0, -math.inf
    flat = array("d")  # 8 bytes a number: the largest file's rows take 56 MB, not a list of lists
    for lineno, line in _lines(path, sha):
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
        if n and row[0] <= last:
            raise _fail(path, lineno, f"expected t > {last!r} (strictly increasing), got {row[0]!r}")
        flat.extend(row)
        n, last = n + 1, row[0]
    if derivs is None or n < 4:
        raise _fail(path, None, f"expected a header and at least 4 rows, got {n} rows")
    data = np.frombuffer(flat, dtype=float).reshape(n, ncol)
    return data[:, 0].copy(), data[:, 1:].copy(), bool(derivs), sha.digest()


def read_reference_csv(path: str | os.PathLike, p: int) -> tuple[np.ndarray, np.ndarray, bool]:
    """Read the file: times (N,), values (N, p or 3p) and whether the derivative columns are given."""
    path = Path(path)
    _stat(path)
    t, vals, derivs, _ = _parse(path, p)
    return t, vals, derivs


def _digest(path: Path) -> bytes:
    """SHA-256 of the file's first MAX_BYTES + 1 bytes, read in blocks."""
    sha, left = hashlib.sha256(), MAX_BYTES + 1
    try:
        with open(path, "rb") as fh:
            while left > 0 and (block := fh.read(min(_BLOCK, left))):
                sha.update(block)
                left -= len(block)
    except OSError as exc:
        raise _fail(path, None, f"cannot read: {exc.strerror}") from None
    return sha.digest()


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


_TABLES: OrderedDict[tuple[Any, ...], tuple[int, np.ndarray, np.ndarray]] = OrderedDict()
_TABLES_KEPT = 4
PARSES = [0]
"""How many times this process parsed a reference file (a miss of :func:`reference_table`'s memo)."""


def reference_table(path: str | os.PathLike, p: int, alpha: float) -> tuple[int, np.ndarray, np.ndarray]:
    """(kind, knots, table (p, 3, N)) of :mod:`fuzzy_mujoco.sim.trajectories` for the file at ``path``.

    Parsed and spline-solved once per process for a given file content, p and α: the validator, the
    experiment and every run of a sweep worker share it. The memo (the last :data:`_TABLES_KEPT` files)
    is keyed by the resolved path, the file's inode, size and mtime and a SHA-256 of its content, so an
    edited file is read again. The arrays returned are shared: read them, never write them.
    """
    path = Path(path)
    st = _stat(path)
    key = (os.path.realpath(path), st.st_ino, st.st_size, st.st_mtime_ns, _digest(path), int(p), float(alpha))
    hit = _TABLES.get(key)
    if hit is not None:
        _TABLES.move_to_end(key)
        return hit
    PARSES[0] += 1
    t, vals, derivs, digest = _parse(path, p)
    table = np.zeros((p, 3, t.shape[0]))
    for i in range(p):
        if derivs:
            table[i] = vals[:, i], vals[:, p + i], vals[:, 2 * p + i]
        else:
            table[i, 0], table[i, 1] = smoothing_spline(t, vals[:, i], alpha)
    out = (REF_HERMITE if derivs else REF_SPLINE), t, table
    _TABLES[key[:4] + (digest,) + key[5:]] = out  # under the content parsed, should it have changed since
    while len(_TABLES) > _TABLES_KEPT:
        _TABLES.popitem(last=False)
    return out
