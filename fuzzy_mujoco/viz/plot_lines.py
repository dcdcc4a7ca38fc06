"""Lines of a figure: the paper's line styles in colour, and a min/max envelope for chattering signals.

The paper draws the first signal of each panel dotted (e1, u1, ‖θ1‖) and the second solid (ė1, u2,
‖θ2‖). Here the dotted one is also blue and the solid one vermillion (Okabe-Ito, readable by
colour-blind readers), so a panel reads the same printed in grey or on screen.

A sliding-mode term (K0 Sign(S), controller 3 especially) makes u switch at the step rate: drawn sample
by sample, 10^5 points fill the panel with ink and u1 hides u2. Each series is cut into bins of equal
length; the bin's min-max range is a band (how hard it chatters) and the bin mean a line (the
equivalent control), drawn in the series' style on top of the band. The solid series' band is filled
and translucent, the dotted series' band only outlined, so two overlapping bands do not mix colours.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

BLUE, VERMILLION, GREY = "#0072B2", "#D55E00", "#555555"
FIRST: dict[str, Any] = {"color": BLUE, "ls": ":", "lw": 1.6, "band": "edges"}
"""The paper's dotted line (e_i, u1, ‖θ1‖); its min-max band is outlined, not filled."""
SECOND: dict[str, Any] = {"color": VERMILLION, "ls": "-", "lw": 1.1, "band": "fill"}
"""The paper's solid line (ė_i, u2, ‖θ2‖, N(ζ), ζ); its min-max band is filled."""
REFERENCE: dict[str, Any] = {"color": "k", "ls": "--", "lw": 0.9}
"""The reference y_d, under the output it is tracked by."""
BAND_ALPHA = 0.18
"""Opacity of the min-max band."""
EDGE: dict[str, Any] = {"lw": 0.4, "alpha": 0.8, "ls": "-"}
"""The band's edges, thin lines in the series' colour, so two overlapping bands stay apart."""
EDGE_MIN = 0.02
"""Edges are drawn only where the band is wider than this fraction of the series' range."""
MARKERS_BELOW = 50
"""Series with fewer samples than this get a marker on each sample (a 1-row run still shows a point)."""


def finite(y: np.ndarray) -> np.ndarray:
    """``y`` as float with ±inf replaced by NaN (matplotlib leaves a gap; limits ignore it)."""
    y = np.array(y, dtype=float)
    y[~np.isfinite(y)] = np.nan
    return y


def envelope(t: np.ndarray, y: np.ndarray, bins: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(t_mid, lo, mean, hi) of ``y`` over ``bins`` consecutive blocks of (nearly) equal sample count.

    With fewer than ``2·bins`` samples the series is returned as it is (lo = mean = hi = y). NaN samples
    are skipped; a block with no finite sample gives NaN (a gap).
    """
    t, y = np.asarray(t, float), finite(y)
    n = t.size
    if n < 2 * bins:
        return t, y, y, y
    starts = np.linspace(0, n, bins + 1).astype(int)[:-1]  # block sizes differ by at most one sample
    counts = np.diff(np.append(starts, n))
    ok = np.isfinite(y)
    lo, hi = np.fmin.reduceat(y, starts), np.fmax.reduceat(y, starts)  # fmin/fmax skip NaN
    k = np.add.reduceat(ok.astype(float), starts)
    with np.errstate(invalid="ignore", divide="ignore"):
        mean = np.add.reduceat(np.where(ok, y, 0.0), starts) / k
    mean[k == 0] = np.nan
    return np.add.reduceat(t, starts) / counts, lo, mean, hi


def draw(ax: Any, t: np.ndarray, y: np.ndarray, style: dict[str, Any], label: str | None, bins: int) -> None:
    """Draw ``y(t)`` on ``ax``: band + mean line when long, markers when very short."""
    tm, lo, mean, hi = envelope(t, y, bins)
    kw = dict(style)
    band = kw.pop("band", "fill")
    if t.size < MARKERS_BELOW:
        kw.update(marker="o", ms=3)
    if tm.size < t.size:
        if band == "fill":  # one band filled, the other outlined: where they overlap both stay legible
            ax.fill_between(tm, lo, hi, color=style["color"], alpha=BAND_ALPHA, lw=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            span = np.nanmax(hi) - np.nanmin(lo) if np.any(np.isfinite(hi)) else 0.0
        thin = ~(hi - lo > EDGE_MIN * span)  # where the band is no wider than the line, draw no edges
        for edge in (lo, hi):
            ax.plot(tm, np.where(thin, np.nan, edge), color=style["color"], **EDGE)
    ax.plot(tm, mean, label=label, **kw)
