"""The run folder: ``config.yaml``, ``metrics.json``, ``timeseries.npz`` (and ``run.rrd``).

A run is made in a hidden staging folder beside its final place (``.NAME.partial-PID``) and renamed
into place when it ends, whatever its status; a run that fails to start (a config error only the engine
finds, a missing viewer) removes the staging folder, so it leaves nothing behind and the same ``--out``
works on the next try. Every file goes through :func:`fuzzy_mujoco.io.safe_write.atomic_write_bytes`:
a temporary file in the same folder and ``os.replace``, never through a symlink. An existing run folder
is never reused.
"""

from __future__ import annotations

import datetime as _dt
import json
import math
import os
import shutil
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.io.series_store import write_npz

RUN_FILES = ("config.yaml", "metrics.json", "timeseries.npz")
MAX_RUN_FILE_BYTES = 2 * 1024**3  # load_run refuses larger files outright (a 600 s run writes ~110 MB)


class RunFolder:
    """A run folder in the making: files go to :attr:`path` (staging) until :meth:`commit`.

    Parameters
    ----------
    final
        Exactly this folder (``--out``), or None for a new unique one under ``root``.
    root
        Parent of new run folders when ``final`` is None.
    name
        Suffix of a new run folder's name, e.g. ``arm-direct``.
    """

    def __init__(self, final: str | Path | None, root: str | Path = "runs", name: str = "run"):
        self.final = Path(final) if final is not None else None
        self.root = Path(root)
        self.name = name
        self.stamp = _dt.datetime.now().strftime("%Y%m%d-%H%M%S")
        if self.final is not None and (self.final.exists() or self.final.is_symlink()):
            kind = "a folder" if self.final.is_dir() else "a file"
            raise FuzzyMujocoError(
                f"--out {self.final}: already exists ({kind}); choose a new folder, runs are never overwritten"
            )
        parent = self.final.parent if self.final is not None else self.root
        if parent.exists() and not parent.is_dir():
            raise FuzzyMujocoError(f"{parent}: is a file, expected the folder that holds runs")
        self._made: list[Path] = []  # parent folders this run created, removed again on discard
        for p in reversed([parent, *parent.parents]):
            if not p.exists():
                try:
                    p.mkdir()
                except OSError as exc:
                    self._remove_made()
                    raise FuzzyMujocoError(f"{p}: cannot create the folder: {exc.strerror or exc}") from None
                self._made.append(p)
        leaf = self.final.name if self.final is not None else f"{self.stamp}-{name}"
        self.leaf = leaf  # the folder's name once committed (a suffix may be added under root)
        self.path = parent / f".{leaf}.partial-{os.getpid()}"
        try:
            self.path.mkdir()
        except OSError as exc:
            self._remove_made()
            raise FuzzyMujocoError(f"{parent}: cannot create a run folder: {exc.strerror or exc}") from None

    def _remove_made(self) -> None:
        for p in reversed(self._made):
            try:
                p.rmdir()
            except OSError:
                break

    def discard(self) -> None:
        """Remove the staging folder (and the parents this run created): a failed start leaves nothing."""
        shutil.rmtree(self.path, ignore_errors=True)
        self._remove_made()

    def _reserve(self) -> Path:
        # mkdir reserves the name exclusively; os.replace of a folder onto an empty one is atomic.
        if self.final is not None:
            try:
                self.final.mkdir()
                return self.final
            except OSError as exc:
                raise FuzzyMujocoError(
                    f"--out {self.final}: cannot create the folder ({exc.strerror or exc}); "
                    f"the run is kept in {self.path}"
                ) from None
        for i in range(1000):
            path = self.root / (f"{self.stamp}-{self.name}" + (f"-{i}" if i else ""))
            try:
                path.mkdir()
                return path
            except FileExistsError:
                continue
            except OSError as exc:
                raise FuzzyMujocoError(
                    f"{self.root}: cannot create a run folder ({exc.strerror or exc}); the run is kept in {self.path}"
                ) from None
        raise FuzzyMujocoError(f"{self.root}: could not find a free run folder name; the run is kept in {self.path}")

    def commit(self) -> Path:
        """Move the staging folder to its final name; returns that name."""
        target = self._reserve()
        os.replace(self.path, target)
        self.path = target
        return target


def new_run_dir(out: str | Path | None, name: str = "run", root: str | Path = "runs") -> Path:
    """Create an empty run folder at once: exactly ``out`` (which must not exist), or a new one under ``root``.

    Kept for scripts; runs go through :class:`RunFolder`.
    """
    folder = RunFolder(out, root=root, name=name)
    return folder.commit()


def write_config(run_dir: str | Path, text: str) -> None:
    """``config.yaml``: the resolved config, which runs the same experiment again."""
    atomic_write_bytes(Path(run_dir) / "config.yaml", text.encode("utf-8"))


def _json_safe(v: Any) -> Any:
    # strict JSON has no NaN/Infinity: a diverged run's non-finite figures are written as null
    if isinstance(v, float) and not math.isfinite(v):
        return None
    if isinstance(v, dict):
        return {k: _json_safe(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_json_safe(x) for x in v]
    if isinstance(v, np.generic):
        return _json_safe(v.item())
    return v


def write_metrics(run_dir: str | Path, metrics: Mapping[str, Any]) -> None:
    """``metrics.json`` (strict JSON: non-finite numbers become null)."""
    text = json.dumps(_json_safe(dict(metrics)), indent=2, allow_nan=False) + "\n"
    atomic_write_bytes(Path(run_dir) / "metrics.json", text.encode())


def write_timeseries(run_dir: str | Path, series: Mapping[str, np.ndarray], compress: bool | None = None) -> None:
    """``timeseries.npz``: the recorded rows of every series (``t`` first), streamed in blocks from a
    run's spool files (:func:`fuzzy_mujoco.io.series_store.write_npz`); deflated when ``compress`` (None:
    the run's ``output.compress``)."""
    write_npz(Path(run_dir) / "timeseries.npz", series, compress)


def write_run(run_dir: str | Path, result: Any) -> None:
    """Write a finished run's files into ``run_dir``: ``config.yaml`` (its resolved config),
    ``timeseries.npz`` and ``metrics.json``. The one writer of a run's files: the CLI, ``fm.run``,
    :meth:`RunResult.save` and the sweep worker's per-run folders all call it.

    Raises
    ------
    FuzzyMujocoError
        If the result carries no config.
    """
    from fuzzy_mujoco.config.loader import dump_config

    if result.config is None:
        raise FuzzyMujocoError("this result carries no config; run it through fuzzy_mujoco.run to save it")
    write_config(run_dir, dump_config(result.config))
    write_timeseries(run_dir, result.series)
    write_metrics(run_dir, result.metrics)


def save_run(path: str | Path, result: Any) -> Path:
    """Write a whole run folder at ``path`` (must not exist) through a staging folder; returns it."""
    folder = RunFolder(path)
    try:
        write_run(folder.path, result)
        return folder.commit()
    except BaseException:
        folder.discard()
        raise


def _checked_file(run_dir: Path, name: str) -> Path:
    path = run_dir / name
    if not path.is_file():
        raise FuzzyMujocoError(f"{path}: missing; is {run_dir} a run folder written by fuzzy-mujoco run?")
    if path.stat().st_size > MAX_RUN_FILE_BYTES:
        raise FuzzyMujocoError(f"{path}: larger than {MAX_RUN_FILE_BYTES} bytes; refusing to load it")
    return path


def read_run(run_dir: str | Path) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(metrics, timeseries) of a finished run folder.

    Raises
    ------
    FuzzyMujocoError
        If the folder or a file is missing, too large, or not what a run writes.
    """
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FuzzyMujocoError(f"{run_dir}: no such run folder")
    try:
        metrics = json.loads(_checked_file(run_dir, "metrics.json").read_text(encoding="utf-8"))
        with np.load(_checked_file(run_dir, "timeseries.npz"), allow_pickle=False) as z:
            series = {k: z[k] for k in z.files}
    except (OSError, ValueError, UnicodeDecodeError) as exc:  # json and npz errors are ValueErrors
        raise FuzzyMujocoError(f"{run_dir}: cannot read the run: {exc.__class__.__name__}: {exc}") from None
    if not isinstance(metrics, dict):
        raise FuzzyMujocoError(f"{run_dir / 'metrics.json'}: expected a JSON object")
    return metrics, series
