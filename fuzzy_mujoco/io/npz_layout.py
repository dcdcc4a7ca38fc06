"""A run's series spool laid out as its final ``timeseries.npz``, so the rows are written once.

When the number of rows is known ahead (a run's planned steps), :class:`NpzLayout` reserves in the
spool file, for each series in order, the zip member's local header, the ``.npy`` header (sized for the
planned rows) and the rows themselves, and the spool writes each chunk straight to its final place,
keeping each member's CRC-32 as it goes. :func:`finish_zip` then fills the headers in and appends the
central directory, and the run folder's ``timeseries.npz`` is a kernel-side copy of that file
(``os.copy_file_range``): no second pass over the series in Python, no second CRC (issue 19).

A run that stops early leaves unused space at the end of each member's reservation: the zip format
allows bytes between members (readers follow the central directory), and the ``.npy`` header is
rewritten for the rows actually recorded, padded to the same length. The file is a stored (not
deflated) zip64 archive that ``numpy.load`` and ``zipfile`` read like the one ``np.savez`` writes.
"""

from __future__ import annotations

import os
import struct
import zlib
from dataclasses import dataclass
from typing import Mapping

ROW_DTYPE = "<f8"
_LOCAL = struct.Struct("<IHHHHHIIIHH")
_LOCAL_Z64 = struct.Struct("<HHQQ")
_CENTRAL = struct.Struct("<IHHHHHHIIIHHHHHII")
_CENTRAL_Z64 = struct.Struct("<HHQQQ")
_END_Z64 = struct.Struct("<IQHHIIQQQQ")
_LOCATOR_Z64 = struct.Struct("<IIQI")
_END = struct.Struct("<IHHHHIIH")
_VERSION = 45  # zip64
_DOS_DATE, _DOS_TIME = (1980 - 1980) << 9 | 1 << 5 | 1, 0  # 1980-01-01 00:00, as np.savez's zipfile writes
_FFFF, _FFFFFFFF = 0xFFFF, 0xFFFFFFFF


def npy_header(shape: tuple[int, ...], length: int | None = None) -> bytes:
    """The ``.npy`` format 1.0 header of a C-order float64 array of ``shape``, padded with spaces to
    ``length`` bytes (default: the next multiple of 64, as numpy writes it)."""
    body = f"{{'descr': '{ROW_DTYPE}', 'fortran_order': False, 'shape': {tuple(shape)!r}, }}".encode("latin1")
    need = 10 + len(body) + 1
    if length is None:
        length = need + (-need) % 64
    if length < need or length - 10 > 0xFFFF:
        raise ValueError(f"an .npy header of shape {shape} does not fit in {length} bytes")
    return b"\x93NUMPY\x01\x00" + struct.pack("<H", length - 10) + body + b" " * (length - need) + b"\n"


@dataclass(frozen=True)
class Member:
    """One series' reservation: zip local header at ``offset``, ``.npy`` header, then ``capacity`` rows."""

    name: bytes
    shape: tuple[int, ...]
    offset: int
    header_len: int
    data_offset: int
    row_bytes: int


class NpzLayout:
    """Where each series lives in a spool file that becomes ``timeseries.npz`` (see the module docstring).

    Parameters
    ----------
    shapes
        key → row shape (float64), in the order of the members.
    capacity
        Rows reserved per series (the run's planned rows).
    """

    def __init__(self, shapes: Mapping[str, tuple[int, ...]], capacity: int):
        self.capacity = int(capacity)
        self.members: dict[str, Member] = {}
        off = 0
        for key, shape in shapes.items():
            name = f"{key}.npy".encode()
            hlen = len(npy_header((self.capacity, *shape)))
            local = _LOCAL.size + len(name) + _LOCAL_Z64.size
            row = 8 * int(_prod(shape))
            self.members[key] = Member(name, tuple(shape), off, hlen, off + local + hlen, row)
            off += local + hlen + self.capacity * row
        self.end = off

    def initial_crc(self, key: str) -> int:
        """CRC-32 of member ``key``'s ``.npy`` header for a full reservation (rows then continue it)."""
        m = self.members[key]
        return zlib.crc32(npy_header((self.capacity, *m.shape), m.header_len))


def _prod(shape: tuple[int, ...]) -> int:
    n = 1
    for s in shape:
        n *= int(s)
    return n


def _data_crc(fd: int, start: int, size: int, crc: int) -> int:
    done = 0
    while done < size:
        block = os.pread(fd, min(1 << 20, size - done), start + done)
        if not block:
            raise OSError("the series spool file ended early")
        crc = zlib.crc32(block, crc)
        done += len(block)
    return crc


def finish_zip(fd: int, layout: NpzLayout, rows: int, crcs: Mapping[str, int]) -> int:
    """Write the headers for ``rows`` recorded rows and the central directory; returns the file's size.

    ``crcs`` are the running CRCs of :meth:`NpzLayout.initial_crc` continued over each member's rows; with
    fewer rows than reserved the headers change, so the CRCs are taken again from the file.
    """
    central = bytearray()
    for key, m in layout.members.items():
        header = npy_header((rows, *m.shape), m.header_len)
        size = m.header_len + rows * m.row_bytes
        crc = (
            crcs[key]
            if rows == layout.capacity
            else _data_crc(fd, m.data_offset, rows * m.row_bytes, zlib.crc32(header))
        )
        local = _LOCAL.pack(
            0x04034B50, _VERSION, 0, 0, _DOS_TIME, _DOS_DATE, crc, _FFFFFFFF, _FFFFFFFF, len(m.name), _LOCAL_Z64.size
        )
        os.pwrite(fd, local + m.name + _LOCAL_Z64.pack(1, 16, size, size) + header, m.offset)
        central += _CENTRAL.pack(
            0x02014B50, _VERSION | 3 << 8, _VERSION, 0, 0, _DOS_TIME, _DOS_DATE, crc, _FFFFFFFF, _FFFFFFFF,
            len(m.name), _CENTRAL_Z64.size, 0, 0, 0, 0o100644 << 16, _FFFFFFFF,
        )  # fmt: skip
        central += m.name + _CENTRAL_Z64.pack(1, 24, size, size, m.offset)
    n = len(layout.members)
    cd_off, cd_size = layout.end, len(central)
    z64_off = cd_off + cd_size
    tail = _END_Z64.pack(0x06064B50, _END_Z64.size - 12, _VERSION, _VERSION, 0, 0, n, n, cd_size, cd_off)
    tail += _LOCATOR_Z64.pack(0x07064B50, 0, z64_off, 1)
    tail += _END.pack(0x06054B50, 0, 0, min(n, _FFFF), min(n, _FFFF), _FFFFFFFF, _FFFFFFFF, 0)
    os.pwrite(fd, bytes(central) + tail, cd_off)
    size = z64_off + len(tail)
    os.ftruncate(fd, size)
    return size


def copy_file(src: int, dst: int, size: int) -> None:
    """Copy ``size`` bytes from the start of ``src`` to ``dst`` in the kernel (``copy_file_range``, else
    ``sendfile``, else read/write in blocks)."""
    done = 0
    copy = getattr(os, "copy_file_range", None)
    while done < size:
        n = 0
        if copy is not None:
            try:
                n = copy(src, dst, size - done, done, done)
            except OSError:
                copy = None
                continue
        else:
            block = os.pread(src, min(1 << 20, size - done), done)
            n = os.pwrite(dst, block, done) if block else 0
        if n <= 0:
            raise OSError("the series spool file ended early")
        done += n
