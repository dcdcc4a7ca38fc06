"""``fuzzy-mujoco plot``: figures an engineer can read (issue 12), checked on the Figure, not just the file.

Units on every y axis (rad for the arm, never rad for the academic plant), e and ė on their own axes,
the paper's panels (a)-(f) plus y vs y_d, a rest-of-run axis from t = 2 s whose scale ignores the kick,
legends above the data, u1 and u2 in distinct styles with a min-max band when they chatter, the title
with status and overrides, and plots of diverged, interrupted, empty and 1-3 row runs.
"""

from __future__ import annotations

import argparse
import json
import os
import struct

import matplotlib  # (in the test extra)
import matplotlib.colors
import numpy as np
import pytest

from fuzzy_mujoco.cli import inspect as inspect_cli
from fuzzy_mujoco.config.loader import dump_config, load_config
from fuzzy_mujoco.errors import FuzzyMujocoError
from fuzzy_mujoco.io.resources import config_path
from fuzzy_mujoco.io.run_folder import write_timeseries
from fuzzy_mujoco.viz import plot_axes, plot_lines, plot_text, plotting
from tests.support.cli import cli


def png_size(path) -> tuple[int, int]:
    """(width, height) from the PNG header (the IHDR chunk)."""
    head = path.read_bytes()[:24]
    assert head[:8] == b"\x89PNG\r\n\x1a\n" and head[12:16] == b"IHDR"
    return struct.unpack(">II", head[16:24])


def fake_series(n: int = 2000, dt: float = 0.01, nussbaum: bool = True, chatter: bool = False):
    """A run-like series: a u kick of 68 at t = 0 that decays by t = 1 s, |u| ≤ 15 from t = 2 s."""
    t = np.arange(n) * dt
    kick = 68.0 * np.exp(-10 * t)
    u1 = kick + 10 * np.sin(t)
    u2 = 0.5 * kick + 5 * np.cos(t) + (8.0 * (-1.0) ** np.arange(n) if chatter else 0.0)
    s = {"t": t, "e": np.c_[np.exp(-t), -np.exp(-t)], "e_dot": np.c_[-np.exp(-t), np.exp(-t)],
         "u": np.c_[u1, u2], "theta_norm": np.c_[t, 2 * t], "y": np.c_[np.sin(t), np.sin(t)],
         "yd": np.c_[np.sin(t), np.sin(t)] + 0.01}
    if nussbaum:
        s["zeta"], s["N"] = t / 10, np.cos(t / 10) * (t / 10) ** 2
    return s


def config_text(name="paper/ex1_controller3.yaml", overrides=()):
    return dump_config(load_config(config_path(name), list(overrides)))


def fake_run(path, series=None, cfg=None, metrics=None):
    path.mkdir(parents=True, exist_ok=True)
    write_timeseries(path, fake_series() if series is None else series)
    (path / "config.yaml").write_text(config_text() if cfg is None else cfg)
    m = {"status": "completed", "message": "", "t_end": 20.0} if metrics is None else metrics
    (path / "metrics.json").write_text(json.dumps(m))
    return path


def ylabel_axes(fig):
    return [ax for ax in fig.axes if ax.get_ylabel()]


def panel_titles(fig):
    return [ax.get_title(loc="left") for ax in fig.axes if ax.get_title(loc="left")]


# --- what the figure shows --------------------------------------------------------------------------

def test_every_y_axis_of_the_arm_names_its_unit():
    fig = plotting.make_figure(fake_series(), plant_type="arm")
    labels = [ax.get_ylabel() for ax in ylabel_axes(fig)]
    assert "$e_1$ (rad)" in labels and r"$\dot e_1$ (rad/s)" in labels and "$e_2$ (rad)" in labels
    assert "$u$ (N·m)" in labels and r"$\|\theta\|$ (N·m)" in labels and "$y_1$ (rad)" in labels
    assert r"$N(\zeta)$ (–)" in labels and r"$\zeta$ (–)" in labels
    # every strip has a labelled axis (the rest-of-run axis of a split strip shares its label's unit)
    assert all(ax.get_ylabel() for ax in fig.axes if ax.get_gid() in ("zoom", "full"))
    assert all("(" in lab and lab.endswith(")") for lab in labels)


def test_the_academic_plant_never_says_rad():
    fig = plotting.make_figure(fake_series(), plant_type="academic")
    labels = [ax.get_ylabel() for ax in ylabel_axes(fig)]
    assert labels and not any("rad" in lab or "N·m" in lab for lab in labels)
    assert "$e_1$ (a.u.)" in labels and r"$\dot e_1$ (a.u./s)" in labels and "$u$ (a.u.)" in labels
    assert all("output" in t for t in panel_titles(fig) if "tracking errors" in t)


def test_units_come_from_the_plant_class_when_it_declares_them(monkeypatch):
    from fuzzy_mujoco.plants.arm import ArmPlant

    monkeypatch.setattr(ArmPlant, "OUTPUT_UNITS", ("deg", "mm"), raising=False)
    monkeypatch.setattr(ArmPlant, "INPUT_UNITS", "kN", raising=False)
    assert plot_text.plant_units("arm", 2) == (["deg", "mm"], ["kN", "kN"])
    labels = [ax.get_ylabel() for ax in ylabel_axes(plotting.make_figure(fake_series(), plant_type="arm"))]
    assert "$e_2$ (mm)" in labels and r"$\dot e_1$ (deg/s)" in labels and "$u$ (kN)" in labels
    assert plot_text.plant_units("no-such-plant", 2) == (["a.u."] * 2, ["a.u."] * 2)


@pytest.mark.parametrize("nussbaum, lettered", [(False, "abcd"), (True, "abcdef")])
def test_the_paper_panels_in_order_after_y_versus_y_d(nussbaum, lettered):
    s = fake_series(nussbaum=nussbaum)
    fig = plotting.make_figure(s)
    titles = panel_titles(fig)
    assert len(titles) == plotting.panel_count(s) == 2 + len(lettered)
    assert titles[:2] == ["link 1: output and reference", "link 2: output and reference"]
    assert [t[1] for t in titles[2:]] == list(lettered)
    assert titles[2:6] == ["(a) tracking errors of link 1", "(b) tracking errors of link 2",
                           "(c) control input signals", "(d) norm of fuzzy parameters"]
    if nussbaum:
        assert titles[6:] == [r"(e) evolution of $N(\zeta)$", r"(f) evolution of $\zeta$"]
    # y against y_d: both drawn on the output panel, y_d dashed
    ax_y = next(ax for ax in fig.axes if ax.get_title(loc="left").startswith("link 1"))
    labels = {line.get_label(): line for line in ax_y.get_lines()}
    assert {"$y_1$", "$y_{d1}$"} <= set(labels) and labels["$y_{d1}$"].get_linestyle() == "--"


def test_e_and_e_dot_are_on_separate_axes():
    fig = plotting.make_figure(fake_series())
    e_ax = [ax for ax in fig.axes if ax.get_ylabel() == "$e_1$ (rad)"]
    ed_ax = [ax for ax in fig.axes if ax.get_ylabel() == r"$\dot e_1$ (rad/s)"]
    assert len(e_ax) == len(ed_ax) == 1 and e_ax[0] is not ed_ax[0]
    assert e_ax[0].get_position().y0 > ed_ax[0].get_position().y1  # e above ė
    assert e_ax[0].get_ylim() != ed_ax[0].get_ylim()


def test_each_strip_is_one_continuous_axis_over_the_run_with_a_zoom_on_the_first_2_s():
    s = fake_series()
    fig = plotting.make_figure(s)
    run = [ax for ax in fig.axes if ax.get_gid() == "run"]
    zoom = [ax for ax in fig.axes if ax.get_gid() == "zoom"]
    assert len(run) == len(zoom) == 2 * 2 + 4  # two strips in (a), (b); one in (c)-(f)
    t0, t1 = s["t"][0], s["t"][-1]
    for ax in run:  # the whole run, from just before t0 (a value at t0 clears the spine) to the end
        lo, hi = ax.get_xlim()
        assert lo < t0 and hi == pytest.approx(t1)
        assert all(line.get_xdata()[0] == t0 for line in ax.get_lines() if line.get_label().startswith("$"))
    for ax in zoom:
        lo, hi = ax.get_xlim()
        assert lo < t0 and hi == plotting.ZOOM_FROM == 2.0
    u_run = next(ax for ax in run if "u_1" in str(ax.get_legend_handles_labels()))
    u_zoom = next(ax for ax in zoom if ax.get_ylabel() == "$u$ (N·m)")
    assert u_zoom.get_ylim()[1] >= 68.0  # the kick, drawn from its own sample (not a bin mean), is in the zoom
    u1 = next(line for line in u_zoom.get_lines() if line.get_label() == "$u_1$")
    assert u1.get_ydata()[0] == pytest.approx(68.0)
    assert u_run.get_ylim()[1] < 20.0  # and does not set the whole run's scale (|u| ≤ 15 after 2 s)...
    notes = [t.get_text() for t in u_run.texts]  # ...which says what it leaves off scale and marks it
    assert any(n.startswith("off scale before t = 2 s: up to 68") for n in notes), notes
    assert any(line.get_marker() == "^" for line in u_run.get_lines())


def test_a_whole_run_axis_keeps_its_full_scale_when_nothing_dwarfs_it():
    s = fake_series()
    s["u"] = np.c_[np.sin(s["t"]), np.cos(s["t"])]  # no kick
    fig = plotting.make_figure(s)
    u_run = next(ax for ax in fig.axes if ax.get_gid() == "run" and "u_1" in str(ax.get_legend_handles_labels()))
    assert not u_run.texts and u_run.get_ylim()[1] >= 1.0


def test_a_colour_means_one_output_in_the_whole_figure():
    fig = plotting.make_figure(fake_series())
    by_label = {}
    for ax in fig.axes:
        for line in ax.get_lines():
            by_label.setdefault(line.get_label(), set()).add(line.get_color())
    e1 = {line.get_color() for ax in fig.axes if ax.get_ylabel() in ("$e_1$ (rad)", r"$\dot e_1$ (rad/s)")
          for line in ax.get_lines()[:1]}
    e2 = {line.get_color() for ax in fig.axes if ax.get_ylabel() in ("$e_2$ (rad)", r"$\dot e_2$ (rad/s)")
          for line in ax.get_lines()[:1]}
    assert e1 == by_label["$u_1$"] == by_label[r"$\|\theta_1\|$"] == by_label["$y_1$"] == {plot_lines.BLUE}
    assert e2 == by_label["$u_2$"] == by_label[r"$\|\theta_2\|$"] == by_label["$y_2$"] == {plot_lines.VERMILLION}
    nz = [ax for ax in fig.axes if ax.get_ylabel() in (r"$N(\zeta)$ (–)", r"$\zeta$ (–)")]
    assert nz and all(ax.get_lines()[0].get_color() == "k" for ax in nz)  # of no one output: black


def test_short_runs_are_not_split():
    fig = plotting.make_figure(fake_series(n=240))  # 2.39 s < SPLIT_MIN_DURATION
    assert {ax.get_gid() for ax in fig.axes} == {"full"}
    fig = plotting.make_figure(fake_series(n=300))  # 2.99 s: a zoom on 0-2 s beside the whole 2.99 s
    assert {ax.get_xlim()[1] for ax in fig.axes if ax.get_gid() == "zoom"} == {2.0}


def test_legends_sit_above_the_data():
    fig = plotting.make_figure(fake_series(chatter=True))
    fig.canvas.draw()
    legends = [(ax, ax.get_legend()) for ax in fig.axes if ax.get_legend() is not None]
    assert len(legends) >= 4  # y1, y2, u, ‖θ‖
    for ax, leg in legends:
        assert leg.get_window_extent().y0 >= ax.get_window_extent().y1 - 1


def test_u1_and_u2_keep_the_paper_styles_and_a_chattering_u_becomes_a_band():
    fig = plotting.make_figure(fake_series(n=20_000, dt=0.001, chatter=True))
    u_rest = next(ax for ax in fig.axes if ax.get_gid() == "run" and "u_1" in str(ax.get_legend_handles_labels()))
    lines = {line.get_label(): line for line in u_rest.get_lines()}
    u1, u2 = lines["$u_1$"], lines["$u_2$"]
    assert u1.get_linestyle() == ":" and u2.get_linestyle() == "-"  # the paper: u1 dotted, u2 solid
    assert u1.get_color() != u2.get_color()
    assert len(u2.get_xdata()) <= plot_axes.BINS["run"] + 1  # decimated: 20 000 samples, one point per bin
    # u2's min-max band is filled, u1's outlined (two thin edges in u1's colour), so overlaps stay apart
    assert len(u_rest.collections) == 1 and tuple(u_rest.collections[0].get_facecolor()[0][:3]) == \
        matplotlib.colors.to_rgb(u2.get_color())
    edges = [ln for ln in u_rest.get_lines() if ln.get_color() == u1.get_color() and ln is not u1
             and ln.get_marker() in ("None", "", None)]  # not the off-scale mark of the kick
    assert len(edges) == 2 and all(ln.get_linewidth() < u1.get_linewidth() for ln in edges)


def test_the_envelope_keeps_min_and_max_and_averages_the_chatter():
    t = np.arange(1000) * 0.01
    y = np.where(np.arange(1000) % 2, 3.0, -1.0)
    tm, lo, mean, hi = plot_lines.envelope(t, y, bins=100)
    assert tm.size == 100 and np.all(lo == -1.0) and np.all(hi == 3.0) and np.allclose(mean, 1.0)
    t2 = np.arange(7116) * 5e-4  # not a multiple of the bin count: the blocks still cover the run evenly
    tm2, lo2, _, hi2 = plot_lines.envelope(t2, np.sin(t2), bins=900)
    assert tm2.size == 900 and t2[-1] - tm2[-1] < 5e-4 * 7116 / 900
    assert np.ptp(np.diff(tm2)) < 1e-3 and np.all(hi2 - lo2 < 0.01)
    y[5:15] = np.inf  # non-finite samples are skipped, not an infinite band
    y[20:30] = np.nan  # and a bin with nothing finite is a gap
    _, lo, _, hi = plot_lines.envelope(t, y, bins=100)
    assert np.isnan(hi[2]) and np.isnan(lo[2])
    assert np.all(np.delete(hi, 2) == 3.0) and np.all(np.delete(lo, 2) == -1.0)


def test_a_torque_limit_is_drawn_on_the_input_panel():
    fig = plotting.make_figure(fake_series(), u_limit=[5.0, 5.0])
    u_ax = next(ax for ax in fig.axes if ax.get_ylabel() == "$u$ (N·m)")
    limits = [line for line in u_ax.get_lines() if line.get_color() == plot_axes.LIMIT["color"]]
    assert sorted(float(line.get_ydata()[0]) for line in limits) == [-5.0, 5.0]
    assert "±limit" in u_ax.get_legend_handles_labels()[1]


def test_a_diverging_tail_gets_a_symlog_axis_and_an_ordinary_run_does_not():
    for n, kind in ((200, "full"), (400, "run")):  # one axis (2 s), or zoom + whole run (4 s)
        s = fake_series(n=n, nussbaum=False)
        s["u"][-5:] *= 1e5
        fig = plotting.make_figure(s, end_mark=True)
        u_ax = next(ax for ax in fig.axes if ax.get_gid() == kind and "u_1" in str(ax.get_legend_handles_labels()))
        assert u_ax.get_yscale() == "symlog"
        assert u_ax.get_xlim()[1] > s["t"][-1]  # room for the end mark
        assert any(list(ln.get_xdata()) == [s["t"][-1]] * 2 for ln in u_ax.get_lines())  # the mark itself
    assert all(ax.get_yscale() == "linear" for ax in plotting.make_figure(fake_series()).axes)


# --- the title ---------------------------------------------------------------------------------------

def test_the_title_states_status_and_the_overrides_of_the_nearest_packaged_config(tmp_path):
    cfg = config_text(overrides=["sim.torque_limit=5", "controller.k1=0.2"])
    run = fake_run(tmp_path / "run", cfg=cfg, metrics={"status": "diverged", "t_end": 0.448,
                                                        "message": "u exceeded 1e+09 at t = 0.448 s"})
    title = plot_text.figure_title(plot_text.read_config(run), plot_text.read_metrics(run), 19.99, 2000)
    first, second = title.splitlines()
    assert first.startswith("Example 1 (two-link arm), controller 3: diverged: u exceeded 1e+09")
    assert second == "overrides of configs/paper/ex1_controller3.yaml: sim.torque_limit=5, controller.k1=0.2"


def test_the_title_of_an_unchanged_paper_config_says_none_and_gives_the_figures(tmp_path):
    m = {"status": "completed", "t_end": 20.0, "rms_error_tail": [0.00073, 0.0004], "max_abs_torque": [38.2, 28.9]}
    title = plot_text.figure_title(load_config(config_path("paper/ex2_controller1.yaml")), m, 20.0, 100000)
    head = ("Example 2 (academic plant), controller 1: completed, tail RMS e = 0.00073, 0.0004 a.u.; "
            "peak |u| = 38.2, 28.9 a.u.")
    assert title.splitlines() == [head, "overrides of configs/paper/ex2_controller1.yaml: none"]
    assert "not tracking" in plot_text.status_text({"status": "completed", "tracking": False}, 20.0, 10**5)


def test_overrides_ignore_output_keys_and_are_counted_beyond_the_limit():
    ref = load_config(config_path("paper/ex1_controller1.yaml"))
    run = load_config(config_path("paper/ex1_controller1.yaml"),
                      ["output.rerun=save", "sim.duration=3", "sim.timestep=0.002", "controller.k0=1",
                       "controller.k1=1", "controller.lambda=3", "plant.x0=[0,0,0,0]", "controller.robust.k=2"])
    diff = plot_text.config_diff(run, ref)
    assert [k for k, _ in diff] == ["plant.x0", "sim.duration", "sim.timestep", "controller.lambda",
                                    "controller.k1", "controller.k0", "controller.robust.k"]
    text = plot_text.overrides_text("X", diff)
    assert text.startswith("overrides of X: plant.x0=0, sim.duration=3") and text.endswith("and 1 more")


@pytest.mark.parametrize("argv, code, status, override", [
    (["--set", "sim.duration=0.5"], 0, "controller 1: completed", "sim.duration=0.5"),
    # the README's unknown-direction example at a 1 ms step: diverges at t = 0.448 s, exit 3
    ([str(config_path("paper/ex1_controller3.yaml")), "--set", "plant.control_direction=-1", "--set", "sim.timestep=0.001"],
     3, "controller 3: diverged: u exceeded", "plant.control_direction=-1")])
def test_real_runs_through_the_command_handler(tmp_path, capsys, argv, code, status, override):
    from fuzzy_mujoco.cli.main import main

    run = tmp_path / "run"
    assert main(["run", "--quiet", *argv, "--out", str(run)]) == code
    capsys.readouterr()
    assert inspect_cli.handlers()["plot"](argparse.Namespace(run_dir=str(run), out=None)) == 0
    printed = capsys.readouterr().out.split()
    assert printed == [str(run / "figure.png"), str(run / "figure.pdf")]
    series = dict(np.load(run / "timeseries.npz"))
    assert png_size(run / "figure.png") == plotting.figure_pixels(series)
    title = plot_text.figure_title(plot_text.read_config(run), plot_text.read_metrics(run), 0.5, len(series["t"]))
    assert status in title and override in title


# --- runs that ended early, and where the figure goes --------------------------------------------------

@pytest.mark.parametrize("rows, status", [(0, "interrupted"), (1, "diverged"), (3, "interrupted")])
def test_plots_of_empty_and_very_short_runs(tmp_path, rows, status):
    s = {k: v[:rows] for k, v in fake_series().items()}
    if rows:
        s["u"][-1] = np.inf  # the sample that ended a diverged run
    run = fake_run(tmp_path / "run", series=s, metrics={"status": status, "t_end": rows * 0.01, "message": ""})
    png, pdf = plotting.plot_run(run)
    assert png_size(png) == plotting.figure_pixels(s) and pdf.read_bytes()[:5] == b"%PDF-"
    title = plot_text.figure_title(plot_text.read_config(run), plot_text.read_metrics(run),
                                   float(s["t"][-1]) if rows else None, rows)
    assert status in title
    assert ("no samples recorded" in title) if rows == 0 else (f"{rows} sample" in title)


def test_a_run_without_metrics_or_config_still_plots(tmp_path):
    run = tmp_path / "run"
    run.mkdir()
    write_timeseries(run, fake_series(n=50))
    png, _ = plotting.plot_run(run)
    assert png_size(png)[0] == round(plotting.FIG_WIDTH * plotting.DPI)


def test_out_names_one_file_and_never_replaces_an_existing_one(tmp_path):
    run = fake_run(tmp_path / "run", series=fake_series(n=100))
    (out,) = plotting.plot_run(run, tmp_path / "fig.png")
    assert out == tmp_path / "fig.png" and png_size(out)[0] > 0
    assert not (run / "figure.png").exists()
    with pytest.raises(FuzzyMujocoError, match="already exists; choose another file name"):
        plotting.plot_run(run, tmp_path / "fig.png")
    assert plotting.plot_run(run, tmp_path / "fig.png", overwrite=True) == [out]
    (tmp_path / "notes.txt").write_text("keep")
    with pytest.raises(FuzzyMujocoError, match="is a file; expected a folder or a file name ending in"):
        plotting.plot_run(run, tmp_path / "notes.txt")
    assert (tmp_path / "notes.txt").read_text() == "keep"


def test_a_planted_symlink_is_refused_not_followed(tmp_path):
    run = fake_run(tmp_path / "run", series=fake_series(n=100))
    victim = tmp_path / "victim"
    victim.write_text("precious")
    (run / "figure.png").symlink_to(victim)
    with pytest.raises(FuzzyMujocoError, match="symlink"):
        plotting.plot_run(run)
    assert victim.read_text() == "precious"


def test_the_command_line_gives_one_line_and_exit_2_for_an_existing_out_file(tmp_path):
    run = fake_run(tmp_path / "run", series=fake_series(n=10))
    existing = tmp_path / "existing.png"
    existing.write_bytes(b"old")
    env = dict(os.environ, MPLBACKEND="Agg")
    proc = cli("plot", str(run), "--out", str(existing), env=env, timeout=120)
    assert proc.returncode == 2, proc.stderr
    assert proc.stderr.count("\n") == 1 and "Traceback" not in proc.stderr and "already exists" in proc.stderr
    assert existing.read_bytes() == b"old"


# --- errors and the other command ------------------------------------------------------------------

def test_plot_and_view_name_what_is_missing(tmp_path):
    with pytest.raises(FuzzyMujocoError, match="no such run folder"):
        plotting.plot_run(tmp_path / "nope")
    (tmp_path / "empty").mkdir()
    with pytest.raises(FuzzyMujocoError, match="timeseries.npz: missing"):
        plotting.plot_run(tmp_path / "empty")
    (tmp_path / "bad").mkdir()
    (tmp_path / "bad" / "timeseries.npz").write_bytes(b"not a zip")
    with pytest.raises(FuzzyMujocoError, match="timeseries.npz: cannot read"):
        plotting.plot_run(tmp_path / "bad")
    s = fake_series(n=10)
    s["u"] = s["u"][:5]
    with pytest.raises(FuzzyMujocoError, match="'u' has shape"):
        plotting.plot_run(fake_run(tmp_path / "ragged", series=s))
    s = fake_series(n=10)
    s["e"] = np.array([["a", "b"]] * 10)
    with pytest.raises(FuzzyMujocoError, match="'e' holds <U1 values, expected numbers"):
        plotting.plot_run(fake_run(tmp_path / "text", series=s))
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

    run = fake_run(tmp_path / "run", series=fake_series(n=10))
    monkeypatch.setattr(builtins, "__import__", no_matplotlib)
    with pytest.raises(FuzzyMujocoError, match=r"pip install fuzzy-mujoco\[plot\]"):
        plotting.plot_run(run)


def test_view_runs_the_bundled_viewer_on_run_rrd(tmp_path, monkeypatch):
    run = tmp_path / "run"
    run.mkdir()
    (run / "run.rrd").write_bytes(b"")
    calls = []
    monkeypatch.setenv("DISPLAY", ":99")  # view refuses to start a window without a display
    monkeypatch.setattr(inspect_cli.subprocess, "call", lambda cmd: calls.append(cmd) or 0)
    args = argparse.Namespace(run_dir=str(run), bind="127.0.0.1", port=9876)
    assert inspect_cli.handlers()["view"](args) == 0
    (cmd,) = calls
    assert cmd[-1] == str(run / "run.rrd")
    assert cmd[0].endswith("rerun") or cmd[1:3] == ["-m", "rerun"]
    assert "127.0.0.1" in cmd  # bound to loopback


def test_the_parsers_accept_view_and_plot():
    ap = argparse.ArgumentParser()
    inspect_cli.add_parsers(ap.add_subparsers(dest="command"))
    a = ap.parse_args(["plot", "RUN", "--out", "D"])
    assert (a.command, a.run_dir, a.out) == ("plot", "RUN", "D")
    assert ap.parse_args(["view", "RUN"]).run_dir == "RUN"
    assert set(inspect_cli.handlers()) == {"view", "plot"}
