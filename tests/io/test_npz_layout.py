"""The spool laid out as the final ``timeseries.npz``: rows written once, a valid zip whatever the run's end."""

from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from fuzzy_mujoco.io import series_store
from fuzzy_mujoco.io.npz_layout import npy_header
from fuzzy_mujoco.io.series_store import SeriesSpool, write_npz

SHAPES = {"t": (), "e": (2,), "theta": (2, 3)}


def _spool(rows: int, capacity: int, stride: int = 1, chunk: int = 3):
    rng = np.random.default_rng(rows)
    data = {"t": np.arange(rows, dtype=float), "e": rng.normal(size=(rows, 2)), "theta": rng.normal(size=(rows, 2, 3))}
    sp = SeriesSpool(SHAPES, stride=stride, capacity=capacity)
    for lo in range(0, rows, chunk):
        sp.append({k: v[lo : lo + chunk] for k, v in data.items()}, lo)
    return sp.finish(), data


@pytest.mark.parametrize(("rows", "capacity", "stride"), [(10, 10, 1), (7, 10, 1), (10, 4, 3), (0, 5, 1)])
def test_the_laid_out_spool_is_the_npz_numpy_reads(tmp_path, rows, capacity, stride, monkeypatch):
    ds, data = _spool(rows, capacity, stride)
    assert ds.laid_out()
    monkeypatch.setattr(series_store, "_write_members", None)  # the zip writer must not be used
    path = write_npz(tmp_path / "timeseries.npz", ds)
    with zipfile.ZipFile(path) as z:
        assert z.testzip() is None  # every member's CRC-32 is right, also when the run ended early
        assert [i.filename for i in z.infolist()] == ["t.npy", "e.npy", "theta.npy"]
    got = np.load(path)
    for k, v in data.items():
        assert np.array_equal(got[k], v[::stride]), k
        assert np.array_equal(ds[k], v[::stride]), k


def test_a_changed_series_falls_back_to_the_zip_writer(tmp_path):
    ds, data = _spool(6, 6)
    ds["e"] = np.zeros((6, 2))
    assert not ds.laid_out()
    got = np.load(write_npz(tmp_path / "x.npz", ds))
    assert np.array_equal(got["e"], np.zeros((6, 2))) and np.array_equal(got["theta"], data["theta"])


def test_a_compressed_run_is_not_laid_out(tmp_path):
    sp = SeriesSpool(SHAPES, capacity=4, compress=True)
    assert sp.layout is None


def test_more_rows_than_planned_is_an_error():
    sp = SeriesSpool({"t": ()}, capacity=2)
    with pytest.raises(Exception, match="more rows than the 2 planned"):
        sp.append({"t": np.arange(3.0)}, 0)


@pytest.mark.parametrize("shape", [(0,), (5, 2), (123456, 2, 3)])
def test_npy_header_is_numpys_own(shape):
    b = io.BytesIO()
    np.lib.format.write_array(b, np.zeros(shape))
    h = npy_header(shape)
    assert b.getvalue()[: len(h)] == h
    assert npy_header((3,), len(npy_header((123456,)))).endswith(b" \n")  # fewer rows: same length, padded


@pytest.mark.skipif(not hasattr(__import__("os"), "O_TMPFILE"), reason="O_TMPFILE is Linux's")
def test_the_first_save_names_the_spool_itself_and_later_saves_copy_it(tmp_path, monkeypatch):
    import os

    ds, data = _spool(9, 9)
    copies = []
    real_copy = series_store.copy_file
    monkeypatch.setattr(series_store, "copy_file", lambda *a: copies.append(a) or real_copy(*a))
    first = write_npz(tmp_path / "a.npz", ds)
    assert os.stat(first).st_ino == os.fstat(ds._fd[0]).st_ino and not copies  # no byte copied
    assert oct(os.stat(first).st_mode & 0o777) == oct(0o644 & ~_umask())
    second = write_npz(tmp_path / "b.npz", ds)
    assert os.stat(second).st_ino != os.stat(first).st_ino and len(copies) == 1  # its own file
    for path in (first, second):
        with zipfile.ZipFile(path) as z:
            assert z.testzip() is None
        got = np.load(path)
        assert all(np.array_equal(got[k], v) for k, v in data.items())
    del ds  # the spool's descriptor closed: the named file stays
    assert np.array_equal(np.load(first)["e"], data["e"])


def test_a_spool_that_cannot_be_named_is_copied(tmp_path, monkeypatch):
    ds, data = _spool(5, 5)
    monkeypatch.setattr(series_store, "_link_into", lambda fd, path: False)  # e.g. another file system
    got = np.load(write_npz(tmp_path / "x.npz", ds))
    assert np.array_equal(got["theta"], data["theta"])


def _umask() -> int:
    import os

    m = os.umask(0)
    os.umask(m)
    return m
