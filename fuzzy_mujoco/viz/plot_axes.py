"""Drawing one panel (:class:`~fuzzy_mujoco.viz.plot_panels.Panel`) into a cell of the figure's grid.

A panel is a stack of strips (e above ė, or one strip). In a run of 2.5 s or more each strip has two
axes: a narrow zoom on the first 2 s (its y scale on the left, fitted to the transient) and the whole
run on one continuous axis (its y scale on the right), on which the zoomed span is shaded. When the
transient dwarfs the rest of the run (the t = 0 kick of u is 68 N·m against |u| ≤ 15 N·m after 2 s),
the whole-run axis is scaled to t ≥ 2 s and says what it leaves off scale ("off scale before t = 2 s:
up to 68.1, see the zoom"), with a triangle at the edge where the curve leaves it. Both axes start a
little before t0, so a value at t = 0 is never hidden under the spine. Axes carry a ``gid``
(``zoom``, ``run`` or ``full``), for tests and for anyone editing the figure.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from fuzzy_mujoco.viz import plot_lines as pl
from fuzzy_mujoco.viz import plot_panels as pp
from fuzzy_mujoco.viz.plot_panels import Panel, Strip

Box = tuple[float, float, float, float]
BINS = {"zoom": 300, "run": 700, "full": 900}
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
LEAD = 0.015
"""Fraction of an axis's time span shown before t0, so a sample at t0 is not drawn on the spine."""
CLIP_RATIO = 3.0
"""The whole-run axis is scaled to t ≥ 2 s when the run's range exceeds this multiple of that part's."""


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


def _symlog(ax: Any, strip: Strip, sl: slice, linthresh: float) -> None:  # sl: the samples drawn
    """A symlog y axis with few, round ticks (a diverging tail over the run's ordinary range)."""
    from matplotlib.ticker import FixedLocator, FuncFormatter, NullLocator

    vmax = max(float(np.nanmax(np.abs(pl.finite(line.y[sl])))) for line in strip.lines)
    thresh, ticks = symlog_ticks(linthresh, vmax)
    ax.set_yscale("symlog", linthresh=thresh)
    ax.yaxis.set_major_locator(FixedLocator(ticks))
    ax.yaxis.set_minor_locator(NullLocator())
    ax.yaxis.set_major_formatter(FuncFormatter(_decade_label))


def _draw_strip(ax: Any, t: np.ndarray, strip: Strip, sl: slice, kind: str, tail: slice | None = None) -> None:
    """Draw ``strip`` over ``sl``; a diverging ``tail`` (default: ``sl``) gets a symlog y axis."""
    for line in strip.lines:
        pl.draw(ax, t[sl], line.y[sl], line.style, line.label, BINS[kind])
    for k, level in enumerate(strip.hlines):
        ax.axhline(level, label="±limit" if k == 0 else None, **LIMIT)
    linthresh = _wide_range(strip, tail or sl)
    if linthresh is not None:
        _symlog(ax, strip, sl, linthresh)
    ax.tick_params(labelsize=FONT["tick"])
    ax.grid(alpha=0.3, lw=0.5)
    ax.set_gid(kind)


def strip_boxes(box: Box, n_strips: int, split: bool) -> list[list[Box]]:
    """Axes rectangles (x, y, width, height in inches) of a panel's strips, top strip first.

    One rectangle per strip, or two (zoom on the first 2 s, whole run) when ``split``.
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


def _lead(t0: float, t1: float) -> float:
    """Room (s) before t0, so a value at t0 (the kick) is drawn clear of the left spine."""
    return LEAD * (t1 - t0) if t1 > t0 else 0.0


def _range(strip: Strip, sl: slice) -> tuple[float, float] | None:
    vals = np.concatenate([pl.finite(line.y[sl]) for line in strip.lines] or [np.zeros(0)])
    vals = vals[np.isfinite(vals)]
    return (float(vals.min()), float(vals.max())) if vals.size else None


def fit_to_rest(ax: Any, strip: Strip, t: np.ndarray, i: int) -> bool:
    """Scale ``ax`` (the whole run) to the samples after index ``i`` when the ones before dwarf them.

    Returns whether it did; the values left off scale are then named on the axis and marked at its edge.
    """
    whole, rest = _range(strip, slice(0, t.size)), _range(strip, slice(i, t.size))
    if whole is None or rest is None:
        return False
    span = max(rest[1] - rest[0], 1e-12 * max(abs(rest[0]), abs(rest[1]), 1.0))
    if (whole[1] - whole[0]) <= CLIP_RATIO * span:
        return False
    lo, hi = rest[0] - 0.08 * span, rest[1] + 0.08 * span
    ax.set_ylim(lo, hi)
    early = slice(0, i)
    for line in strip.lines:
        y = pl.finite(line.y[early])
        for k, edge, marker in ((np.nanargmax, hi, "^"), (np.nanargmin, lo, "v")):
            if np.any(np.isfinite(y)) and (y[k(y)] > hi if edge == hi else y[k(y)] < lo):
                ax.plot([t[k(y)]], [edge], marker=marker, ms=5, color=line.style["color"], clip_on=False, ls="none")
    top, bottom = whole[1] if whole[1] > hi else None, whole[0] if whole[0] < lo else None
    parts = [f"up to {v:.3g}" for v in (top,) if v is not None] + [
        f"down to {v:.3g}" for v in (bottom,) if v is not None
    ]
    ax.text(
        0.99,
        0.96,
        f"off scale before t = {t[i]:.3g} s: {', '.join(parts)} (see the zoom)",
        transform=ax.transAxes,
        ha="right",
        va="top",
        fontsize=FONT["tick"],
        color=pl.GREY,
    )
    return True


def draw_panel(
    fig: Any, box: Box, panel: Panel, t: np.ndarray, split_at: float | None, end_mark: bool = False
) -> list[Any]:
    """Draw ``panel`` into ``box`` (x, y, width, height in inches); return its axes (strip by strip, left to right).

    Parameters
    ----------
    split_at
        End (s) of the zoom on the transient; None draws every strip on one axis without a zoom.
    end_mark
        Mark the last sample (a diverged or interrupted run).
    """
    split = panel.split and split_at is not None
    n_strips = len(panel.strips)
    fw, fh = fig.get_size_inches()
    i = int(np.searchsorted(t, float(split_at))) if split and split_at is not None else 0
    whole = slice(0, t.size)
    pieces = [("zoom", slice(0, i + 1)), ("run", whole)] if split else [("full", whole)]
    t_end = t[-1] if t.size else 0.0
    axes: list[Any] = []
    first: list[Any] = []
    for r, (strip, rects) in enumerate(zip(panel.strips, strip_boxes(box, n_strips, split))):
        row = [
            fig.add_axes((x / fw, y / fh, w / fw, h / fh), sharex=first[c] if first else None)
            for c, (x, y, w, h) in enumerate(rects)
        ]
        first = first or row
        for ax, (kind, sl) in zip(row, pieces):
            _draw_strip(ax, t, strip, sl, kind, slice(i, t.size) if kind == "run" else None)
            if end_mark and t.size and kind != "zoom":
                ax.axvline(t[-1], **END_MARK)
        row[0].set_ylabel(strip.ylabel, fontsize=FONT["label"])
        if t.size and t_end > t[0]:
            right = t_end + (END_MARGIN * (t_end - t[0]) if end_mark else 0.0)
            row[-1].set_xlim(t[0] - _lead(t[0], t_end), right)
        if split and split_at is not None:
            row[1].yaxis.tick_right()
            row[0].set_xlim(t[0] - _lead(t[0], split_at), split_at)
            row[1].axvspan(t[0], split_at, color=pl.GREY, alpha=0.08, lw=0)
            if row[1].get_yscale() == "linear":
                fit_to_rest(row[1], strip, t, i)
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
    if split:
        axes[-2].set_xlabel(f"t (s), first {split_at:g} s", fontsize=FONT["label"])
        axes[-1].set_xlabel("t (s), whole run (y scale on the right)", fontsize=FONT["label"])
    else:
        axes[-1].set_xlabel("t (s)", fontsize=FONT["label"])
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
