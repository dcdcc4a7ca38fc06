"""``fuzzy-mujoco plot``: PNG and PDF figures in the paper's panel layout, of the expected size."""

from __future__ import annotations

import argparse
import struct

import numpy as np
import pytest

import matplotlib  # noqa: E402,F401  (in the test extra)

from fuzzy_mujoco.cli import inspect as inspect_cli
from fuzzy_mujoco.viz import plotting  # noqa: E402
from fuzzy_mujoco.errors import FuzzyMujocoError  # noqa: E402
from fuzzy_mujoco.io.run_folder import write_timeseries  # noqa: E402


def png_size(path) -> tuple[int, int]:
    """(width, height) from the PNG header (the IHDR chunk)."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def fake_run(tmp_path, nussbaum: bool, n: int = 400):
    t = np.arange(n) * 0.05
    s = {"t": t, "e": np.c_[np.exp(-t), -np.exp(-t)], "e_dot": np.c_[-np.exp(-t), np.exp(-t)],
         "u": np.c_[np.sin(t), np.cos(t)], "theta_norm": np.c_[t, 2 * t]}
    if nussbaum:
        s["zeta"], s["N"] = t / 10, np.cos(t / 10) * (t / 10) ** 2
    tmp_path.mkdir(parents=True, exist_ok=True)
    write_timeseries(tmp_path, s)
    (tmp_path / "config.yaml").write_text("plant: {type: arm}\ncontroller: {type: nussbaum}\n")
    return tmp_path


@pytest.mark.parametrize("nussbaum, rows", [(False, 2), (True, 3)])
def test_plot_writes_a_png_and_a_pdf_of_the_expected_size(tmp_path, nussbaum, rows):
    run = fake_run(tmp_path / "run", nussbaum)
    png, pdf = plotting.plot_run(run, tmp_path / "figs")
    assert png.name == "figure.png" and pdf.name == "figure.pdf"
    w, h = png_size(png)
    panel_w, panel_h = plotting.PANEL_SIZE
    assert (w, h) == (round(2 * panel_w * plotting.DPI), round(rows * panel_h * plotting.DPI))
    assert (w, h) == plotting.figure_pixels(dict(np.load(run / "timeseries.npz")))
    assert png.stat().st_size > 20_000
    assert pdf.read_bytes()[:5] == b"%PDF-" and pdf.stat().st_size > 5_000


def test_plot_of_a_real_run_through_the_command_handler(tmp_path, capsys):
    from fuzzy_mujoco.cli.main import main

    run = tmp_path / "run"
    assert main(["run", "--quiet", "--set", "sim.duration=0.5", "--out", str(run)]) == 0
    args = argparse.Namespace(run_dir=str(run), out=None)
    assert inspect_cli.handlers()["plot"](args) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(run / "figure.png"), str(run / "figure.pdf")]
    assert png_size(run / "figure.png") == plotting.figure_pixels(dict(np.load(run / "timeseries.npz")))


def test_plot_and_view_name_what_is_missing(tmp_path):
    with pytest.raises(FuzzyMujocoError, match="no such run folder"):
        plotting.plot_run(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FuzzyMujocoError, match="timeseries.npz: missing"):
        plotting.plot_run(tmp_path / "empty")
    with pytest.raises(FuzzyMujocoError, match="no such run folder"):
        inspect_cli.cmd_view(argparse.Namespace(run_dir=str(tmp_path / "nope")))
    with pytest.raises(FuzzyMujocoError, match=r"run.rrd: missing; a run writes it only with --rerun save"):
        inspect_cli.cmd_view(argparse.Namespace(run_dir=str(tmp_path / "empty")))


def test_plot_without_matplotlib_names_the_extra(tmp_path, monkeypatch):
    import builtins

    real_import = builtins.__import__

    def no_matplotlib(name, *args, **kwargs):
        if name == "matplotlib" or name.startswith("matplotlib."):
            raise ImportError(name)
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    with pytest.raises(FuzzyMujocoError, match=r"pip install fuzzy-mujoco\[plot\]"):
        plotting.plot_run(fake_run(tmp_path / "run", False))


def test_view_runs_the_bundled_viewer_on_run_rrd(tmp_path, monkeypatch):
    run = tmp_path / "run"
    run.mkdir()
    (run / "run.rrd").write_bytes(b"")
    calls = []
    monkeypatch.setattr(inspect_cli.subprocess, "call", lambda cmd: calls.append(cmd) or 0)
    assert inspect_cli.handlers()["view"](argparse.Namespace(run_dir=str(run))) == 0
    (cmd,) = calls
    assert cmd[-1] == str(run / "run.rrd")
    assert cmd[0].endswith("rerun") or cmd[1:3] == ["-m", "rerun"]


def test_the_parsers_accept_view_and_plot():
    ap = argparse.ArgumentParser()
    inspect_cli.add_parsers(ap.add_subparsers(dest="command"))
    a = ap.parse_args(["plot", "RUN", "--out", "D"])
    assert (a.command, a.run_dir, a.out) == ("plot", "RUN", "D")
    assert ap.parse_args(["view", "RUN"]).run_dir == "RUN"
    assert set(inspect_cli.handlers()) == {"view", "plot"}
