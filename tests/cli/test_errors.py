"""The command line's one-line errors: bad ``--set``, bad values, a runs root that is a file, warnings on stderr."""

from __future__ import annotations

import pytest

from fuzzy_mujoco.cli.main import main
from tests.support.cli import QUICK, cli, one_error_line


# Also: --set without '=', config warnings, help texts ----------------------------------------------------
def test_set_without_equals_says_so_not_file_not_found(tmp_path):
    proc = cli("run", "--set", "sim.duration", "5", "--out", str(tmp_path / "o"))
    assert proc.returncode == 2
    err = one_error_line(proc)
    assert "expected KEY=VALUE, got 'sim.duration' (no '=')" in err and "file not found" not in err


def test_config_warnings_go_to_stderr(tmp_path, monkeypatch, capsys):
    from fuzzy_mujoco.config import loader

    monkeypatch.setattr(
        loader, "config_warnings", lambda cfg: ["sim.timestep: 0.001 s is unsafe for nussbaum"], raising=False
    )
    assert main(["run", *QUICK, "--quiet", "--out", str(tmp_path / "w")]) == 0
    assert "fuzzy-mujoco: warning: sim.timestep: 0.001 s is unsafe for nussbaum\n" in capsys.readouterr().err
    assert main(["validate", *QUICK]) == 0
    assert "fuzzy-mujoco: warning: sim.timestep" in capsys.readouterr().err


@pytest.mark.parametrize(
    "override",
    [
        "controller.fuzzy.universes.q1.lo=[1]",
        "controller.fuzzy.universes.q1.lo=abc",
        "controller.fuzzy.universes.q1.n_sets=2.5",
    ],
)
def test_bad_universe_values_exit_2_without_traceback(tmp_path, override):
    proc = cli("validate", "--set", override, timeout=120)
    assert proc.returncode == 2 and "Traceback" not in proc.stderr
    assert len(proc.stderr.strip().splitlines()) == 1 and override.split("=")[0] in proc.stderr


def test_runs_root_that_is_a_file(tmp_path):
    root = tmp_path / "runs"
    root.write_text("not a folder")
    proc = cli("run", "--set", "sim.duration=0.01", "--runs-root", str(root), timeout=120)
    assert proc.returncode == 2 and "is a file" in proc.stderr and "Traceback" not in proc.stderr
