"""Figures in the paper's panel layout (Figs. 2-7 of Section 5) from a run's ``timeseries.npz``.

Two columns of panels, as printed: (a) e1 (dotted) and ė1 (solid), (b) e2 and ė2, (c) u1 (dotted)
and u2 (solid), (d) ‖θ1‖ (dotted) and ‖θ2‖ (solid), and for controller 3 (when the run recorded
``zeta`` and ``N``) (e) N(ζ) and (f) ζ. One error panel per output, so a plant with p outputs has
p + 2 (or p + 4) panels. matplotlib is an optional extra: ``pip install fuzzy-mujoco[plot]``.
"""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError

PANEL_SIZE = (4.0, 2.8)
"""Width and height of one panel (inches)."""
DPI = 150
"""Resolution of the PNG (dots per inch); the PNG is ``2·PANEL_SIZE[0]·DPI`` pixels wide."""
FIGURE_NAME = "figure"
"""``figure.png`` and ``figure.pdf`` in the output folder."""

_LETTERS = "abcdefghijklmnopqrstuvwxyz"


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise FuzzyMujocoError("plot needs matplotlib; install it with: pip install fuzzy-mujoco[plot]") from None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def panel_count(series: Mapping[str, np.ndarray]) -> int:
    """Number of panels: one per output, u, ‖θ‖ (when recorded), and N(ζ), ζ for controller 3."""
    p = int(np.shape(series["e"])[1])
    return p + 1 + ("theta_norm" in series) + 2 * has_nussbaum(series)


def has_nussbaum(series: Mapping[str, np.ndarray]) -> bool:
    return "zeta" in series and "N" in series


def figure_pixels(series: Mapping[str, np.ndarray]) -> tuple[int, int]:
    """(width, height) in pixels of the PNG :func:`plot_series` writes for ``series``."""
    rows = math.ceil(panel_count(series) / 2)
    return int(round(2 * PANEL_SIZE[0] * DPI)), int(round(rows * PANEL_SIZE[1] * DPI))


def plot_series(series: Mapping[str, np.ndarray], out_dir: str | Path, title: str = "",
                plant_name: str = "arm") -> list[Path]:
    """Write ``figure.png`` and ``figure.pdf`` in ``out_dir``; return their paths.

    Parameters
    ----------
    series
        Per-step arrays as in ``timeseries.npz``: ``t`` and ``e``, ``e_dot``, ``u`` of shape (N, p),
        optionally ``theta_norm`` (N, p), ``zeta`` and ``N`` (N,).
    out_dir
        Folder to write into (created if needed).
    title
        Suptitle, e.g. ``"Example 1, controller 3"``.
    plant_name
        ``arm`` names the error panels after the links, as the paper does.
    """
    for key in ("t", "e", "e_dot", "u"):
        if key not in series:
            raise FuzzyMujocoError(f"timeseries.npz: no {key!r} series; expected one written by fuzzy-mujoco run")
    plt = _pyplot()
    t = np.asarray(series["t"], float)
    p = int(np.shape(series["e"])[1])
    n = panel_count(series)
    rows = math.ceil(n / 2)
    fig, axes = plt.subplots(rows, 2, figsize=(2 * PANEL_SIZE[0], rows * PANEL_SIZE[1]), dpi=DPI, squeeze=False)
    axes = axes.ravel()
    dotted, solid = {"ls": ":", "lw": 1.4}, {"ls": "-", "lw": 1.0}

    def pair(ax, a, b, la, lb, what):
        ax.plot(t, a, color="k", **dotted, label=la)
        ax.plot(t, b, color="k", **solid, label=lb)
        ax.set_title(what, fontsize=9)
        ax.legend(fontsize=7, loc="upper right", frameon=False)

    panels = []
    for i in range(p):
        who = f"link {i + 1}" if plant_name == "arm" else f"output {i + 1}"
        panels.append(lambda ax, i=i, who=who: pair(ax, series["e"][:, i], series["e_dot"][:, i],
                                                    f"$e_{i + 1}$", rf"$\dot e_{i + 1}$", f"tracking errors of {who}"))

    def two_or_each(ax, arr, sym, what):
        arr = np.asarray(arr).reshape(len(t), -1)
        if arr.shape[1] == 2:
            pair(ax, arr[:, 0], arr[:, 1], sym.format(1), sym.format(2), what)
            return
        for j in range(arr.shape[1]):
            ax.plot(t, arr[:, j], lw=1.0, label=sym.format(j + 1))
        ax.set_title(what, fontsize=9)
        ax.legend(fontsize=7, loc="upper right", frameon=False)

    panels.append(lambda ax: two_or_each(ax, series["u"], "$u_{}$", "control input signals"))
    if "theta_norm" in series:
        panels.append(lambda ax: two_or_each(ax, series["theta_norm"], r"$\|\theta_{}\|$",
                                             "norm of fuzzy parameters"))
    if has_nussbaum(series):
        for key, label in (("N", r"$N(\zeta)$"), ("zeta", r"$\zeta$")):
            def one(ax, key=key, label=label):
                ax.plot(t, np.asarray(series[key]).reshape(len(t), -1)[:, 0], color="k", **solid)
                ax.set_title(f"evolution of {label}", fontsize=9)
            panels.append(one)
    for k, (ax, draw) in enumerate(zip(axes, panels)):
        draw(ax)
        ax.set_xlabel(f"({_LETTERS[k]})  t (s)", fontsize=8)
        ax.tick_params(labelsize=7)
        ax.grid(alpha=0.3, lw=0.5)
        if t.size:
            ax.set_xlim(t[0], t[-1])
    for ax in axes[len(panels):]:
        ax.set_visible(False)
    if title:
        fig.suptitle(title, fontsize=10, y=1 - 0.06 / (rows * PANEL_SIZE[1]), va="top")
    fig.tight_layout(rect=(0, 0, 1, 1 - 0.3 / (rows * PANEL_SIZE[1])) if title else None)
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    paths = [out_dir / f"{FIGURE_NAME}.png", out_dir / f"{FIGURE_NAME}.pdf"]
    for path in paths:
        fig.savefig(path, dpi=DPI)  # no bbox_inches="tight": the pixel size stays figure_pixels()
    plt.close(fig)
    return paths


def _title(cfg: Mapping[str, Any] | None) -> tuple[str, str]:
    if not cfg:
        return "", "arm"
    plant = cfg.get("plant", {}).get("type", "")
    ctrl = cfg.get("controller", {}).get("type", "")
    example = {"arm": "Example 1 (two-link arm)", "academic": "Example 2 (academic plant)"}.get(plant, plant)
    number = {"direct": "controller 1", "indirect": "controller 2", "nussbaum": "controller 3"}.get(ctrl, ctrl)
    return f"{example}, {number}", plant


def plot_run(run_dir: str | Path, out_dir: str | Path | None = None) -> list[Path]:
    """Figures of a run folder (``timeseries.npz``, and ``config.yaml`` for the title) into ``out_dir``.

    Raises
    ------
    FuzzyMujocoError
        If the folder or its ``timeseries.npz`` is missing or unreadable, or matplotlib is missing.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FuzzyMujocoError(f"{run_dir}: no such run folder")
    npz = run_dir / "timeseries.npz"
    if not npz.is_file():
        raise FuzzyMujocoError(f"{npz}: missing; expected a run folder written by fuzzy-mujoco run")
    _pyplot()  # the missing-matplotlib message before any work
    try:
        with np.load(npz) as z:
            series = {k: z[k] for k in z.files}
    except Exception as exc:
        raise FuzzyMujocoError(f"{npz}: cannot read: {exc}") from None
    cfg = None
    cfg_path = run_dir / "config.yaml"
    if cfg_path.is_file():
        import yaml

        try:
            cfg = yaml.safe_load(cfg_path.read_text())
        except yaml.YAMLError:
            cfg = None
    title, plant = _title(cfg if isinstance(cfg, dict) else None)
    return plot_series(series, out_dir if out_dir is not None else run_dir, title=title, plant_name=plant)
