"""The benchmark's figures (matplotlib, the ``plot`` extra): margins as bars, the suite as a k-of-n map."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.study.benchmark_report import BenchmarkReport, report_text, summarise, write_tables


def _plt() -> Any:
    try:
        from fuzzy_mujoco.study.figures import _plt as plt_

        return plt_()
    except Exception:  # noqa: BLE001 - no matplotlib: the report says the figures are missing
        return None


def _save(fig: Any, path: Path) -> Path:
    from fuzzy_mujoco.study.figures import save as save_

    return save_(fig, path)


def margin_figure(rep: BenchmarkReport) -> Path | None:
    """``margins.png``: one panel per axis, one bar per controller (log scale but for bits); a hollow bar
    is a bound (held at the end of the range, or failed at its easy end)."""
    plt = _plt()
    if plt is None:
        return None
    axes = rep.library.axes
    names = [r["entry"]["name"] for r in rep.results]
    labels = [rep.label(n) for n in names]
    cols = 4
    rows = math.ceil(len(axes) / cols)
    fig, grid = plt.subplots(rows, cols, figsize=(4.0 * cols, 0.35 * len(names) * rows + 1.5), squeeze=False)
    for i, a in enumerate(axes):
        ax = grid[i // cols][i % cols]
        down = bool(a.get("fewer_is_harder"))
        scale = 1e3 if a.get("unit") == "s" else 1.0
        unit = "ms" if a.get("unit") == "s" else a.get("unit", "")
        for j, n in enumerate(names):
            m = rep.margin(n, a["name"])
            easy, hard = (a["hi"], a["lo"]) if down else (a["lo"], a["hi"])
            bound = m["bound"] != "" or m["margin"] is None
            v = m["margin"] if m["margin"] is not None else easy
            if m["bound"] == "holds at hardest":
                v = hard
            ax.barh(j, v * scale, color="none" if bound else "C0", edgecolor="C0", hatch="//" if bound else None)
        ax.set_yticks(range(len(names)))
        ax.set_yticklabels(labels if i % cols == 0 else [""] * len(names), fontsize=8)
        ax.invert_yaxis()
        if not a.get("integer"):
            ax.set_xscale("log")
        ax.set_title(f"{a['label']} ({unit}){', fewer is harder' if down else ''}", fontsize=9)
        ax.tick_params(axis="x", labelsize=8)
    for k in range(len(axes), rows * cols):
        grid[k // cols][k % cols].axis("off")
    fig.suptitle(
        f"Robustness margins: the largest value with ≥ {rep.library.passing}/{rep.library.n_seeds} seeds tracking (hatched: a bound)",
        fontsize=10,
    )
    return _save(fig, rep.folder / "margins.png")


def suite_figure(rep: BenchmarkReport) -> Path | None:
    """``suite.png``: k of n seeds tracking per controller and condition."""
    plt = _plt()
    if plt is None:
        return None
    conds = rep.library.conditions
    names = [r["entry"]["name"] for r in rep.results]
    grid = [[summarise(rep.cell(n, c["name"]))["k"] for c in conds] for n in names]
    fig, ax = plt.subplots(figsize=(1.0 + 0.7 * len(conds), 0.9 + 0.4 * len(names)))
    im = ax.imshow(grid, cmap="RdYlGn", vmin=0, vmax=rep.library.n_seeds, aspect="auto")
    for i, row in enumerate(grid):
        for j, k in enumerate(row):
            ax.text(j, i, str(k), ha="center", va="center", fontsize=8)
    ax.set_xticks(range(len(conds)))
    ax.set_xticklabels([c.get("label", c["name"]) for c in conds], rotation=40, ha="right", fontsize=8)
    ax.set_yticks(range(len(names)))
    ax.set_yticklabels([rep.label(n) for n in names], fontsize=8)
    fig.colorbar(im, ax=ax, label=f"seeds tracking of {rep.library.n_seeds}")
    ax.set_title("The suite: seeds that track per condition", fontsize=10)
    return _save(fig, rep.folder / "suite.png")


def write_report(rep: BenchmarkReport, figures: bool = True, command: str = "fuzzy-mujoco benchmark") -> Path:
    """Write the tables, the figures (when matplotlib is there) and report.md; returns report.md's path."""
    write_tables(rep)
    names: list[str] = []
    if figures:
        names = [p.name for p in (margin_figure(rep), suite_figure(rep)) if p is not None]
    path = rep.folder / "report.md"
    atomic_write_bytes(path, report_text(rep, names, command).encode("utf-8"))
    return path
