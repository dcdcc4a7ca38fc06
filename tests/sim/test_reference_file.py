"""``reference.file``: the empty path, bounded reading of the CSV, and one parse per process (issue 20 items 6, 9)."""

from __future__ import annotations

import os
import tracemalloc
from pathlib import Path

import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.sim import reference_file as RF


@pytest.mark.parametrize("kind", ["sinusoid", "file"])
def test_an_empty_reference_file_is_refused_naming_the_key(kind: str) -> None:
    with pytest.raises(ConfigError) as info:
        load_config(overrides=["reference.file=''", f"reference.type={kind}"], notices=[])
    msg = str(info.value)
    assert "reference.file" in msg and "null" in msg and "\n" not in msg
    cfg = load_config(overrides=["reference.file=null"], notices=[])  # "no file" is null
    assert cfg["reference"]["file"] is None


def _csv(path: Path, rows: int = 6, comments: int = 0, scale: float = 1.0) -> Path:
    body = "".join(f"{k * 0.1!r}, {scale * k!r}, 0.0\n" for k in range(rows))
    path.write_text("# c\n" * comments + "t, yd1, yd2\n" + body)
    return path


def test_comment_lines_count_against_the_line_limit(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(RF, "MAX_ROWS", 10)
    RF.read_reference_csv(_csv(tmp_path / "ok.csv", rows=5, comments=4), 2)  # 10 lines: accepted
    with pytest.raises(ConfigError) as info:  # 4 rows of data only, but 11 lines
        RF.read_reference_csv(_csv(tmp_path / "yd.csv", rows=4, comments=6), 2)
    msg = str(info.value)
    assert "yd.csv:11" in msg and "at most 10 lines" in msg and "reference.file" in msg and "\n" not in msg


def test_a_file_of_comment_lines_stops_at_the_limit_in_bounded_memory(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(RF, "MAX_ROWS", 20_000)
    path = tmp_path / "hashes.csv"
    path.write_bytes(b"##\n" * 200_000)  # 600 kB: 10x the line limit
    tracemalloc.start()
    try:
        with pytest.raises(ConfigError, match=r"hashes.csv:20001: .*at most 20000 lines"):
            RF.read_reference_csv(path, 2)
        peak = tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()
    # reading the whole file and splitting it held every line at once (~50 B a line: 10 MB here, 1.8 GB
    # for 63 MB of ##); a line at a time holds one
    assert peak < 1_000_000, peak


def test_a_long_line_and_bad_utf8_are_refused_naming_the_line(tmp_path: Path, monkeypatch) -> None:
    monkeypatch.setattr(RF, "MAX_LINE", 64)
    long = tmp_path / "long.csv"
    long.write_text("# " + "x" * 100 + "\nt, yd1, yd2\n")
    with pytest.raises(ConfigError, match=r"long.csv:1: .*at most 64 bytes"):
        RF.read_reference_csv(long, 2)
    bad = tmp_path / "bad.csv"
    bad.write_bytes(b"t, yd1, yd2\n0, 0, 0\n# caf\xe9\n")
    with pytest.raises(ConfigError, match=r"bad.csv:3: .*UTF-8"):
        RF.read_reference_csv(bad, 2)


def test_the_file_is_parsed_once_per_process_until_it_changes(tmp_path: Path, monkeypatch) -> None:
    from fuzzy_mujoco.sim.experiment import Experiment

    calls = []
    parse = RF._parse
    monkeypatch.setattr(RF, "_parse", lambda *a: calls.append(a) or parse(*a))
    _csv(tmp_path / "yd.csv", rows=30)
    (tmp_path / "run.yaml").write_text("reference: {type: file, file: yd.csv}\nsim: {duration: 2.0}\n")
    cfg = load_config(tmp_path / "run.yaml", notices=[])  # the validator builds the reference once...
    Experiment.from_config(cfg)  # ...the run builds it again...
    Experiment.from_config(cfg)  # ...and so does each run of a sweep worker
    assert len(calls) == 1
    table = RF.reference_table(tmp_path / "yd.csv", 2, 0.0)[2]
    assert table[0, 0, 29] == 29.0

    st = os.stat(tmp_path / "yd.csv")
    _csv(tmp_path / "yd.csv", rows=30, scale=2.0)  # same size? no matter: the content hash is in the key
    os.utime(tmp_path / "yd.csv", ns=(st.st_atime_ns, st.st_mtime_ns))
    assert RF.reference_table(tmp_path / "yd.csv", 2, 0.0)[2][0, 0, 29] == 58.0
    assert len(calls) == 2
    RF.reference_table(tmp_path / "yd.csv", 2, 1e-3)  # α is in the key too
    assert len(calls) == 3
