"""The panels of a figure: which quantities, in which order, with which axis labels and line styles.

Pure data (no drawing), so the layout and the labels can be tested without rendering; see
:mod:`fuzzy_mujoco.viz.plotting` for the figure as a whole and :mod:`fuzzy_mujoco.viz.plot_axes` for the drawing.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from fuzzy_mujoco.viz import plot_lines as pl
from fuzzy_mujoco.viz import plot_text as ptx

FIG_WIDTH = 10.5
"""Width of the figure (inches); two panels side by side."""
STRIP_HEIGHT = 1.35
"""Height of one strip of axes inside a panel (inches); an error panel has two (e above ė)."""
STRIP_GAP = 0.1
"""Vertical gap between the strips of a panel (inches)."""
MARGIN_TOP, MARGIN_BOTTOM = 0.32, 0.5
"""Room above a panel (title, legend) and below it (time ticks and label), inches."""
MARGIN_LEFT, MARGIN_RIGHT = 0.75, 0.2
"""Room left of a panel (y ticks and label) and right of it, inches."""
RIGHT_SCALE = 0.4
"""Extra room right of a split panel for the y scale of its rest-of-run axis, inches."""
SPLIT_GAP = 0.1
"""Gap between the transient and the rest-of-run axes of a split panel, inches."""
SPLIT_WIDTHS = (1.0, 2.6)
"""Width ratio of the transient axis to the rest-of-run axis in a split panel."""
TITLE_HEIGHT = 0.75
"""Height of the figure title (inches): three lines at 10 pt."""
TITLE_LINES = 3
"""Lines of figure title that fit in TITLE_HEIGHT."""

_LETTERS = "abcdefghijklmnopqrstuvwxyz"


@dataclass
class Line:
    y: np.ndarray
    style: dict[str, Any]
    label: str | None = None


@dataclass
class Strip:
    ylabel: str
    lines: list[Line] = field(default_factory=list)
    hlines: list[float] = field(default_factory=list)
    """Levels drawn as grey dashed lines (the torque limit ±u_max)."""


@dataclass
class Panel:
    title: str
    strips: list[Strip]
    split: bool = True


def has_nussbaum(series: Mapping[str, np.ndarray]) -> bool:
    return "zeta" in series and "N" in series


def _columns(a: Any, n: int) -> np.ndarray:
    a = np.asarray(a, dtype=float)
    if a.ndim == 1:
        return a.reshape(n, 1)
    return a.reshape(n, -1) if n else a.reshape(0, a.shape[-1] if a.ndim > 1 else 1)


def _outputs(series: Mapping[str, np.ndarray]) -> int:
    e = np.asarray(series["e"])
    return int(e.shape[1]) if e.ndim == 2 else 1


def _pair_styles(k: int) -> list[dict[str, Any]]:
    """The paper's dotted/solid pair for two signals; matplotlib's cycle beyond that."""
    if k <= 2:
        return [pl.FIRST, pl.SECOND][:k]
    return [{"color": f"C{j}", "ls": "-", "lw": 1.0} for j in range(k)]


def _units_label(units: list[str]) -> str:
    return ", ".join(dict.fromkeys(units))


def build_panels(
    series: Mapping[str, np.ndarray], plant_type: str = "arm", u_limit: Sequence[float] | None = None
) -> list[Panel]:
    """The figure's panels, in order: outputs (when recorded), then the paper's (a), (b), ...

    ``u_limit`` (``sim.torque_limit``, one per input) adds the ±limit lines to the input panel.
    """
    n, p = len(series["t"]), _outputs(series)
    out_u, in_u = ptx.plant_units(plant_type, p)
    who = [ptx.output_label(plant_type, i) for i in range(p)]
    e, ed = _columns(series["e"], n), _columns(series["e_dot"], n)
    panels: list[Panel] = []
    if "y" in series and "yd" in series:
        y, yd = _columns(series["y"], n), _columns(series["yd"], n)
        for i in range(p):
            style = {**pl.output_style(i), "lw": 1.4}
            panels.append(
                Panel(
                    f"{who[i]}: output and reference",
                    [
                        Strip(
                            f"$y_{i + 1}$ ({out_u[i]})",
                            [Line(yd[:, i], pl.REFERENCE, f"$y_{{d{i + 1}}}$"), Line(y[:, i], style, f"$y_{i + 1}$")],
                        )
                    ],
                    split=False,
                )
            )
    lettered: list[Panel] = []
    for i in range(p):
        lettered.append(
            Panel(
                f"tracking errors of {who[i]}",
                [
                    Strip(f"$e_{i + 1}$ ({out_u[i]})", [Line(e[:, i], pl.output_style(i))]),
                    Strip(rf"$\dot e_{i + 1}$ ({ptx.rate_unit(out_u[i])})", [Line(ed[:, i], pl.output_style(i))]),
                ],
            )
        )

    def pair(key: str, sym: str, whole: str, title: str, unit: str) -> Panel:
        arr = _columns(series[key], n)
        k = arr.shape[1]
        lines = [Line(arr[:, j], s, sym.format(j + 1)) for j, s in enumerate(_pair_styles(k))]
        return Panel(title, [Strip(f"{whole if k > 1 else sym.format(1)} ({unit})", lines)])

    lettered.append(pair("u", "$u_{}$", "$u$", "control input signals", _units_label(in_u)))
    if u_limit:
        lettered[-1].strips[0].hlines = sorted({s * float(v) for v in u_limit for s in (-1, 1)})
    if "theta_norm" in series:
        # ψ is a vector of normalised firing strengths (dimensionless), so θᵀψ, and ‖θ‖, carry the
        # units of what the fuzzy system estimates: the ideal control (eq. 33) or α (eq. 60), both u's.
        lettered.append(
            pair("theta_norm", r"$\|\theta_{}\|$", r"$\|\theta\|$", "norm of fuzzy parameters", _units_label(in_u))
        )
    if has_nussbaum(series):
        lettered.append(
            Panel(
                r"evolution of $N(\zeta)$",
                [Strip(r"$N(\zeta)$ (–)", [Line(_columns(series["N"], n)[:, 0], pl.SCALAR)])],
            )
        )
        lettered.append(
            Panel(
                r"evolution of $\zeta$", [Strip(r"$\zeta$ (–)", [Line(_columns(series["zeta"], n)[:, 0], pl.SCALAR)])]
            )
        )
    for k, panel in enumerate(lettered):
        panel.title = f"({_LETTERS[k]}) {panel.title}"
    return panels + lettered


def _rows(panels: list[Panel]) -> list[list[Panel]]:
    """Two panels per row; the output panels start the first row, the lettered ones a new row."""
    outs = [q for q in panels if not q.split]
    lettered = [q for q in panels if q.split]
    return [outs[i : i + 2] for i in range(0, len(outs), 2)] + [lettered[i : i + 2] for i in range(0, len(lettered), 2)]


def row_height(row: list[Panel]) -> float:
    """Height (inches) of a row of panels: margins plus its tallest stack of strips."""
    n = max(len(q.strips) for q in row)
    return MARGIN_TOP + MARGIN_BOTTOM + n * STRIP_HEIGHT + (n - 1) * STRIP_GAP


def panel_boxes(
    panels: list[Panel],
) -> tuple[tuple[float, float], list[tuple[Panel, tuple[float, float, float, float]]]]:
    """(figure size, [(panel, (x, y, width, height))]) in inches, y from the bottom of the figure."""
    rows = _rows(panels)
    height = TITLE_HEIGHT + sum(row_height(r) for r in rows)
    boxes = []
    top = height - TITLE_HEIGHT
    for row in rows:
        h = row_height(row)
        for c, panel in enumerate(row):
            boxes.append((panel, (c * FIG_WIDTH / 2, top - h, FIG_WIDTH / 2, h)))
        top -= h
    return (FIG_WIDTH, height), boxes


def panel_count(series: Mapping[str, np.ndarray]) -> int:
    """Number of panels: p output panels (when y, yd were recorded), p error panels, u, ‖θ‖, N(ζ), ζ."""
    p = _outputs(series)
    return p * ("y" in series and "yd" in series) + p + 1 + ("theta_norm" in series) + 2 * has_nussbaum(series)


def figure_size(series: Mapping[str, np.ndarray], plant_type: str = "arm") -> tuple[float, float]:
    """(width, height) in inches of the figure of ``series`` (the torque limit does not change it)."""
    return panel_boxes(build_panels(series, plant_type))[0]
