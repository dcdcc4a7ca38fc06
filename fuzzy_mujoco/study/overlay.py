"""``overlay.png`` of ``compare``: several runs on shared time axes, one colour per run in every panel.

Panels, two per row: e_i and u_i per output, ‖θ_i‖ when a run has θ, N(ζ) when a run has ζ (only
the runs that have it, each in its own colour). A long series is drawn as bin means over a light
min-max band (:func:`fuzzy_mujoco.viz.plot_lines.envelope`), so a chattering u does not hide the others. Every panel's y axis names its quantity and unit (the
plant's), and the lowest panel of each column carries the time ticks and ``t (s)``. The legend is a
row of its own below the panels, inside the figure's width (labels wrap rather than widen it).
"""

from __future__ import annotations

import math
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

FIG_WIDTH = 10.0
"""inches; the PNG is ``FIG_WIDTH · DPI`` pixels wide whatever the labels."""
PANEL_HEIGHT = 2.2
"""inches per row of panels."""
LABEL_CHARS = 60
"""Characters per legend line before a label wraps (two columns of legend fit the width at 7 pt)."""


def run_colour(k: int, n: int) -> Any:
    """The colour of run ``k`` of ``n``: matplotlib's ten-colour cycle, a continuous map beyond ten runs."""
    if n <= 10:
        return f"C{k}"
    from matplotlib import colormaps

    return colormaps["turbo"](k / max(1, n - 1))


BINS = 900
"""A series longer than twice this is drawn as its bin means (the line) and min-max range (a light band)."""


def _draw(ax: Any, t: np.ndarray, y: np.ndarray, colour: Any, label: str) -> Any:
    """One run's series: the samples, or for a long (chattering) series bin means over a min-max band."""
    from fuzzy_mujoco.viz.plot_lines import envelope

    tm, lo, mean, hi = envelope(t, y, BINS)
    if tm.size < t.size:
        ax.fill_between(tm, lo, hi, color=colour, alpha=0.15, lw=0)
        tm, mean = np.concatenate([t[:1], tm]), np.concatenate([y[:1], mean])  # the first sample itself
    (line,) = ax.plot(tm, mean, lw=0.8, color=colour, label=label)
    return line


def panels(runs: Sequence[tuple[str, Mapping[str, np.ndarray]]], units: tuple[str, str]) -> list[tuple[str, int, str]]:
    """(series key, column, y label) of each panel, in order."""
    p = max(int(np.shape(s["e"])[1]) if np.ndim(s["e"]) == 2 else 1 for _, s in runs)
    out = [("e", i, f"e{i + 1} ({units[0]})") for i in range(p)] + [
        ("u", i, f"u{i + 1} ({units[1]})") for i in range(p)
    ]
    if any("theta_norm" in s for _, s in runs):
        out += [("theta_norm", i, f"‖θ{i + 1}‖ ({units[1]})") for i in range(p)]
    if any("N" in s for _, s in runs):
        out.append(("N", 0, "N(ζ) (–)"))
    return out


def make_overlay(runs: Sequence[tuple[str, Mapping[str, np.ndarray]]], units: tuple[str, str] = ("rad", "N·m")) -> Any:
    """The overlay Figure of ``runs`` ((label, series) each); ``units`` = (output unit, input unit)."""
    from fuzzy_mujoco.viz.plotting import _pyplot

    plt = _pyplot()
    spec = panels(runs, units)
    cols = 2
    rows = math.ceil(len(spec) / cols)
    wrapped = ["\n".join(textwrap.wrap(name, LABEL_CHARS)) or name for name, _ in runs]
    ncol = 2 if len(runs) > 1 else 1
    legend_lines = sum(
        max(wrapped[k].count("\n") + 1 for k in range(r, min(r + ncol, len(runs)))) for r in range(0, len(runs), ncol)
    )
    fig = plt.figure(figsize=(FIG_WIDTH, PANEL_HEIGHT * rows + 0.25 + 0.16 * legend_lines), layout="constrained")
    axes = fig.subplots(rows, cols, sharex=True, squeeze=False)
    handles: dict[int, Any] = {}
    for ax, (key, i, ylabel) in zip(axes.flat, spec):
        for k, (_, s) in enumerate(runs):
            if key not in s or not len(s[key]):
                continue
            v = np.asarray(s[key], float).reshape(len(s["t"]), -1)
            if i < v.shape[1]:
                handles.setdefault(
                    k, _draw(ax, np.asarray(s["t"], float), v[:, i], run_colour(k, len(runs)), wrapped[k])
                )
        ax.set_ylabel(ylabel)
        ax.grid(alpha=0.3)
    for ax in axes.flat[len(spec) :]:
        ax.set_visible(False)
    for c in range(cols):  # the lowest drawn panel of each column carries the time axis
        col = [axes[r, c] for r in range(rows) if r * cols + c < len(spec)]
        if col:
            col[-1].tick_params(labelbottom=True)
            col[-1].set_xlabel("t (s)")
    order = sorted(handles)
    fig.legend(
        [handles[k] for k in order],
        [wrapped[k] for k in order],
        loc="outside lower center",
        ncol=ncol,
        fontsize=7,
        frameon=False,
    )
    return fig


def overlay_figure(
    runs: Sequence[tuple[str, Mapping[str, np.ndarray]]], out: Path, units: tuple[str, str] = ("rad", "N·m")
) -> list[Path]:
    """Write ``out/overlay.png`` (see :func:`make_overlay`); the files written."""
    from fuzzy_mujoco.study.figures import save

    return [save(make_overlay(runs, units), out / "overlay.png", tight=False)]
