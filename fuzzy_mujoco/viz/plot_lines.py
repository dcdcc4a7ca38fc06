"""Lines of a figure: the paper's line styles in colour, and a min/max envelope for chattering signals.

A colour means one thing in the whole figure: the output (link) a signal belongs to, blue for output
1 and vermillion for output 2 (Okabe-Ito, readable by colour-blind readers); black for a signal of no
one output (N(ζ), ζ). Where two outputs share an axis (u, ‖θ‖) output 1 is also dotted and output 2
solid, as the paper draws them, so the panel reads the same printed in grey.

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
OUTPUT_COLOURS = (BLUE, VERMILLION)
SCALAR: dict[str, Any] = {"color": "k", "ls": "-", "lw": 1.1, "band": "fill"}
"""A signal of no one output (N(ζ), ζ)."""


def output_style(i: int) -> dict[str, Any]:
    """Output ``i``'s colour, solid, band filled (a signal alone on its axis, e.g. e_i or ė_i)."""
    colour = OUTPUT_COLOURS[i] if i < len(OUTPUT_COLOURS) else f"C{i}"
    return {"color": colour, "ls": "-", "lw": 1.1, "band": "fill"}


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
    if 0 < tm.size < t.size:  # the line starts at the first sample itself: a kick at t0 is not averaged away
        y0 = finite(y[:1])
        tm, lo, mean, hi = (np.concatenate([a, b]) for a, b in ((t[:1], tm), (y0, lo), (y0, mean), (y0, hi)))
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
