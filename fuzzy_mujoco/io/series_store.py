"""Recorded series on disk as a run goes: flat memory however long the run (issue 10).

:class:`SeriesSpool` appends each chunk of rows (every step, or every K-th) to one anonymous file per
run, one block per series: a file created in the temporary folder without a name (``O_TMPFILE``, else
unlinked at once), so nothing is left behind even if the process dies, and its pages live in the kernel's page cache, not in the process
(its RSS does not grow with the run). :meth:`SeriesSpool.finish` hands back a :class:`DiskSeries`, a read-only-looking mapping
key → array that loads a series from its file only when asked for it (``result.series["e"]``).

:func:`write_npz` writes a ``timeseries.npz`` from such a mapping by streaming each file into the zip
member in blocks, so a 6000 s run's 1 GB of series is never in memory at once. The file is a standard
``.npz`` (``numpy.load`` reads it), stored or, with ``output.compress: true``, deflated (zlib level 1:
see ``docs/long_runs.md`` for why not HDF5 or a higher level).
"""

from __future__ import annotations

import os
import tempfile
import weakref
import zipfile
import zlib
from collections.abc import Iterator, Mapping, MutableMapping
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io.npz_layout import NpzLayout, copy_file, finish_zip

BLOCK_BYTES = 1024 * 1024  # copy size when streaming a series into the .npz (bounded memory)
COMPRESS_LEVEL = 1  # zlib level of output.compress: most of the size gain of level 6 at ~4x the speed


def parse_stride(value: Any) -> int:
    """The K of ``output.timeseries`` (``full``: 1, ``every:K``: K, ``off``: 0).

    Raises
    ------
    ValueError
        For anything else (the validator turns it into a one-line ConfigError).
    """
    if value in ("full", None):
        return 1
    if value in ("off", False):
        return 0
    if isinstance(value, str) and value.startswith("every:"):
        k = value[6:].strip()
        if k.isdigit() and 1 <= int(k) <= 10**9:
            return int(k)
    raise ValueError(f"expected full, off or every:K with an integer K >= 1, got {value!r}")


def _close(fd: list[int]) -> None:
    for f in fd:
        try:
            os.close(f)
        except OSError:
            pass
    fd.clear()


def _read_exact(fd: int, buf: memoryview, offset: int) -> None:
    done = 0
    while done < len(buf):
        n = os.preadv(fd, [buf[done : done + BLOCK_BYTES]], offset + done)
        if n <= 0:
            raise FuzzyMujocoError(f"the series spool file ended early ({done} of {len(buf)} bytes)")
        done += n


class DiskSeries(MutableMapping):
    """key → array of a recorded run, read from the run's spool file on first access.

    Parameters
    ----------
    fd
        The run's spool file (one per run, whatever the number of series: a process can hold many
        results without running out of file descriptors).
    segments
        Per key: its (offset, bytes) blocks in the file, in row order (one per chunk).
    shapes
        Per key: the row shape (float64, C order).
    rows
        Number of rows of every series.
    compress
        Whether :func:`write_npz` deflates this run's ``timeseries.npz`` (``output.compress``).
    """

    def __init__(
        self,
        fd: int | None,
        segments: dict[str, list[tuple[int, int]]],
        shapes: dict[str, tuple[int, ...]],
        rows: int,
        compress: bool = False,
    ):
        self._fd = [fd] if fd is not None else []
        self._segments = {k: list(v) for k, v in segments.items()}
        self._shapes = dict(shapes)
        self._loaded: dict[str, np.ndarray] = {}
        self.rows = int(rows)
        self.compress = bool(compress)
        self._finalizer = weakref.finalize(self, _close, self._fd)
        self._npz: tuple[NpzLayout, dict[str, int]] | None = None  # the file is laid out as the .npz
        self._npz_size = 0  # its size once finish_zip has written the directory
        self._named = False  # the file itself became a run's timeseries.npz (later saves copy it)

    def shape(self, key: str) -> tuple[int, ...]:
        """The full shape of series ``key`` without reading it."""
        if key in self._loaded:
            return tuple(self._loaded[key].shape)
        return (self.rows, *self._shapes[key])

    def blocks(self, key: str) -> Iterator[bytes]:
        """The raw float64 bytes of series ``key`` on disk, in pieces of at most :data:`BLOCK_BYTES`."""
        fd = self._fd[0]
        for off, size in self._segments[key]:
            done = 0
            while done < size:
                block = os.pread(fd, min(BLOCK_BYTES, size - done), off + done)
                if not block:
                    raise FuzzyMujocoError(f"series {key}: the spool file ended early")
                yield block
                done += len(block)

    def on_disk(self, key: str) -> bool:
        """Whether series ``key`` is still only on disk (not loaded or replaced in memory)."""
        return key in self._segments and key not in self._loaded and bool(self._fd)

    def __getitem__(self, key: str) -> np.ndarray:
        if key not in self._loaded:
            if key not in self._segments or not self._fd:
                raise KeyError(key)
            arr = np.empty(self.shape(key))
            view = arr.reshape(-1).view(np.uint8).data
            pos = 0
            for off, size in self._segments[key]:
                _read_exact(self._fd[0], view[pos : pos + size], off)
                pos += size
            self._loaded[key] = arr
        return self._loaded[key]

    def __setitem__(self, key: str, value: Any) -> None:
        self._npz = None  # the file no longer holds the series as they are
        self._loaded[key] = np.asarray(value)
        self._shapes.setdefault(key, tuple(np.shape(value)[1:]))

    def __delitem__(self, key: str) -> None:
        if key not in self._segments and key not in self._loaded:
            raise KeyError(key)
        self._npz = None
        self._loaded.pop(key, None)
        self._shapes.pop(key, None)
        self._segments.pop(key, None)

    def __iter__(self) -> Iterator[str]:
        return iter(list(self._segments) + [k for k in self._loaded if k not in self._segments])

    def __len__(self) -> int:
        return len(set(self._segments) | set(self._loaded))

    def laid_out(self) -> bool:
        """Whether the spool file is this run's ``.npz`` as it stands (:func:`write_npz` then copies it)."""
        return self._npz is not None and bool(self._fd) and set(self._npz[0].members) == set(self._segments)

    def npz_size(self) -> int:
        """Finish the laid-out file as a zip (once) and return its size in bytes."""
        if not self._npz_size:
            layout, crcs = self._npz  # type: ignore[misc]
            self._npz_size = finish_zip(self._fd[0], layout, self.rows, crcs)
        return self._npz_size

    def close(self) -> None:
        """Close the spool file (series already loaded stay usable; the others are gone)."""
        self._finalizer()
        for k in [k for k in self._segments if k not in self._loaded]:
            del self._segments[k]

    def __repr__(self) -> str:
        return f"DiskSeries({', '.join(f'{k}{self.shape(k)}' for k in self)})"


def _anonymous_file(folder: str | Path | None) -> int:
    """A read-write file without a name in ``folder`` (default: the temporary folder), gone with its
    descriptor: ``O_TMPFILE`` where the system has it (such a file can later be given a name, see
    :func:`_link_into`), else a ``mkstemp`` file unlinked at once."""
    where = str(folder) if folder is not None else tempfile.gettempdir()
    flag = getattr(os, "O_TMPFILE", 0)
    if flag:
        try:
            return os.open(where, flag | os.O_RDWR, 0o644)
        except OSError:
            pass  # a file system without it: the portable way
    try:
        fd, path = tempfile.mkstemp(prefix="fm-series-", suffix=".f8", dir=folder)
    except OSError as exc:
        raise FuzzyMujocoError(f"cannot create the series spool file: {exc.strerror or exc}") from None
    try:
        os.unlink(path)  # anonymous: removed with its descriptor, whatever happens
    except OSError:
        os.close(fd)
        raise
    return fd


def _link_into(fd: int, path: Path) -> bool:
    """Give the anonymous file ``fd`` the name ``path`` (Linux: ``linkat`` through ``/proc/self/fd``);
    False where that cannot be done (not an ``O_TMPFILE`` file, another file system, no ``/proc``)."""
    if not getattr(os, "O_TMPFILE", 0):
        return False
    try:
        fds = os.open("/proc/self/fd", os.O_RDONLY | getattr(os, "O_DIRECTORY", 0))
    except OSError:
        return False
    try:  # with a dir_fd, os.link is linkat(..., AT_SYMLINK_FOLLOW) (without one, link(2), which cannot follow)
        os.link(str(fd), path, src_dir_fd=fds, follow_symlinks=True)
    except OSError:
        return False
    finally:
        os.close(fds)
    return True


class SeriesSpool:
    """Appends rows of named float64 series to one anonymous file, keeping every ``stride``-th step.

    Each chunk adds one block per series; :class:`DiskSeries` gathers a series' blocks back.

    Parameters
    ----------
    shapes
        key → row shape, in the order the ``.npz`` lists them (``t`` first).
    stride
        Keep steps 0, K, 2K, ... (K = 1: every step).
    compress
        Carried to the :class:`DiskSeries` (``output.compress``).
    folder
        Where the file is made before it is unlinked (default: the temporary folder).
    capacity
        The most rows that will be kept (the run's planned ones): the file is then laid out as the final
        ``timeseries.npz`` (:class:`~fuzzy_mujoco.io.npz_layout.NpzLayout`), each row written once at its
        place, and :func:`write_npz` copies it whole. None: one block per chunk, streamed into the zip.
    """

    def __init__(
        self,
        shapes: Mapping[str, tuple[int, ...]],
        stride: int = 1,
        compress: bool = False,
        folder: str | Path | None = None,
        capacity: int | None = None,
    ):
        if stride < 1:
            raise ValueError(f"stride = {stride}; expected >= 1")
        self.stride = int(stride)
        self.compress = compress
        self.shapes = {k: tuple(s) for k, s in shapes.items()}
        self.rows = 0
        self.offset = 0
        self.segments: dict[str, list[tuple[int, int]]] = {k: [] for k in self.shapes}
        self.layout = NpzLayout(self.shapes, capacity) if capacity is not None and not compress else None
        self.crcs = {k: self.layout.initial_crc(k) for k in self.shapes} if self.layout else {}
        fd = _anonymous_file(folder)
        self._fd = [fd]
        self._finalizer = weakref.finalize(self, _close, self._fd)

    def append(self, chunk: Mapping[str, np.ndarray], lo: int) -> None:
        """Append the kept rows of a chunk whose first row is step ``lo`` (every array has the same rows)."""
        first = (-lo) % self.stride
        n = 0
        fd = self._fd[0]
        for key in self.shapes:
            block = chunk[key][first :: self.stride] if self.stride > 1 else chunk[key]
            n = len(block)
            if n == 0:
                continue
            mv = np.ascontiguousarray(block, dtype=np.float64).reshape(-1).view(np.uint8).data
            if self.layout is not None:
                self._place(key, mv, n)
                continue
            self.segments[key].append((self.offset, len(mv)))
            self.offset += len(mv)
            while len(mv):
                mv = mv[os.write(fd, mv) :]
        self.rows += n

    def _place(self, key: str, mv: memoryview, n: int) -> None:
        """Write a chunk's rows of ``key`` at their final place in the laid-out file, continuing its CRC."""
        m = self.layout.members[key]  # type: ignore[union-attr]
        if self.rows + n > self.layout.capacity:  # type: ignore[union-attr]
            raise FuzzyMujocoError(f"series {key}: more rows than the {self.layout.capacity} planned")  # type: ignore[union-attr]
        off = m.data_offset + self.rows * m.row_bytes
        segs = self.segments[key]
        if segs and segs[-1][0] + segs[-1][1] == off:  # one segment per series: contiguous rows
            segs[-1] = (segs[-1][0], segs[-1][1] + len(mv))
        else:
            segs.append((off, len(mv)))
        self.crcs[key] = zlib.crc32(mv, self.crcs[key])
        while len(mv):
            w = os.pwrite(self._fd[0], mv, off)
            mv, off = mv[w:], off + w

    def finish(self) -> DiskSeries:
        """The series written so far; the file now belongs to the returned mapping."""
        self._finalizer.detach()
        fd = self._fd[0] if self._fd else None
        self._fd = []
        ds = DiskSeries(fd, self.segments, self.shapes, self.rows, self.compress)
        if self.layout is not None:
            ds._npz = (self.layout, dict(self.crcs))
        return ds

    def discard(self) -> None:
        self._finalizer()


def _member_header(shape: tuple[int, ...]) -> dict[str, Any]:
    return {"descr": np.lib.format.dtype_to_descr(np.dtype(np.float64)), "fortran_order": False, "shape": shape}


def _write_members(zf: zipfile.ZipFile, series: Mapping[str, Any]) -> None:
    for key in series:
        with zf.open(f"{key}.npy", "w", force_zip64=True) as f:
            if not (isinstance(series, DiskSeries) and series.on_disk(key)):
                np.lib.format.write_array(f, np.asarray(series[key]), allow_pickle=False)
                continue
            np.lib.format.write_array_header_2_0(f, _member_header(series.shape(key)))
            for block in series.blocks(key):
                f.write(block)


def write_npz(path: str | Path, series: Mapping[str, Any], compress: bool | None = None) -> Path:
    """Write ``series`` as a ``.npz`` at ``path`` through a temporary file and ``os.replace``.

    Parameters
    ----------
    path
        Destination (its folder must exist and not be a symlink; the file is replaced atomically).
    series
        key → array, or a :class:`DiskSeries` (streamed from its files in blocks of :data:`BLOCK_BYTES`).
    compress
        Deflate the members; None: the DiskSeries' own setting (stored for a plain mapping).

    Raises
    ------
    FuzzyMujocoError
        If the destination is a symlink or cannot be written (the temporary file is removed).
    """
    path = Path(path)
    if path.is_symlink():
        raise FuzzyMujocoError(f"{path}: is a symlink; refusing to write through it (remove it first)")
    if path.parent.is_symlink():
        raise FuzzyMujocoError(f"{path.parent}: is a symlink; refusing to write into it")
    if compress is None:
        compress = bool(getattr(series, "compress", False))
    method = zipfile.ZIP_DEFLATED if compress else zipfile.ZIP_STORED
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    disk = series if isinstance(series, DiskSeries) and not compress and series.laid_out() else None
    try:
        if disk is not None and not disk._named:
            disk.npz_size()  # the headers and the zip directory written into the spool
            if _link_into(disk._fd[0], tmp):  # the spool itself becomes the file: no copy (like O_EXCL: no
                disk._named = True  # link over an existing name); later saves of this result copy it
                os.fsync(disk._fd[0])
                os.replace(tmp, path)
                return path
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o644)
        if disk is not None:  # the spool is the .npz already: one copy in the kernel
            try:
                copy_file(disk._fd[0], fd, disk.npz_size())
                os.fsync(fd)
            finally:
                os.close(fd)
            os.replace(tmp, path)
            return path
        with os.fdopen(fd, "wb") as raw:
            with zipfile.ZipFile(
                raw, "w", compression=method, allowZip64=True, compresslevel=COMPRESS_LEVEL if compress else None
            ) as zf:
                _write_members(zf, series)
            raw.flush()
            os.fsync(raw.fileno())
        os.replace(tmp, path)
    except BaseException as exc:  # an interrupt mid-write leaves no partial file either
        try:
            os.unlink(tmp)
        except OSError:
            pass
        if isinstance(exc, OSError):
            raise FuzzyMujocoError(f"{path}: cannot write: {exc.strerror or exc}") from None
        raise
    return path
