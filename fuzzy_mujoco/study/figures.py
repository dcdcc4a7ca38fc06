"""Figures of :mod:`fuzzy_mujoco.study.compare` (matplotlib, the optional ``plot`` extra).

- :func:`overlay_figure`: several runs on shared axes: e_i and u_i per output, ‖θ_i‖, and N(ζ) when a
  run has it; the legend says what differs between the runs.
- :func:`sweep_figures`: a metric against the swept parameters: a line plot (mean over samples, with
  the min-max band) for one grid key, a heatmap of the mean for two, box plots over the samples of each
  grid point when a point has several, and a scatter of the metric against each sampled key.
Every figure is written as PNG through :func:`fuzzy_mujoco.io.safe_write.atomic_write_bytes`.
"""

from __future__ import annotations

import io
import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_mujoco.io.safe_write import atomic_write_bytes

DPI = 120


def _plt():
    from fuzzy_mujoco.viz.plotting import _pyplot

    return _pyplot()


def _save(fig: Any, path: Path) -> Path:
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=DPI, bbox_inches="tight")
    _plt().close(fig)
    return atomic_write_bytes(path, buf.getvalue())


def overlay_figure(runs: list[tuple[str, Mapping[str, np.ndarray]]], out: Path) -> list[Path]:
    """``overlay.png``: e_i, u_i (per output), ‖θ_i‖ and N(ζ) of every run against t (s)."""
    plt = _plt()
    p = max(np.shape(s["e"])[1] for _, s in runs)
    panels = [("e", i, f"e{i + 1} (rad)") for i in range(p)] + [("u", i, f"u{i + 1} (N·m)") for i in range(p)]
    if any("theta_norm" in s for _, s in runs):
        panels += [("theta_norm", i, f"‖θ{i + 1}‖") for i in range(p)]
    if any("N" in s for _, s in runs):
        panels.append(("N", 0, "N(ζ)"))
    cols = 2
    rows = math.ceil(len(panels) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(10, 2.4 * rows), sharex=True, squeeze=False)
    for ax, (key, i, title) in zip(axes.flat, panels):
        for name, s in runs:
            if key in s and len(s[key]):
                v = np.asarray(s[key], float).reshape(len(s["t"]), -1)
                if i < v.shape[1]:
                    ax.plot(s["t"], v[:, i], lw=0.8, label=name)
        ax.set_ylabel(title)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(panels) :]:
        ax.axis("off")
    for ax in axes[-1]:
        ax.set_xlabel("t (s)")
    handles, names = axes.flat[0].get_legend_handles_labels()
    fig.legend(
        handles,
        names,
        loc="upper center",
        ncol=min(3, len(names)),
        fontsize=7,
        bbox_to_anchor=(0.5, 1.0 + 0.02 * math.ceil(len(names) / 3)),
    )
    fig.tight_layout()
    return [_save(fig, out / "overlay.png")]


def _num(v: Any) -> float | None:
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else None


def _ordered(values: list[Any]) -> list[Any]:
    uniq = list(dict.fromkeys(values))
    if all(_num(v) is not None for v in uniq):
        return sorted(uniq)
    return uniq


def _metric(rows: list[dict[str, Any]], metric: str) -> np.ndarray:
    """The metric of each row; NaN where the run did not complete (a diverged run's figures cover only
    the time it reached, so they are left out of means, bands and boxes)."""
    return np.array(
        [
            _num(r.get(metric)) if _num(r.get(metric)) is not None and r.get("status") == "completed" else np.nan
            for r in rows
        ]
    )


def line_plot(table: list[dict[str, Any]], key: str, metric: str, path: Path) -> Path:
    """The metric against one grid key: mean over samples with the min-max band (failed runs left out)."""
    plt = _plt()
    xs = _ordered([r.get(key) for r in table])
    mean, lo, hi = [], [], []
    for x in xs:
        v = _metric([r for r in table if r.get(key) == x], metric)
        v = v[np.isfinite(v)]
        mean.append(v.mean() if v.size else np.nan)
        lo.append(v.min() if v.size else np.nan)
        hi.append(v.max() if v.size else np.nan)
    fig, ax = plt.subplots(figsize=(6, 3.5))
    numeric = all(_num(x) is not None for x in xs)
    pos = [float(x) for x in xs] if numeric else list(range(len(xs)))
    ax.plot(pos, mean, "o-", label="mean over samples")
    ax.fill_between(pos, lo, hi, alpha=0.25, label="min-max")
    if not numeric:
        ax.set_xticks(pos, [str(x) for x in xs], rotation=30, ha="right", fontsize=7)
    elif min(pos) > 0 and max(pos) / min(pos) > 50:
        ax.set_xscale("log")
    ax.set_xlabel(key)
    ax.set_ylabel(metric)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    return _save(fig, path)


def heatmap(table: list[dict[str, Any]], keys: list[str], metric: str, path: Path) -> Path:
    """The mean metric over samples (and over any further grid keys) for two grid keys."""
    plt = _plt()
    ys, xs = _ordered([r.get(keys[0]) for r in table]), _ordered([r.get(keys[1]) for r in table])
    grid = np.full((len(ys), len(xs)), np.nan)
    for i, y in enumerate(ys):
        for j, x in enumerate(xs):
            v = _metric([r for r in table if r.get(keys[0]) == y and r.get(keys[1]) == x], metric)
            v = v[np.isfinite(v)]
            grid[i, j] = v.mean() if v.size else np.nan
    fig, ax = plt.subplots(figsize=(1.2 + 0.9 * len(xs), 1.0 + 0.6 * len(ys)))
    finite = grid[np.isfinite(grid)]
    norm = None
    if finite.size and finite.min() > 0 and finite.max() / finite.min() > 100:
        from matplotlib.colors import LogNorm

        norm = LogNorm(finite.min(), finite.max())  # errors spanning decades: a log colour scale
    im = ax.imshow(grid, aspect="auto", cmap="viridis", norm=norm)
    for (i, j), v in np.ndenumerate(grid):
        ax.text(
            j,
            i,
            "none completed" if not np.isfinite(v) else f"{v:.3g}",
            ha="center",
            va="center",
            fontsize=6,
            color="w" if np.isfinite(v) else "k",
        )
    ax.set_xticks(range(len(xs)), [str(x) for x in xs], fontsize=7)
    ax.set_yticks(range(len(ys)), [str(y) for y in ys], fontsize=7)
    ax.set_xlabel(keys[1])
    ax.set_ylabel(keys[0])
    fig.colorbar(im, ax=ax, label=f"mean {metric} (completed runs)")
    return _save(fig, path)


def box_plot(table: list[dict[str, Any]], keys: list[str], metric: str, path: Path) -> Path:
    """One box per grid point over its samples."""
    plt = _plt()
    points = list(dict.fromkeys(tuple(r.get(k) for k in keys) for r in table))
    data = []
    for pt in points:
        v = _metric([r for r in table if tuple(r.get(k) for k in keys) == pt], metric)
        data.append(v[np.isfinite(v)])
    fig, ax = plt.subplots(figsize=(max(5, 0.5 * len(points)), 3.5))
    ax.boxplot(data, showfliers=True)
    names = [", ".join(str(x).rsplit("/", 1)[-1] for x in pt) for pt in points]
    ax.set_xticks(range(1, len(points) + 1), names, rotation=45, ha="right", fontsize=7)
    ax.set_ylabel(metric)
    ax.set_xlabel(", ".join(keys))
    ax.grid(alpha=0.3)
    return _save(fig, path)


def scatter(table: list[dict[str, Any]], sampled: str, grid: list[str], metric: str, path: Path) -> Path:
    """The metric against one sampled key, one colour per grid point; diverged or failed runs as crosses."""
    plt = _plt()
    fig, ax = plt.subplots(figsize=(6, 3.5))
    points = list(dict.fromkeys(tuple(r.get(k) for k in grid) for r in table))
    for pt in points:
        rows = [r for r in table if tuple(r.get(k) for k in grid) == pt]
        x = np.array([_num(r.get(sampled)) or np.nan for r in rows])
        y = _metric(rows, metric)
        ok = np.array([r.get("status") == "completed" for r in rows])
        name = ", ".join(str(v).rsplit("/", 1)[-1] for v in pt) or "all"
        line = ax.plot(x[ok], y[ok], "o", ms=3, label=name)[0]
        if (~ok).any():
            top = np.nanmax(y[ok]) if ok.any() else 1.0
            ax.plot(x[~ok], np.full((~ok).sum(), top), "x", color=line.get_color(), label=f"{name}: not completed")
    ax.set_xlabel(sampled)
    ax.set_ylabel(metric)
    ax.set_yscale("log")
    ax.grid(alpha=0.3)
    ax.legend(fontsize=6)
    return _save(fig, path)


def sweep_figures(
    table: list[dict[str, Any]], grid: list[str], sampled: list[str], metric: str, out: Path, stem: str
) -> list[Path]:
    """Every figure of one sweep (see the module docstring); the files written."""
    safe = metric.replace("/", "_")
    written = []
    if len(grid) == 1:
        written.append(line_plot(table, grid[0], metric, out / f"{stem}_{safe}_vs_{grid[0]}.png"))
    elif len(grid) >= 2:
        written.append(heatmap(table, grid[:2], metric, out / f"{stem}_{safe}_heatmap.png"))
        for k in grid:
            written.append(line_plot(table, k, metric, out / f"{stem}_{safe}_vs_{k}.png"))
    counts: dict[tuple, int] = {}
    for r in table:
        pt = tuple(r.get(k) for k in grid)
        counts[pt] = counts.get(pt, 0) + 1
    if counts and max(counts.values()) > 1:
        written.append(box_plot(table, grid, metric, out / f"{stem}_{safe}_box.png"))
    for k in sampled:
        written.append(scatter(table, k, grid, metric, out / f"{stem}_{safe}_vs_{k}.png"))
    return written
