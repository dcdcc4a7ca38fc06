"""Figures in the paper's panel layout (Figs. 2-7 of Section 5) from a run's ``timeseries.npz``.

Top row: each output y_i against its reference y_di. Then the paper's panels, two per row and
lettered as printed: (a) e1 and ė1, (b) e2 and ė2 (one panel per output, e above ė on its own
axis), (c) u1 (dotted) and u2 (solid), (d) ‖θ1‖ (dotted) and ‖θ2‖ (solid), and for controller 3
(when the run recorded ``zeta`` and ``N``) (e) N(ζ) and (f) ζ.

The first 2 s of the paper's runs hold a kick (u of tens of N·m) that, on one linear axis, flattens the
rest of the run (|u| ≤ 15 N·m after t = 2 s). Each strip of a lettered panel of a run of 2.5 s or more
therefore has a narrow zoom on t ∈ [0, 2] s (scale on the left) beside one continuous axis over the
whole run (scale on the right), which is scaled to t ≥ 2 s only when the kick dwarfs the rest, and
then says so and marks where the curve leaves the axis (:mod:`~fuzzy_mujoco.viz.plot_axes`). A colour
means one output in the whole figure (blue output 1, vermillion output 2, black neither).
Every y axis names its quantity and unit (the plant's ``OUTPUT_UNITS`` /
``INPUT_UNITS``, see :mod:`fuzzy_mujoco.viz.plot_text`); legends sit above the axes, never on the
data; the title states the experiment, how the run ended, and the config keys that differ from the
nearest packaged config. matplotlib is an optional extra: ``pip install fuzzy-mujoco[plot]``.

Modules: :mod:`~fuzzy_mujoco.viz.plot_panels` (what is drawn), :mod:`~fuzzy_mujoco.viz.plot_axes`
(drawing a panel), :mod:`~fuzzy_mujoco.viz.plot_lines` (styles, envelopes),
:mod:`~fuzzy_mujoco.viz.plot_text` (units, title).
"""

from __future__ import annotations

import io
import textwrap
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.viz import plot_text as ptx
from fuzzy_mujoco.viz.plot_axes import draw_panel
from fuzzy_mujoco.viz.plot_panels import (  # noqa: F401  (re-exported: the module's public API)
    FIG_WIDTH,
    TITLE_LINES,
    build_panels,
    figure_size,
    has_nussbaum,
    panel_boxes,
    panel_count,
)

DPI = 100
"""Resolution of the PNG (dots per inch); the PNG is ``FIG_WIDTH·DPI`` pixels wide."""
FIGURE_NAME = "figure"
"""``figure.png`` and ``figure.pdf`` in the output folder."""
ZOOM_FROM = 2.0
"""s: end of the zoom on the transient beside each whole-run axis."""
SPLIT_MIN_DURATION = 2.5
"""s: runs shorter than this are drawn on one axis per strip, without a zoom."""
FORMATS = (".png", ".pdf", ".svg")
"""File name endings ``--out`` takes as one figure file; anything else names a folder."""
MAX_NPZ_BYTES = 4 << 30
"""Uncompressed size (4 GiB) beyond which ``timeseries.npz`` is refused instead of read."""
KEYS = ("t", "e", "e_dot", "u", "y", "yd", "theta_norm", "zeta", "N")
"""The series the figure reads (others in the file, such as x and S, stay on disk)."""
REQUIRED = ("t", "e", "e_dot", "u")
TITLE_WIDTH = 130
"""Characters per title line before it wraps."""


def _pyplot():
    try:
        import matplotlib
    except ImportError:
        raise FuzzyMujocoError("plot needs matplotlib; install it with: pip install fuzzy-mujoco[plot]") from None
    matplotlib.use("Agg", force=True)
    import matplotlib.pyplot as plt

    return plt


def figure_pixels(series: Mapping[str, np.ndarray], plant_type: str = "arm") -> tuple[int, int]:
    """(width, height) in pixels of the PNG :func:`plot_series` writes for ``series``."""
    w, h = figure_size(series, plant_type)
    return round(w * DPI), round(h * DPI)


def check_series(series: Mapping[str, np.ndarray], source: str = "timeseries.npz") -> None:
    """FuzzyMujocoError (one line) if a required series is missing or the lengths disagree."""
    for key in REQUIRED:
        if key not in series:
            raise FuzzyMujocoError(f"{source}: no {key!r} series; expected one written by fuzzy-mujoco run")
    t = np.asarray(series["t"])
    if t.ndim != 1:
        raise FuzzyMujocoError(f"{source}: 't' has shape {t.shape}, expected one time per row")
    for key in KEYS:
        if key not in series:
            continue
        arr = np.asarray(series[key])
        if arr.shape[:1] != t.shape or arr.ndim > 2:
            raise FuzzyMujocoError(f"{source}: {key!r} has shape {arr.shape}, expected {t.size} rows like 't'")
        if not (np.issubdtype(arr.dtype, np.number) or arr.dtype == bool):
            raise FuzzyMujocoError(f"{source}: {key!r} holds {arr.dtype} values, expected numbers")


def make_figure(
    series: Mapping[str, np.ndarray],
    title: str = "",
    plant_type: str = "arm",
    end_mark: bool = False,
    u_limit: Sequence[float] | None = None,
) -> Any:
    """The matplotlib Figure of ``series`` (see the module docstring for the layout).

    Parameters
    ----------
    series
        Per-step arrays as in ``timeseries.npz``: ``t`` and ``e``, ``e_dot``, ``u`` of shape (N, p),
        optionally ``y``, ``yd``, ``theta_norm`` (N, p), ``zeta`` and ``N`` (N,). N may be 0.
    title
        Suptitle (lines separated by newlines; long lines are wrapped).
    plant_type
        ``plant.type``: names the panels (links of the arm) and picks the units.
    end_mark
        Mark the last sample on every whole-run axis (a diverged or interrupted run).
    u_limit
        ``sim.torque_limit`` (one per input, or None): drawn as ±limit lines on the input panel.
    """
    check_series(series)
    plt = _pyplot()
    t = np.asarray(series["t"], float).reshape(-1)
    size, boxes = panel_boxes(build_panels(series, plant_type, u_limit))
    fig = plt.figure(figsize=size, dpi=DPI)
    split_at = ZOOM_FROM if t.size and t[-1] - t[0] >= SPLIT_MIN_DURATION else None
    for panel, box in boxes:
        draw_panel(fig, box, panel, t, split_at, end_mark=end_mark)
    if title:
        lines = [w for line in title.splitlines() for w in textwrap.wrap(line, TITLE_WIDTH)]
        if len(lines) > TITLE_LINES:
            lines = lines[: TITLE_LINES - 1] + [lines[TITLE_LINES - 1][: TITLE_WIDTH - 4] + " ..."]
        fig.suptitle("\n".join(lines), fontsize=10, y=1 - 0.08 / size[1], va="top")
    return fig


def render(fig: Any, fmt: str) -> bytes:
    """The figure as PNG, PDF or SVG bytes (``fmt`` without the dot)."""
    buf = io.BytesIO()
    extra = {"pil_kwargs": {"optimize": True}} if fmt == "png" else {}
    fig.savefig(buf, format=fmt, dpi=DPI, **extra)  # no bbox_inches="tight": the PNG stays figure_pixels()
    return buf.getvalue()


def plot_series(
    series: Mapping[str, np.ndarray],
    out_dir: str | Path,
    title: str = "",
    plant_type: str = "arm",
    end_mark: bool = False,
) -> list[Path]:
    """Write ``figure.png`` and ``figure.pdf`` in ``out_dir`` (created if needed); return their paths."""
    out_dir = Path(out_dir)
    _make_dir(out_dir)
    return _write(
        make_figure(series, title, plant_type, end_mark),
        [out_dir / f"{FIGURE_NAME}.png", out_dir / f"{FIGURE_NAME}.pdf"],
        overwrite=True,
    )


def _write(fig: Any, paths: list[Path], overwrite: bool) -> list[Path]:
    try:
        for path in paths:
            atomic_write_bytes(path, render(fig, path.suffix[1:]), overwrite=overwrite)
    finally:
        _pyplot().close(fig)
    return paths


def _make_dir(path: Path) -> None:
    if path.exists() and not path.is_dir():
        raise FuzzyMujocoError(f"{path}: is a file, not a folder to write the figure into")
    try:
        path.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise FuzzyMujocoError(f"{path}: cannot create the folder: {exc.strerror or exc}") from None


def output_paths(run_dir: Path, out: str | Path | None, overwrite: bool = False) -> tuple[list[Path], bool]:
    """(files to write, may they replace existing files) for ``plot RUN_DIR [--out OUT]``.

    No ``OUT``: ``RUN_DIR/figure.png`` and ``figure.pdf``, replaced on each plot. ``OUT`` ending in
    .png, .pdf or .svg: that one file, which must not exist unless ``overwrite``. Any other ``OUT``:
    a folder (created if needed) for ``figure.png`` and ``figure.pdf``.

    Raises
    ------
    FuzzyMujocoError
        If ``OUT`` is an existing file (and not ``overwrite``), or an existing file that is not a figure.
    """
    if out is None:
        return [run_dir / f"{FIGURE_NAME}.png", run_dir / f"{FIGURE_NAME}.pdf"], True
    out = Path(out)
    if out.suffix.lower() in FORMATS and not out.is_dir():
        if (out.exists() or out.is_symlink()) and not overwrite:
            raise FuzzyMujocoError(f"--out {out}: already exists; choose another file name or remove it first")
        return [out], True
    if out.exists() and not out.is_dir():
        raise FuzzyMujocoError(
            f"--out {out}: is a file; expected a folder or a file name ending in {', '.join(FORMATS)}"
        )
    return [out / f"{FIGURE_NAME}.png", out / f"{FIGURE_NAME}.pdf"], True


def read_series(npz: Path) -> dict[str, np.ndarray]:
    """The :data:`KEYS` of ``timeseries.npz`` (no pickles; bounded size); FuzzyMujocoError otherwise.
    Read by the run-folder reader every command shares (:func:`fuzzy_mujoco.io.run_folder.read_series_file`)."""
    from fuzzy_mujoco.io.run_folder import read_series_file

    return read_series_file(npz, KEYS, MAX_NPZ_BYTES)


def _missing_series(run_dir: Path) -> str:
    """Why a folder has no ``timeseries.npz``, and what to do: a sweep folder, a run without series, or neither."""
    npz = run_dir / "timeseries.npz"
    if (run_dir / "results.csv").is_file():
        runs = sorted(d.name for d in (run_dir / "runs").glob("*") if (d / "timeseries.npz").is_file())[:1]
        one = f", or plot one of its runs: fuzzy-mujoco plot {run_dir / 'runs' / runs[0]}" if runs else ""
        return f"{run_dir}: is a sweep folder, not a run; compare it: fuzzy-mujoco compare {run_dir}{one}"
    if _series_off(run_dir):
        return (
            f"{npz}: holds no series: the run was made with output.timeseries: off; run it again with "
            f"--set output.timeseries=full to plot it (its metrics.json has the metrics)"
        )
    return f"{npz}: missing; expected a run folder written by fuzzy-mujoco run"


def _series_off(run_dir: Path) -> bool:
    return ptx.config_value(ptx.read_config(run_dir), "output.timeseries", str) == "off"


def plot_run(run_dir: str | Path, out_dir: str | Path | None = None, *, overwrite: bool = False) -> list[Path]:
    """Figures of a run folder (``timeseries.npz``; ``config.yaml`` and ``metrics.json`` for the title).

    Parameters
    ----------
    run_dir
        The run folder.
    out_dir
        None (``RUN_DIR/figure.png`` and ``.pdf``), a folder, or one file ending in .png, .pdf or .svg
        (see :func:`output_paths`).
    overwrite
        Let an ``out_dir`` that names an existing file be replaced.

    Raises
    ------
    FuzzyMujocoError
        If the folder or its ``timeseries.npz`` is missing or unreadable, the output cannot be written,
        or matplotlib is missing.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FuzzyMujocoError(f"{run_dir}: no such run folder")
    npz = run_dir / "timeseries.npz"
    if not npz.is_file():
        raise FuzzyMujocoError(_missing_series(run_dir))
    paths, replace = output_paths(run_dir, out_dir, overwrite)
    _pyplot()  # the missing-matplotlib message before any work
    series = read_series(npz)
    if "t" not in series and _series_off(run_dir):
        raise FuzzyMujocoError(_missing_series(run_dir))
    check_series(series, str(npz))
    cfg, metrics = ptx.read_config(run_dir), ptx.read_metrics(run_dir)
    t = np.asarray(series["t"], float).reshape(-1)
    title = ptx.figure_title(cfg, metrics, float(t[-1]) if t.size else None, int(t.size))
    plant = (
        str((cfg or {}).get("plant", {}).get("type", "arm")) if isinstance((cfg or {}).get("plant"), dict) else "arm"
    )
    status = str((metrics or {}).get("status", ""))
    _make_dir(paths[0].parent)
    limit = ((cfg or {}).get("sim") or {}).get("torque_limit") if isinstance((cfg or {}).get("sim"), dict) else None
    limit = (
        [float(v) for v in limit]
        if isinstance(limit, list) and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in limit)
        else None
    )
    fig = make_figure(series, title, plant, end_mark=status.startswith(("diverged", "interrupted")), u_limit=limit)
    return _write(fig, paths, overwrite=replace)
