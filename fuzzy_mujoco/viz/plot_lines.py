"""Lines of a figure: the paper's line styles in colour, and a min/max envelope for chattering signals.

The paper draws the first signal of each panel dotted (e1, u1, ‖θ1‖) and the second solid (ė1, u2,
‖θ2‖). Here the dotted one is also blue and the solid one vermillion (Okabe-Ito, readable by
colour-blind readers), so a panel reads the same printed in grey or on screen.

A sliding-mode term (K0 Sign(S), controller 3 especially) makes u switch at the step rate: drawn sample
by sample, 10^5 points fill the panel with ink and u1 hides u2. Each series is cut into bins of equal
length; the bin's min-max range is a translucent band (how hard it chatters) and the bin mean a line
(the equivalent control), drawn in the series' style on top of the band.
"""

from __future__ import annotations

import warnings
from typing import Any

import numpy as np

BLUE, VERMILLION, GREY = "#0072B2", "#D55E00", "#555555"
FIRST: dict[str, Any] = {"color": BLUE, "ls": ":", "lw": 1.6}
"""The paper's dotted line (e_i, u1, ‖θ1‖)."""
SECOND: dict[str, Any] = {"color": VERMILLION, "ls": "-", "lw": 1.1}
"""The paper's solid line (ė_i, u2, ‖θ2‖, N(ζ), ζ)."""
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
    """(t_mid, lo, mean, hi) of ``y`` over ``bins`` blocks of equal sample count.

    With fewer than ``2·bins`` samples the series is returned as it is (lo = mean = hi = y). NaN samples
    are skipped; an all-NaN block gives NaN (a gap).
    """
    t, y = np.asarray(t, float), finite(y)
    n = t.size
    if n < 2 * bins:
        return t, y, y, y
    size = n // bins
    m = size * bins
    tb, yb = t[:m].reshape(bins, size), y[:m].reshape(bins, size)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)  # all-NaN blocks of a diverged tail
        lo, mean, hi = np.nanmin(yb, axis=1), np.nanmean(yb, axis=1), np.nanmax(yb, axis=1)
    tm = tb.mean(axis=1)
    if m < n:  # the leftover samples form one more, shorter block: the plot reaches the last sample
        rest = y[m:]
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            extra = (np.nanmin(rest), np.nanmean(rest), np.nanmax(rest))
        tm = np.append(tm, t[m:].mean())
        lo, mean, hi = np.append(lo, extra[0]), np.append(mean, extra[1]), np.append(hi, extra[2])
    return tm, lo, mean, hi


def draw(ax: Any, t: np.ndarray, y: np.ndarray, style: dict[str, Any], label: str | None, bins: int) -> None:
    """Draw ``y(t)`` on ``ax``: band + mean line when long, markers when very short."""
    tm, lo, mean, hi = envelope(t, y, bins)
    kw = dict(style)
    if t.size < MARKERS_BELOW:
        kw.update(marker="o", ms=3)
    if tm.size < t.size:
        ax.fill_between(tm, lo, hi, color=style["color"], alpha=BAND_ALPHA, lw=0)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)
            span = np.nanmax(hi) - np.nanmin(lo) if np.any(np.isfinite(hi)) else 0.0
        thin = ~(hi - lo > EDGE_MIN * span)  # where the band is no wider than the line, draw no edges
        for edge in (lo, hi):
            ax.plot(tm, np.where(thin, np.nan, edge), color=style["color"], **EDGE)
    ax.plot(tm, mean, label=label, **kw)
