"""Putting runs side by side: ``fuzzy-mujoco compare RUN_OR_SWEEP ...``.

For run folders (``config.yaml``, ``metrics.json``, ``timeseries.npz``), and for the per-run folders of a
sweep, it writes ``runs.md`` / ``runs.csv`` (one row of metrics per run, labelled by the config keys
that differ between them, or by ``--by KEY``), ``overlay.png`` (errors, torques, ‖θ‖ and N(ζ) of every
run on shared axes) and, with ``rerun="save"``, ``compare.rrd`` (each run under its own entity prefix).
For sweep folders it writes ``<sweep>_points.md`` / ``.csv`` (the metric's spread per grid point) and
the metric-versus-parameter figures of :mod:`fuzzy_mujoco.study.figures`. Figures need matplotlib
(``pip install "fuzzy-mujoco[plot]"``); without it the tables are still written.
"""

from __future__ import annotations

import csv
import io
import re
import statistics
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np
import yaml

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.study.labels import plant_units, run_labels
from fuzzy_mujoco.study.results import CSV_NAME, SPEC_NAME, read_table
from fuzzy_mujoco.study.worker import metric_cells, metric_sort_key

DEFAULT_METRIC = "rms_error_tail.1"
MAX_RUNS_OVERLAID = 50  # more runs than this in one overlay are unreadable; the table still lists all


def flatten(tree: Any, prefix: str = "") -> dict[str, Any]:
    """``{"a": {"b": 1}}`` → ``{"a.b": 1}`` (lists are leaves)."""
    if not isinstance(tree, dict):
        return {prefix: tree}
    out: dict[str, Any] = {}
    for k, v in tree.items():
        out.update(flatten(v, f"{prefix}.{k}" if prefix else str(k)))
    return out


def load_run(folder: Path) -> dict[str, Any]:
    """One run folder: its flattened config, its metrics and (when present) its series, through the bounded
    run-folder reader (:mod:`fuzzy_mujoco.io.run_folder`)."""
    from fuzzy_mujoco.io.run_folder import read_config_tree, read_metrics, read_series_file

    if not (folder / "metrics.json").is_file():
        raise FuzzyMujocoError(f"{folder}: no metrics.json; expected a run folder or a sweep folder")
    cfg = read_config_tree(folder) if (folder / "config.yaml").is_file() else {}
    series: dict[str, np.ndarray] = {}
    if (folder / "timeseries.npz").is_file():
        series = read_series_file(folder / "timeseries.npz", ("t", "e", "u", "theta_norm", "N", "zeta"))
    return {"folder": folder, "config": flatten(cfg), "metrics": read_metrics(folder), "series": series}


def labels(runs: list[dict[str, Any]], by: str | None) -> list[str]:
    """A legend entry per run: ``KEY=value`` for ``by``, else its controller type and the keys that differ
    (:func:`fuzzy_mujoco.study.labels.run_labels`)."""
    if by is not None:
        missing = [str(r["folder"]) for r in runs if by not in r["config"]]
        if missing:
            raise FuzzyMujocoError(f"--by {by}: not a config key of {missing[0]}")
        return [f"{by}={r['config'][by]}" for r in runs]
    return run_labels([r["config"] for r in runs], [r["folder"].name for r in runs])


def run_units(runs: list[dict[str, Any]]) -> tuple[str, str]:
    """(output unit, input unit) of the runs' plants (``rad``, ``N·m`` for the arm)."""
    return plant_units([str(r["config"].get("plant.type", "arm")) for r in runs])


def _table_files(out: Path, stem: str, columns: list[str], rows: list[dict[str, Any]]) -> list[Path]:
    buf = io.StringIO()
    w = csv.DictWriter(buf, fieldnames=columns, lineterminator="\n", extrasaction="ignore")
    w.writeheader()
    w.writerows(rows)
    md = ["| " + " | ".join(columns) + " |", "|" + "---|" * len(columns)]
    md += ["| " + " | ".join(_md(r.get(c, "")) for c in columns) + " |" for r in rows]
    return [
        atomic_write_bytes(out / f"{stem}.csv", buf.getvalue().encode()),
        atomic_write_bytes(out / f"{stem}.md", ("\n".join(md) + "\n").encode()),
    ]


def _md(v: Any) -> str:
    """A Markdown cell: numbers to 4 significant digits (integers as they are), ``|`` escaped."""
    if isinstance(v, (bool, int)):
        return str(v)
    if isinstance(v, float):
        return f"{v:.4g}"
    text = str(v)
    try:
        f = float(text)
    except ValueError:
        return text.replace("|", "\\|")
    return text if text.lstrip("-").isdigit() else f"{f:.4g}"


def compare_runs(runs: list[dict[str, Any]], out: Path, by: str | None, rerun: str) -> list[Path]:
    """Metrics table, overlay figure and (``rerun="save"``) a side-by-side recording of ``runs``."""
    names = labels(runs, by)
    rows, cols = [], set()
    for name, r in zip(names, runs):
        cells = metric_cells(r["metrics"])
        cols |= set(cells)
        rows.append(
            {
                "run": name,
                "folder": str(r["folder"]),
                "status": r["metrics"].get("status", ""),
                "t_end": r["metrics"].get("t_end", ""),
                **cells,
            }
        )
    columns = ["run", "folder", "status", "t_end", *sorted(cols, key=metric_sort_key)]
    written = _table_files(out, "runs", columns, rows)
    with_series = [(n, r["series"]) for n, r in zip(names, runs) if r["series"]][:MAX_RUNS_OVERLAID]
    if with_series:
        if have_matplotlib():
            from fuzzy_mujoco.study.overlay import overlay_figure

            written += overlay_figure(with_series, out, run_units(runs))
        if rerun == "save":
            written.append(save_rrd(with_series, out / "compare.rrd"))
    return written


def entity(name: str, i: int) -> str:
    """An entity prefix for run ``i``: ``/run_03_sigma_0.05`` (only characters rerun paths keep)."""
    slug = re.sub(r"[^A-Za-z0-9_.-]+", "_", name).strip("_")[:60]
    return f"/run_{i:02d}_{slug}" if slug else f"/run_{i:02d}"


def save_rrd(runs: list[tuple[str, Mapping[str, np.ndarray]]], path: Path) -> Path:
    """One ``.rrd`` with each run's e, u, ‖θ‖ and N(ζ) under its own entity prefix (time: ``sim_time``)."""
    import rerun as rr

    if path.is_symlink():
        raise FuzzyMujocoError(f"{path}: is a symlink; refusing to write through it")
    rec = rr.RecordingStream("fuzzy_mujoco_compare")
    rec.save(str(path))
    for i, (name, s) in enumerate(runs):
        prefix = entity(name, i)
        index = [rr.TimeColumn("sim_time", duration=np.asarray(s["t"], float))]
        for key in ("e", "u", "theta_norm", "N"):
            if key in s and len(s[key]):
                vals = np.asarray(s[key], float).reshape(len(s["t"]), -1)
                rec.send_columns(f"{prefix}/{key}", indexes=index, columns=rr.Scalars.columns(scalars=vals))
    rec.flush()
    rec.disconnect()
    return path


def _sweep_spec(folder: Path) -> dict[str, Any]:
    spec = yaml.safe_load((folder / SPEC_NAME).read_text()) if (folder / SPEC_NAME).is_file() else {}
    spec = spec if isinstance(spec, dict) else {}
    grid = spec.get("grid") or {}
    grid_keys = []
    for k, v in grid.items():  # in the order of the axes; a zip block is one axis, named by its first key
        if k != "zip":
            grid_keys.append(k)
            continue
        blocks = v if isinstance(v, list) else [v]
        grid_keys += [next(iter(b)) for b in blocks if isinstance(b, dict) and b]
    sampled = [k for k in (spec.get("samples") or {}) if k not in ("n", "seed")]
    return {"grid": grid_keys, "sampled": sampled, "n": (spec.get("samples") or {}).get("n", 1), "spec": spec}


def sweep_context(spec: Mapping[str, Any], table: list[dict[str, Any]]) -> Any:
    """The words of a sweep's figures: units, plant and controller of its base config(s), the tolerance."""
    from fuzzy_mujoco.study.figures import Context

    refs = [spec["base"]] if isinstance(spec.get("base"), str) else []
    refs += [b for b in ((spec.get("grid") or {}).get("base") or []) if isinstance(b, str)]
    cfgs = [c for c in (_base_config(spec, ref) for ref in dict.fromkeys(refs or [None])) if c is not None]
    plants = [str(c["plant"]["type"]) for c in cfgs] or ["arm"]
    tols = {float(c["metrics"]["tracking_tolerance"]) for c in cfgs if "metrics" in c}
    column = {str(r.get("tracking_tolerance")) for r in table} - {"None", ""}
    if len(column) == 1:
        tols = {float(column.pop())}
    return Context(
        units=plant_units(plants),
        plant=plants[0],
        controller=str(cfgs[0]["controller"]["type"]) if cfgs else "direct",
        tolerance=next(iter(tols)) if len(tols) == 1 else None,
    )


def _base_config(spec: Mapping[str, Any], ref: str | None) -> dict[str, Any] | None:
    """The resolved base config ``ref`` of a stored spec (with its overrides); None when it cannot be read."""
    import contextlib
    import warnings

    from fuzzy_mujoco.api.configs import load_config

    trees = spec.get("bases") or {}
    with contextlib.suppress(FuzzyMujocoError), warnings.catch_warnings():
        warnings.simplefilter("ignore")
        tree = trees.get(ref) if isinstance(trees, dict) and ref is not None else None
        overrides = [o for o in (spec.get("overrides") or []) if isinstance(o, str)]
        return load_config(tree if isinstance(tree, dict) else ref, overrides)
    return None


def point_rows(table: list[dict[str, Any]], grid: list[str], metric: str) -> list[dict[str, Any]]:
    """Per grid point: runs, completed, and the mean / median / max of ``metric`` over its completed runs."""
    groups: dict[tuple, list[dict[str, Any]]] = {}
    for r in table:
        groups.setdefault(tuple(r.get(k) for k in grid), []).append(r)
    out = []
    for key, rows in groups.items():
        vals = [
            float(r[metric]) for r in rows if isinstance(r.get(metric), (int, float)) and r.get("status") == "completed"
        ]
        done = sum(r.get("status") == "completed" for r in rows)
        out.append(
            {
                **dict(zip(grid, key)),
                "runs": len(rows),
                "completed": done,
                f"mean {metric}": statistics.fmean(vals) if vals else "",
                f"median {metric}": statistics.median(vals) if vals else "",
                f"max {metric}": max(vals) if vals else "",
            }
        )
    return out


def compare_sweep(folder: Path, out: Path, by: str | None, metric: str) -> list[Path]:
    """Per-point table and metric-versus-parameter figures of one sweep folder."""
    table = read_table(folder)
    if table and metric not in table[0]:
        have = ", ".join(c for c in table[0] if c.endswith(".1"))[:200]
        raise FuzzyMujocoError(f"{folder}: no column {metric!r}; metric columns include {have}")
    info = _sweep_spec(folder)
    grid = [by] if by is not None else info["grid"]
    if by is not None and table and by not in table[0]:
        raise FuzzyMujocoError(
            f"--by {by}: not a swept key of {folder} (swept: {', '.join(info['grid'] + info['sampled'])})"
        )
    points = point_rows(table, grid, metric)
    stem = folder.name
    written = _table_files(
        out,
        f"{stem}_points",
        [*grid, "runs", "completed", *list(points[0])[len(grid) + 2 :]] if points else grid,
        points,
    )
    if have_matplotlib():
        from fuzzy_mujoco.study.figures import sweep_figures

        written += sweep_figures(table, grid, info["sampled"], metric, out, stem, sweep_context(info["spec"], table))
    return written


def have_matplotlib() -> bool:
    """Whether figures can be drawn; without matplotlib, compare writes its tables and says so once."""
    import importlib.util
    import sys

    if importlib.util.find_spec("matplotlib") is not None:
        return True
    if not getattr(have_matplotlib, "warned", False):
        print(
            'fuzzy-mujoco compare: no figures without matplotlib (pip install "fuzzy-mujoco[plot]"); tables only',
            file=sys.stderr,
        )
        have_matplotlib.warned = True  # type: ignore[attr-defined]
    return False


def compare(
    paths: list[str | Path],
    *,
    by: str | None = None,
    out: str | Path | None = None,
    metric: str | None = None,
    rerun: str = "off",
) -> list[Path]:
    """Compare run folders and sweep folders (see the module docstring); return the files written."""
    out = Path(out) if out is not None else Path("compare")
    if out.is_symlink() or (out.exists() and not out.is_dir()):
        raise FuzzyMujocoError(f"--out {out}: is not a folder")
    runs, sweeps = [], []
    for p in map(Path, paths):
        if (p / CSV_NAME).is_file():
            sweeps.append(p)
            runs += [load_run(d) for d in sorted((p / "runs").glob("*")) if (d / "metrics.json").is_file()]
        elif p.is_dir():
            runs.append(load_run(p))
        else:
            raise FuzzyMujocoError(f"{p}: no such run or sweep folder")
    out.mkdir(parents=True, exist_ok=True)
    written: list[Path] = []
    for s in sweeps:
        written += compare_sweep(s, out, by, metric or DEFAULT_METRIC)
    if runs:
        written += compare_runs(runs, out, by if not sweeps else None, rerun)
    return written
