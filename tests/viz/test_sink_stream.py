"""Sinks (rerun) read each chunk's rows as it passes: the series stay on disk, memory stays flat."""

from __future__ import annotations

import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.io.chunk_rows import ChunkRows
from fuzzy_mujoco.io.series_store import DiskSeries
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.sim.experiment import Experiment
from fuzzy_mujoco.viz import rerun_log


def test_chunk_rows_are_indexed_by_step():
    a = np.arange(20.0).reshape(10, 2)
    r = ChunkRows(a, 100)  # steps 100..109
    assert r.shape == (110, 2) and len(r) == 110
    np.testing.assert_array_equal(r[100:110], a)
    np.testing.assert_array_equal(r[slice(101, 110, 3)], a[1::3])
    np.testing.assert_array_equal(r[np.array([100, 109])], a[[0, 9]])
    assert r[105, 1] == a[5, 1]
    for bad in (slice(99, 105), np.array([99]), 5):
        with pytest.raises(IndexError):
            r[bad]


def test_a_sink_gets_every_row_once_and_the_series_stay_on_disk():
    class Copy:
        def __init__(self):
            self.parts, self.kinds = [], set()

        def write(self, buf, lo, hi):
            self.kinds.add(type(buf["u"]))
            self.parts.append(np.array(buf["u"][lo:hi]))

        def close(self):
            pass

    sink = Copy()
    res = run(load_config(None, ["sim.duration=0.35"]), sinks=(sink,), chunk=100)
    assert sink.kinds == {ChunkRows}
    assert isinstance(res.series, DiskSeries)  # not full-length arrays in memory
    np.testing.assert_array_equal(np.concatenate(sink.parts), res.series["u"])


def test_the_rerun_sink_holds_a_bounded_number_of_rows(tmp_path, monkeypatch):
    monkeypatch.setattr(rerun_log, "MAX_PENDING_ROWS", 40)
    cfg = load_config(None, ["sim.duration=0.3"])
    exp = Experiment.from_config(cfg)
    sink = rerun_log.RerunSink(
        "save", path=tmp_path / "run.rrd", experiment=exp, options=rerun_log.SinkOptions(recording_id="b", flush_seconds=60)
    )
    sent = []
    real = sink._send
    sink._send = lambda buf, lo, hi: (sent.append((lo, hi)), real(buf, lo, hi))
    res = run(cfg, experiment=exp, sinks=(sink,), chunk=10)
    sink.close()
    assert sent[0] == (0, 10) and all(hi - lo <= 40 for lo, hi in sent)
    assert [lo for lo, _ in sent[1:]] == [hi for _, hi in sent[:-1]] and sent[-1][1] == len(res.series["t"])
