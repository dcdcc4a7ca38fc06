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
import zipfile
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError, one_line
from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.io.series_store import write_npz
from fuzzy_mujoco.keys import Vec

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


def dump_config(cfg: Mapping[str, Any]) -> str:
    """The resolved config as YAML text (plain types only, in the schema's key order): ``config.yaml``."""
    import yaml

    # libyaml's emitter when PyYAML has it (the same text, ~4x faster: 5 ms of a run's fixed cost otherwise)
    dumper = getattr(yaml, "CSafeDumper", yaml.SafeDumper)
    return yaml.dump(_plain(cfg), Dumper=dumper, sort_keys=False, default_flow_style=None)


def _plain(v: Any) -> Any:
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, Vec):
        return float(v)
    return v


def write_run(run_dir: str | Path, result: Any) -> None:
    """Write a finished run's files into ``run_dir``: ``config.yaml`` (its resolved config),
    ``timeseries.npz`` and ``metrics.json``. The one writer of a run's files: the CLI, ``fm.run``,
    :meth:`RunResult.save` and the sweep worker's per-run folders all call it.

    Raises
    ------
    FuzzyMujocoError
        If the result carries no config.
    """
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


MAX_TEXT_BYTES = 1 << 20
"""``config.yaml`` and ``metrics.json`` larger than this (1 MiB) are refused (a run writes a few kB)."""
MAX_SERIES_BYTES = 4 << 30
"""Uncompressed size (4 GiB) of the series read from one ``timeseries.npz`` beyond which it is refused:
a deflated npz can expand without bound, so its members' sizes are checked before any is read."""
MAX_SERIES_MEMBERS = 256  # a run writes about a dozen series


def _checked_file(run_dir: Path, name: str, limit: int = MAX_RUN_FILE_BYTES) -> Path:
    path = run_dir / name
    if not path.is_file():
        raise FuzzyMujocoError(f"{path}: missing; is {run_dir} a run folder written by fuzzy-mujoco run?")
    if path.stat().st_size > limit:
        raise FuzzyMujocoError(f"{path}: larger than {limit} bytes; refusing to load it")
    return path


def _folder(run_dir: str | Path) -> Path:
    run_dir = Path(run_dir)
    if not run_dir.is_dir():
        raise FuzzyMujocoError(f"{run_dir}: no such run folder")
    return run_dir


def read_metrics(run_dir: str | Path) -> dict[str, Any]:
    """``metrics.json`` of a run folder as a dict (at most :data:`MAX_TEXT_BYTES`).

    Raises
    ------
    FuzzyMujocoError
        If it is missing, too large, not JSON or not an object (one line).
    """
    run_dir = _folder(run_dir)
    path = _checked_file(run_dir, "metrics.json", MAX_TEXT_BYTES)
    try:
        metrics = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError) as exc:  # json errors are ValueErrors
        raise FuzzyMujocoError(f"{path}: cannot read: {exc.__class__.__name__}: {exc}") from None
    if not isinstance(metrics, dict):
        raise FuzzyMujocoError(f"{path}: expected a JSON object")
    return metrics


def read_config_tree(run_dir: str | Path) -> dict[str, Any]:
    """``config.yaml`` of a run folder as a plain mapping (safe YAML, at most :data:`MAX_TEXT_BYTES`; not
    validated: :func:`fuzzy_mujoco.load_run` validates it with the config loader)."""
    import yaml

    run_dir = _folder(run_dir)
    path = _checked_file(run_dir, "config.yaml", MAX_TEXT_BYTES)
    try:
        tree = yaml.safe_load(path.read_text(encoding="utf-8"))
    except (OSError, ValueError, UnicodeDecodeError, yaml.YAMLError) as exc:
        raise FuzzyMujocoError(f"{path}: cannot read: {exc.__class__.__name__}: {one_line(str(exc))}") from None
    if not isinstance(tree, dict):
        raise FuzzyMujocoError(f"{path}: expected a mapping of config sections")
    return tree


def read_series_file(
    npz: str | Path, keys: tuple[str, ...] | None = None, limit: int | None = None
) -> dict[str, np.ndarray]:
    """The series ``keys`` (all when None) of an npz file, bounded: at most :data:`MAX_RUN_FILE_BYTES` on
    disk, :data:`MAX_SERIES_MEMBERS` members and ``limit`` bytes uncompressed (None:
    :data:`MAX_SERIES_BYTES`); no pickles.

    Raises
    ------
    FuzzyMujocoError
        If the file is missing, too large, not an npz, or holds object arrays (one line).
    """
    npz = Path(npz)
    limit = MAX_SERIES_BYTES if limit is None else limit
    _checked_file(npz.parent, npz.name)
    try:
        with zipfile.ZipFile(npz) as zf:
            infos = zf.infolist()
        wanted = [i for i in infos if keys is None or i.filename.removesuffix(".npy") in keys]
        size = sum(i.file_size for i in wanted)
        if len(infos) > MAX_SERIES_MEMBERS or size > limit:
            raise FuzzyMujocoError(
                f"{npz}: {len(infos)} arrays, {size / 2**30:.2f} GiB uncompressed; refusing more than "
                f"{MAX_SERIES_MEMBERS} arrays or {limit / 2**30:.2f} GiB"
            )
        with np.load(npz, allow_pickle=False) as z:
            return {k: z[k] for k in z.files if keys is None or k in keys}
    except (OSError, ValueError, EOFError, KeyError, zipfile.BadZipFile) as exc:
        raise FuzzyMujocoError(f"{npz}: cannot read the series: {exc.__class__.__name__}: {exc}") from None


def read_run(run_dir: str | Path, keys: tuple[str, ...] | None = None) -> tuple[dict[str, Any], dict[str, np.ndarray]]:
    """(metrics, timeseries) of a finished run folder: the one bounded reader of :func:`fuzzy_mujoco.load_run`,
    ``fuzzy-mujoco compare`` and ``plot``.

    Parameters
    ----------
    run_dir
        The run folder.
    keys
        The series to read (None: every one).

    Raises
    ------
    FuzzyMujocoError
        If the folder or a file is missing, too large, or not what a run writes.
    """
    run_dir = _folder(run_dir)
    npz = _checked_file(run_dir, "timeseries.npz")
    metrics = read_metrics(run_dir)
    return metrics, read_series_file(npz, keys)
