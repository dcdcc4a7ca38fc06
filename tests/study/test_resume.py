"""``--resume`` treats results.csv as untrusted input, and any accepted spec can be resumed.

Each test damages a finished sweep's table the way the audit of issue 20 did, resumes it, and checks that
the final table is the reference table (no foreign column, no foreign run), that the damaged file is kept
beside it, and that one notice says so.
"""

from __future__ import annotations

import shutil

import pytest

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.study.driver import run_sweep, sweep
from fuzzy_mujoco.study.resume import MAX_CELL
from tests.support.sweep import rows_without_wall_time

SPEC = {"base": "paper/ex1_controller1", "overrides": ["sim.duration=0.05"],
        "grid": {"controller.adaptation.sigma": [0.005, 0.5]},
        "samples": {"n": 6, "seed": 4, "plant.params.me": {"uniform": [1.0, 4.0]}}}


_text = rows_without_wall_time


@pytest.fixture(scope="module")
def finished(tmp_path_factory):
    out = tmp_path_factory.mktemp("ref") / "s"
    run_sweep(SPEC, out=out, workers=1)
    return out


def _resume(finished, tmp_path, damage):
    folder = tmp_path / "s"
    shutil.copytree(finished, folder)
    path = folder / "results.csv"
    original = path.read_bytes()
    path.write_bytes(damage(original))
    notices: list[str] = []
    outcome = run_sweep(resume=folder, workers=1, notice=notices.append)
    return folder, outcome, notices, original


def _header_renamed(old, new):
    def damage(data):
        head, _, rest = data.partition(b"\n")
        return head.replace(old.encode(), new.encode(), 1) + b"\n" + rest
    return damage


@pytest.mark.parametrize("old, new", [
    ("status", "state"), ("run", "index"), ("rms_error_tail.1", "rms_error_tial.1"),
], ids=["status", "run", "a metric"])
def test_a_renamed_column_makes_the_file_damaged_and_every_run_runs_again(finished, tmp_path, old, new):
    folder, outcome, notices, original = _resume(finished, tmp_path, _header_renamed(old, new))
    assert outcome.ran == 12 and outcome.counts == {"completed": 12}
    assert _text(folder) == _text(finished)  # no foreign column, nothing lost
    assert (folder / "results.csv.damaged").read_bytes() == _header_renamed(old, new)(original)
    assert len(notices) == 1 and "results.csv.damaged" in notices[0]


def _append(line: bytes):
    return lambda data: data + line


def _row(data: bytes, index: int) -> bytes:
    return data.splitlines(keepends=True)[1 + index]


@pytest.mark.parametrize("damage, reason", [
    (_append(b"3,0.5,\xff\xfe,completed\n"), "is not UTF-8"),
    (_append(b"3," + b"x" * 200_000 + b"\n"), f"longer than {MAX_CELL} characters"),
    (_append(b'3,"' + b"y" * 140_000 + b'"\n'), f"longer than {MAX_CELL} characters"),
    (lambda d: d + _row(d, 0).replace(b"0,", b"999,", 1), "run 999 is not in this 12-run sweep"),
    (lambda d: d + _row(d, 4), "run 4 appears twice"),
    (lambda d: d.replace(_row(d, 2), _row(d, 2).replace(b"0.005,", b"0.05,", 1)), "but the sweep gives it"),
    (lambda d: d.replace(_row(d, 7), _row(d, 7).replace(b"completed", b"running", 1)), "is not one of"),
], ids=["utf-8", "200k-cell", "csv-field-limit", "run-999", "twice", "wrong-value", "status"])
def test_a_bad_row_is_never_kept_its_run_runs_again_and_the_file_is_kept(finished, tmp_path, damage, reason):
    folder, outcome, notices, original = _resume(finished, tmp_path, damage)
    assert _text(folder) == _text(finished)
    assert outcome.counts == {"completed": 12} and outcome.exit_code == 0 and outcome.missing == 0
    assert {int(r["run"]) for r in outcome.best + outcome.worst} <= set(range(12))
    assert (folder / "results.csv.damaged").read_bytes() == damage(original)
    assert len(notices) == 1 and reason in notices[0]
    assert outcome.ran <= 1  # only a run whose own row was dropped runs again


def test_a_row_torn_by_a_kill_is_dropped_without_a_notice(finished, tmp_path):
    folder, outcome, notices, _ = _resume(finished, tmp_path, lambda d: d[: d.rindex(b"\n", 0, -1) + 20])
    assert outcome.ran == 1 and notices == [] and not (folder / "results.csv.damaged").exists()
    assert _text(folder) == _text(finished)


def test_a_spec_with_900_kb_of_non_ascii_text_is_stored_as_utf8_and_resumes(tmp_path):
    spec = {**SPEC, "samples": {"n": 1, "seed": 1}, "grid": {}, "description": "é" * 440_000}
    out = tmp_path / "s"
    run_sweep(spec, out=out, workers=1)
    stored = (out / "sweep.yaml").read_bytes()
    assert 880_000 < len(stored) < 1_000_000 and "é" * 100 in stored.decode("utf-8")
    assert run_sweep(resume=out, workers=1).ran == 0


def test_a_50_mb_description_is_refused_before_anything_is_written(tmp_path):
    with pytest.raises(ConfigError, match="more than 1000000 characters"):
        sweep({**SPEC, "description": "z" * 50_000_000}, out=tmp_path / "s", workers=1)
    assert not (tmp_path / "s").exists()


def test_a_spec_whose_sweep_yaml_could_not_be_read_back_is_refused_at_start(tmp_path):
    with pytest.raises(ConfigError, match="could not be read back by --resume"):
        run_sweep({**SPEC, "description": "é" * 600_000}, out=tmp_path / "s", workers=1)
    assert not (tmp_path / "s").exists()
