"""Sweep figures of :mod:`fuzzy_mujoco.study.compare` (matplotlib, the optional ``plot`` extra).

- :func:`line_plot`: a metric against one grid key, one line per value of the other swept keys
  (colour for the first, line style for the second; further keys and the samples of a point are
  averaged, and the legend says over what), with the min-max band when few lines are drawn.
- :func:`heatmap`: the mean metric for two grid keys (averaged over the others, as the colour bar says).
- :func:`box_plot`: one box per grid point over its samples; :func:`scatter`: the metric against a
  sampled key, one colour per grid point.

Every axis names its quantity and unit (:mod:`fuzzy_mujoco.study.labels`); a parameter grid or a metric
spanning a decade or more is drawn on a log axis; the tracking tolerance is drawn on figures of the
metric it bounds (``rms_error_tail``). PNGs go through :func:`fuzzy_mujoco.io.safe_write.atomic_write_bytes`.
"""

from __future__ import annotations

import io
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.study import labels as lb

DPI = 120
DECADE = 10.0
"""A positive range whose max/min is at least this is drawn on a log axis."""
MAX_BANDS = 4
"""Line plots with more lines than this draw no min-max bands (they would hide each other)."""
STYLES = ("-", "--", ":", "-.")
TOLERANCE: dict[str, Any] = {"color": "#555555", "ls": (0, (5, 3)), "lw": 1.0}


@dataclass
class Context:
    """What the words of a sweep's figures depend on: the plant's units, the types, the tolerance."""

    units: tuple[str, str] = ("rad", "N·m")
    plant: str = "arm"
    controller: str = "direct"
    tolerance: float | None = 0.05

    def metric(self, column: str) -> str:
        return lb.metric_label(column, self.units)

    def key(self, path: str) -> str:
        return lb.key_label(path, self.plant, self.controller)


def _plt():
    from fuzzy_mujoco.viz.plotting import _pyplot

    return _pyplot()


def save(fig: Any, path: Path, tight: bool = True) -> Path:
    """Write ``fig`` as PNG to ``path`` (atomically) and close it."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, **({"bbox_inches": "tight"} if tight else {}))
    _plt().close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def _num(v: Any) -> float | None:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _ordered(values: list[Any]) -> list[Any]:
    uniq = list(dict.fromkeys(values))
    return sorted(uniq) if all(_num(v) is not None for v in uniq) else uniq


def _metric(rows: list[dict[str, Any]], metric: str) -> np.ndarray:
    """The metric of each row; NaN where the run did not complete (a diverged run's figures cover only
    the time it reached, so they are left out of means, bands and boxes)."""
    return np.array(
        [
            _num(r.get(metric)) if _num(r.get(metric)) is not None and r.get("status") == "completed" else np.nan
            for r in rows
        ]
    )


def spans_decades(values: Any) -> bool:
    """Whether finite ``values`` are all positive and max/min ≥ :data:`DECADE` (draw them on a log axis)."""
    v = np.asarray([x for x in np.ravel(np.asarray(values, dtype=float)) if np.isfinite(x)])
    return bool(v.size and v.min() > 0 and v.max() / v.min() >= DECADE)


def log_spaced(values: Any) -> bool:
    """Whether parameter ``values`` are log-spaced: positive, spanning a decade, and more even in log than
    in linear steps (γ = 50, 200, 500, 1000, 2000 is; 1, 5, 10 or uniform samples of [0, 0.5] are not)."""
    v = np.unique(np.asarray([x for x in np.ravel(np.asarray(values, dtype=float)) if np.isfinite(x)]))
    if v.size < 3 or not spans_decades(v):
        return bool(v.size == 2 and spans_decades(v))
    lin, log = np.diff(v), np.diff(np.log(v))
    return bool(np.std(log) / np.mean(log) < np.std(lin) / np.mean(lin))


def _tolerance(ax: Any, metric: str, ctx: Context, vertical: bool = False) -> None:
    if ctx.tolerance is None or lb.split_column(metric)[0] not in lb.TOLERANCE_METRICS:
        return
    unit = lb.metric_unit(metric, ctx.units)
    label = f"tracking tolerance {ctx.tolerance:g} {unit}".rstrip()
    (ax.axvline if vertical else ax.axhline)(ctx.tolerance, label=label, **TOLERANCE)


def _name(keys: list[str], pt: tuple) -> str:
    return ", ".join(f"{k.rsplit('.', 1)[-1]}={lb.format_value(v).rsplit('/', 1)[-1]}" for k, v in zip(keys, pt))


def line_plot(table: list[dict[str, Any]], key: str, metric: str, path: Path, others: list[str], ctx: Context) -> Path:
    """The metric against ``key``: one line per value of the first two ``others`` (see the module docstring)."""
    plt = _plt()
    xs = _ordered([r.get(key) for r in table])
    shown, averaged = others[:2], others[2:]
    groups = list(dict.fromkeys(tuple(r.get(k) for k in shown) for r in table))
    firsts = _ordered([g[0] for g in groups]) if shown else []
    seconds = _ordered([g[1] for g in groups]) if len(shown) > 1 else []
    numeric = all(_num(x) is not None for x in xs)
    pos = [float(x) for x in xs] if numeric else list(range(len(xs)))
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    per_point = max(
        sum(1 for r in table if r.get(key) == xs[0] and tuple(r.get(k) for k in shown) == g) for g in groups
    )
    plotted: list[float] = []
    for g in sorted(
        groups, key=lambda g: ([firsts.index(g[0])] if shown else []) + ([seconds.index(g[1])] if seconds else [])
    ):
        mean, lo, hi = [], [], []
        for x in xs:
            v = _metric([r for r in table if r.get(key) == x and tuple(r.get(k) for k in shown) == g], metric)
            v = v[np.isfinite(v)]
            mean.append(v.mean() if v.size else np.nan)
            lo.append(v.min() if v.size else np.nan)
            hi.append(v.max() if v.size else np.nan)
        colour = f"C{firsts.index(g[0]) % 10}" if shown else "C0"
        style = STYLES[seconds.index(g[1]) % len(STYLES)] if seconds else "-"
        ax.plot(pos, mean, marker="o", ms=3, ls=style, color=colour, label=_name(shown, g) or None)
        if per_point > 1 and len(groups) <= MAX_BANDS:
            ax.fill_between(pos, lo, hi, color=colour, alpha=0.15, lw=0)
            plotted += lo + hi
        plotted += mean
    _tolerance(ax, metric, ctx)
    if not numeric:
        ax.set_xticks(pos, [str(x).rsplit("/", 1)[-1] for x in xs], rotation=30, ha="right", fontsize=7)
    elif log_spaced(pos):
        ax.set_xscale("log")
    if spans_decades(plotted):
        ax.set_yscale("log")
    ax.set_xlabel(ctx.key(key))
    ax.set_ylabel(ctx.metric(metric))
    ax.grid(alpha=0.3, which="both", lw=0.4)
    over = [*averaged, *(["samples"] if per_point > 1 else [])]
    title = (
        ("mean over " + ", ".join(over) + ("; band: min-max" if per_point > 1 and len(groups) <= MAX_BANDS else ""))
        if over
        else None
    )
    if ax.get_legend_handles_labels()[1]:
        fig.legend(loc="outside right upper", fontsize=7, title=title, title_fontsize=7, frameon=False)
    elif title:
        ax.set_title(title, fontsize=8)
    return save(fig, path)


def _text_colour(rgba: Any) -> str:
    """Black or white, whichever contrasts more with the cell (WCAG relative luminance; equal at 0.179)."""
    r, g, b = (c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgba[:3])
    return "k" if 0.2126 * r + 0.7152 * g + 0.0722 * b > 0.179 else "w"


def heatmap(
    table: list[dict[str, Any]], keys: list[str], metric: str, path: Path, ctx: Context, others: list[str]
) -> Path:
    """The mean metric over samples (and over ``others``, the further grid keys) for two grid keys."""
    plt = _plt()
    from matplotlib.colors import LogNorm, Normalize

    ys, xs = _ordered([r.get(keys[0]) for r in table]), _ordered([r.get(keys[1]) for r in table])
    grid = np.full((len(ys), len(xs)), np.nan)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            v = _metric([r for r in table if r.get(keys[0]) == y and r.get(keys[1]) == x], metric)
            v = v[np.isfinite(v)]
            grid[i, j] = v.mean() if v.size else np.nan
    fig, ax = plt.subplots(figsize=(2.2 + 0.9 * len(xs), 1.2 + 0.6 * len(ys)), layout="constrained")
    finite = grid[np.isfinite(grid)]
    norm: Any = Normalize(finite.min(), finite.max()) if finite.size else None
    if spans_decades(finite):
        norm = LogNorm(finite.min(), finite.max())  # errors spanning decades: a log colour scale
    im = ax.imshow(grid, aspect="auto", cmap="viridis", norm=norm)
    for (i, j), v in np.ndenumerate(grid):
        colour = _text_colour(im.cmap(im.norm(v))) if np.isfinite(v) else "k"
        ax.text(
            j, i, f"{v:.3g}" if np.isfinite(v) else "none completed", ha="center", va="center", fontsize=7, color=colour
        )
    ax.set_xticks(range(len(xs)), [lb.format_value(x).rsplit("/", 1)[-1] for x in xs], fontsize=7)
    ax.set_yticks(range(len(ys)), [lb.format_value(y).rsplit("/", 1)[-1] for y in ys], fontsize=7)
    ax.set_xlabel(ctx.key(keys[1]))
    ax.set_ylabel(ctx.key(keys[0]))
    over = ", ".join([*others, "samples"]) if others else "samples"
    fig.colorbar(im, ax=ax, label=f"mean {ctx.metric(metric)}\nover {over} (completed runs)")
    return save(fig, path)


def box_plot(table: list[dict[str, Any]], keys: list[str], metric: str, path: Path, ctx: Context) -> Path:
    """One box per grid point over its samples (log scale when the boxes span decades)."""
    plt = _plt()
    points = list(dict.fromkeys(tuple(r.get(k) for k in keys) for r in table))
    data = []
    for pt in points:
        v = _metric([r for r in table if tuple(r.get(k) for k in keys) == pt], metric)
        data.append(v[np.isfinite(v)])
    fig, ax = plt.subplots(figsize=(max(5, 0.5 * len(points)), 3.8), layout="constrained")
    ax.boxplot(data, showfliers=True)
    ax.set_xticks(range(1, len(points) + 1), [_name(keys, pt) for pt in points], rotation=45, ha="right", fontsize=7)
    if spans_decades(np.concatenate(data) if data else []):
        ax.set_yscale("log")
    _tolerance(ax, metric, ctx)
    ax.set_ylabel(ctx.metric(metric))
    ax.set_xlabel(", ".join(ctx.key(k) for k in keys))
    ax.grid(alpha=0.3, which="both", lw=0.4)
    if ax.get_legend_handles_labels()[1]:
        ax.legend(fontsize=7)
    return save(fig, path)


def scatter(table: list[dict[str, Any]], sampled: str, grid: list[str], metric: str, path: Path, ctx: Context) -> Path:
    """The metric against one sampled key, one colour per grid point; diverged or failed runs as crosses."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(7, 4), layout="constrained")
    points = list(dict.fromkeys(tuple(r.get(k) for k in grid) for r in table))
    xs: list[float] = []
    for k, pt in enumerate(points):
        rows = [r for r in table if tuple(r.get(g) for g in grid) == pt]
        x = np.array([_num(r.get(sampled)) if _num(r.get(sampled)) is not None else np.nan for r in rows])
        xs += list(x)
        y = _metric(rows, metric)
        ok = np.array([r.get("status") == "completed" for r in rows])
        name = _name(grid, pt) or "all"
        ax.plot(x[ok], y[ok], "o", ms=3, color=f"C{k % 10}", label=name)
        if (~ok).any():
            top = np.nanmax(y[ok]) if ok.any() else 1.0
            ax.plot(x[~ok], np.full((~ok).sum(), top), "x", color=f"C{k % 10}", label=f"{name}: not completed")
    _tolerance(ax, metric, ctx)
    if log_spaced(xs):
        ax.set_xscale("log")
    ax.set_xlabel(ctx.key(sampled))
    ax.set_ylabel(ctx.metric(metric))
    ax.set_yscale("log")
    ax.grid(alpha=0.3, which="both", lw=0.4)
    fig.legend(loc="outside right upper", fontsize=7, frameon=False)
    return save(fig, path)


def sweep_figures(
    table: list[dict[str, Any]],
    grid: list[str],
    sampled: list[str],
    metric: str,
    out: Path,
    stem: str,
    ctx: Context | None = None,
) -> list[Path]:
    """Every figure of one sweep (see the module docstring); the files written."""
    ctx = ctx or Context()
    safe = metric.replace("/", "_")
    written = []
    if len(grid) >= 2:
        written.append(heatmap(table, grid[:2], metric, out / f"{stem}_{safe}_heatmap.png", ctx, grid[2:]))
    for k in grid:
        others = [g for g in grid if g != k]
        written.append(line_plot(table, k, metric, out / f"{stem}_{safe}_vs_{k}.png", others, ctx))
    counts: dict[tuple, int] = {}
    for r in table:
        pt = tuple(r.get(k) for k in grid)
        counts[pt] = counts.get(pt, 0) + 1
    if counts and max(counts.values()) > 1:
        written.append(box_plot(table, grid, metric, out / f"{stem}_{safe}_box.png", ctx))
    for k in sampled:
        written.append(scatter(table, k, grid, metric, out / f"{stem}_{safe}_vs_{k}.png", ctx))
    return written
