"""A chunk's rows seen as the whole series, indexed by step: what a sink's ``write(buf, lo, hi)`` gets."""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import numpy as np


class ChunkRows:
    """One series' rows of the current chunk, indexed by step: ``rows[k]`` is step k, for lo <= k < hi.

    What a sink's ``write(buf, lo, hi)`` gets for each key (the series go to the spool, not to memory,
    so a run with rerun on stays flat): ``buf[key][lo:hi]``, ``buf[key][slice(a, hi, 3)]`` or
    ``buf[key][steps]`` (an integer array) read the chunk as if it were the whole series. The rows are
    valid only during that call (the chunk's buffers are reused): a sink that keeps them copies them.
    """

    __slots__ = ("array", "lo")

    def __init__(self, array: np.ndarray, lo: int):
        self.array, self.lo = array, int(lo)

    @property
    def shape(self) -> tuple[int, ...]:
        """(hi, ...): the shape of the series up to this chunk's last row."""
        return (self.lo + len(self.array), *self.array.shape[1:])

    @property
    def dtype(self) -> np.dtype:
        return self.array.dtype

    def _rows(self, i: Any) -> Any:
        lo = self.lo
        if isinstance(i, slice):
            if (i.start is not None and i.start < lo) or (i.stop is not None and i.stop < lo):
                raise IndexError(f"rows {i.start}:{i.stop}: this chunk holds steps {lo} to {self.shape[0] - 1}")
            return slice(None if i.start is None else i.start - lo, None if i.stop is None else i.stop - lo, i.step)
        idx = np.asarray(i)
        if idx.dtype.kind not in "iu":
            raise TypeError(f"index rows by step (an integer, a slice or integer array), not {type(i).__name__}")
        if idx.size and int(idx.min()) < lo:
            raise IndexError(f"step {int(idx.min())}: this chunk holds steps {lo} to {self.shape[0] - 1}")
        return idx - lo

    def __getitem__(self, i: Any) -> np.ndarray:
        if isinstance(i, tuple):
            return self.array[(self._rows(i[0]), *i[1:])]
        return self.array[self._rows(i)]

    def __len__(self) -> int:
        return self.shape[0]


def chunk_window(views: Mapping[str, np.ndarray], lo: int) -> dict[str, ChunkRows]:
    """key → :class:`ChunkRows` of a chunk whose first row is step ``lo`` (the sinks' ``buf``)."""
    return {k: ChunkRows(v, lo) for k, v in views.items()}
