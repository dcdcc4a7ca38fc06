"""Drawing one panel (:class:`~fuzzy_mujoco.viz.plot_panels.Panel`) into a cell of the figure's grid.

A panel is a stack of strips (e above ė, or one strip). A split panel gives each strip two axes: the
transient t ∈ [t0, 2 s] on a narrow axis with its y scale on the left, and the rest of the run on a wide
axis with its own y scale on the right, so neither flattens the other. Axes carry a ``gid`` that says
which they are (``transient``, ``rest`` or ``full``), for tests and for anyone editing the figure.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fuzzy_mujoco.viz import plot_lines as pl
from fuzzy_mujoco.viz import plot_panels as pp
from fuzzy_mujoco.viz.plot_panels import Panel, Strip

Box = tuple[float, float, float, float]
BINS = {"transient": 300, "rest": 700, "full": 900}
"""Envelope bins per axis kind (about one per horizontal pixel pair at the default size)."""
END_MARK: dict[str, Any] = {"color": "#CC0000", "ls": "-.", "lw": 0.9}
"""Vertical line at the last sample of a diverged or interrupted run."""
LIMIT: dict[str, Any] = {"color": pl.GREY, "ls": (0, (5, 3)), "lw": 0.9}
"""The ±limit lines of a torque-limited run."""
SYMLOG_RATIO = 50.0
"""A strip whose largest |value| exceeds this multiple of its 90th percentile gets a symlog y axis."""
END_MARGIN = 0.03
"""Fraction of the time span added after the last sample of a diverged or interrupted run, so its mark shows."""
FONT = {"title": 9, "label": 9, "tick": 7.5, "legend": 8.5}


def _wide_range(strip: Strip, sl: slice) -> float | None:
    """A symlog threshold when a few samples dwarf the rest (a diverging tail), else None.

    Linear if the largest |value| is at most :data:`SYMLOG_RATIO` times the 90th percentile.
    """
    vals = np.concatenate([np.abs(pl.finite(line.y[sl])) for line in strip.lines] or [np.zeros(0)])
    vals = vals[np.isfinite(vals)]
    if vals.size < 10:
        return None
    p90 = float(np.percentile(vals, 90))
    return p90 if p90 > 0 and vals.max() > SYMLOG_RATIO * p90 else None


def symlog_ticks(linthresh: float, vmax: float, per_side: int = 3) -> tuple[float, list[float]]:
    """(threshold, ticks) of a symlog axis: a decade threshold and at most ``per_side`` decades each side of 0."""
    k0 = math.ceil(math.log10(linthresh))
    k1 = max(k0, math.floor(math.log10(vmax)))
    step = max(1, math.ceil((k1 - k0 + 1) / per_side))
    decades = [10.0**k for k in range(k1, k0 - 1, -step)]
    return 10.0**k0, sorted([-d for d in decades] + [0.0] + decades)


def _decade_label(v: float, _pos: Any = None) -> str:
    if v == 0:
        return "0"
    k = round(math.log10(abs(v)))
    return f"{'−' if v < 0 else ''}" + (f"1e{k}" if abs(k) > 2 else f"{abs(v):g}")


def _symlog(ax: Any, strip: Strip, sl: slice, linthresh: float) -> None:
    """A symlog y axis with few, round ticks (a diverging tail over the run's ordinary range)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    vmax = max(float(np.nanmax(np.abs(pl.finite(line.y[sl])))) for line in strip.lines)
    thresh, ticks = symlog_ticks(linthresh, vmax)
    ax.set_yscale("symlog", linthresh=thresh)
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_major_formatter(FuncFormatter(_decade_label))


def _draw_strip(ax: Any, t: np.ndarray, strip: Strip, sl: slice, kind: str) -> None:
    for line in strip.lines:
        pl.draw(ax, t[sl], line.y[sl], line.style, line.label, BINS[kind])
    for k, level in enumerate(strip.hlines):
        ax.axhline(level, label="±limit" if k == 0 else None, **LIMIT)
    linthresh = _wide_range(strip, sl)
    if linthresh is not None:
        _symlog(ax, strip, sl, linthresh)
    ax.tick_params(labelsize=FONT["tick"])
    ax.grid(alpha=0.3, lw=0.5)
    ax.set_gid(kind)


def _break_marks(left: Any, right: Any) -> None:
    """The // marks of a broken time axis, on the facing edges of the two axes."""
    left.spines["right"].set_visible(False)
    right.spines["left"].set_visible(False)
    kw = {
        "marker": [(-1, -1.5), (1, 1.5)],
        "ms": 7,
        "ls": "none",
        "color": "k",
        "mec": "k",
        "mew": 0.8,
        "clip_on": False,
    }
    left.plot([1, 1], [0, 1], transform=left.transAxes, **kw)
    right.plot([0, 0], [0, 1], transform=right.transAxes, **kw)


def strip_boxes(box: Box, n_strips: int, split: bool) -> list[list[Box]]:
    """Axes rectangles (x, y, width, height in inches) of a panel's strips, top strip first.

    One rectangle per strip, or two (transient, rest of run) when ``split``.
    """
    x, y, w, h = box
    right = pp.MARGIN_RIGHT + (pp.RIGHT_SCALE if split else 0.0)
    inner_w = w - pp.MARGIN_LEFT - right
    strip_h = (h - pp.MARGIN_TOP - pp.MARGIN_BOTTOM - (n_strips - 1) * pp.STRIP_GAP) / n_strips
    x0 = x + pp.MARGIN_LEFT
    rows = []
    for r in range(n_strips):
        y0 = y + h - pp.MARGIN_TOP - (r + 1) * strip_h - r * pp.STRIP_GAP
        if split:
            a, b = pp.SPLIT_WIDTHS
            wl = (inner_w - pp.SPLIT_GAP) * a / (a + b)
            rows.append([(x0, y0, wl, strip_h), (x0 + wl + pp.SPLIT_GAP, y0, inner_w - wl - pp.SPLIT_GAP, strip_h)])
        else:
            rows.append([(x0, y0, inner_w, strip_h)])
    return rows


def draw_panel(
    fig: Any, box: Box, panel: Panel, t: np.ndarray, split_at: float | None, end_mark: bool = False
) -> list[Any]:
    """Draw ``panel`` into ``box`` (x, y, width, height in inches); return its axes (strip by strip, left to right).

    Parameters
    ----------
    split_at
        Time (s) where a split panel's transient axis ends and its rest-of-run axis begins; None draws
        every strip on one axis.
    end_mark
        Mark the last sample (a diverged or interrupted run).
    """
    split = panel.split and split_at is not None
    n_strips = len(panel.strips)
    fw, fh = fig.get_size_inches()
    i = int(np.searchsorted(t, float(split_at))) if split and split_at is not None else 0
    pieces = (
        [("transient", slice(0, i + 1)), ("rest", slice(max(i - 1, 0), t.size))]
        if split
        else [("full", slice(0, t.size))]
    )
    axes: list[Any] = []
    first: list[Any] = []
    for r, (strip, rects) in enumerate(zip(panel.strips, strip_boxes(box, n_strips, split))):
        row = [
            fig.add_axes((x / fw, y / fh, w / fw, h / fh), sharex=first[c] if first else None)
            for c, (x, y, w, h) in enumerate(rects)
        ]
        first = first or row
        for ax, (kind, sl) in zip(row, pieces):
            _draw_strip(ax, t, strip, sl, kind)
            if end_mark and t.size and kind != "transient":
                ax.axvline(t[-1], **END_MARK)
        row[0].set_ylabel(strip.ylabel, fontsize=FONT["label"])
        if split:
            row[1].yaxis.tick_right()
            _break_marks(row[0], row[1])
            row[0].set_xlim(t[0], split_at)
            # the rest-of-run axis labels t = split_at; the transient axis stops one tick short of it
            row[0].set_xticks([v for v in np.arange(0.0, split_at, 0.5) if v >= t[0]])
            row[1].set_xlim(split_at, t[-1] + (END_MARGIN * (t[-1] - split_at) if end_mark else 0.0))
        elif t.size and t[-1] > t[0]:
            row[0].set_xlim(t[0], t[-1] + (END_MARGIN * (t[-1] - t[0]) if end_mark else 0.0))
        if t.size == 0:
            row[0].text(
                0.5,
                0.5,
                "no samples recorded",
                transform=row[0].transAxes,
                ha="center",
                va="center",
                fontsize=FONT["label"],
                color=pl.GREY,
            )
        if r < n_strips - 1:
            for ax in row:
                ax.tick_params(labelbottom=False)
        axes.extend(row)
    bottom = axes[-2:] if split else axes[-1:]
    if split:
        bottom[0].set_xlabel("t (s)", fontsize=FONT["label"])
        bottom[1].set_xlabel("t (s)    (y scale on the right)", fontsize=FONT["label"])
    else:
        bottom[0].set_xlabel("t (s)", fontsize=FONT["label"])
    axes[0].set_title(panel.title, fontsize=FONT["title"], loc="left")
    top_right = axes[1] if split else axes[0]
    handles, labels = axes[0].get_legend_handles_labels()
    if labels:
        top_right.legend(
            handles,
            labels,
            fontsize=FONT["legend"],
            loc="lower right",
            bbox_to_anchor=(1.0, 1.0),
            ncol=len(labels),
            frameon=False,
            borderaxespad=0.2,
            handlelength=2.0,
            columnspacing=0.9,
            handletextpad=0.5,
        )
    return axes
