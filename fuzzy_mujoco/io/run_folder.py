"""The run folder: ``config.yaml``, ``metrics.json``, ``timeseries.npz`` (and ``run.rrd``).

Files are written under a temporary name and renamed into place, so a crash never leaves a
half-written file; an existing run folder is never reused.
"""

from __future__ import annotations

import datetime as _dt
import io
import json
import math
import os
from pathlib import Path
from typing import Any, Mapping

import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError


def _atomic_write_bytes(path: Path, data: bytes) -> None:
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    with open(tmp, "wb") as f:
        f.write(data)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def new_run_dir(out: str | Path | None, name: str = "run", root: str | Path = "runs") -> Path:
    """Create the run folder: exactly ``out`` (which must not exist), or a new unique one under ``root``.

    Raises
    ------
    FuzzyMujocoError
        If ``out`` exists (runs are never overwritten) or cannot be created.
    """
    if out is not None:
        path = Path(out)
        if path.exists():
            kind = "a file" if path.is_file() else "a folder"
            raise FuzzyMujocoError(f"--out {path}: already exists ({kind}); choose a new folder, runs are never overwritten")
        try:
            path.mkdir(parents=True)
        except OSError as exc:
            raise FuzzyMujocoError(f"--out {path}: cannot create the folder: {exc.strerror}") from None
        return path
    root = Path(root)
    if root.exists() and not root.is_dir():
        raise FuzzyMujocoError(f"{root}: is a file, expected the folder that holds runs")
    stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
    for i in range(1000):
        path = root / (f"{stamp}-{name}" + (f"-{i}" if i else ""))
        try:
            path.mkdir(parents=True)
            return path
        except FileExistsError:
            continue
        except OSError as exc:
            raise FuzzyMujocoError(f"{root}: cannot create a run folder: {exc.strerror}") from None
    raise FuzzyMujocoError(f"{root}: could not find a free run folder name")


def write_config(run_dir: Path, text: str) -> None:
    _atomic_write_bytes(run_dir / "config.yaml", text.encode("utf-8"))


def _json_safe(v: Any) -> Any:
    # strict JSON has no NaN/Infinity: a diverged run's non-finite figures are written as null
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    return v


def write_metrics(run_dir: Path, metrics: Mapping[str, Any]) -> None:
    """``metrics.json`` (strict JSON: non-finite numbers become null)."""
    text = json.dumps(_json_safe(dict(metrics)), indent=2, allow_nan=False) + "\n"
    _atomic_write_bytes(run_dir / "metrics.json", text.encode())


def write_timeseries(run_dir: Path, series: Mapping[str, np.ndarray]) -> None:
    """``timeseries.npz``: one row per physics step for every array (``t`` first)."""
    bio = io.BytesIO()
    np.savez(bio, **{k: np.asarray(v) for k, v in series.items()})
    _atomic_write_bytes(run_dir / "timeseries.npz", bio.getvalue())


def read_run(run_dir: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(metrics, timeseries) of a finished run folder."""
    run_dir = Path(run_dir)
    metrics = json.loads((run_dir / "metrics.json").read_text())
    with np.load(run_dir / "timeseries.npz") as z:
        series = {k: z[k] for k in z.files}
    return metrics, series
