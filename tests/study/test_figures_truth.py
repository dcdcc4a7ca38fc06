"""Figures that tell the truth: labels, units, colours, scales and legends of compare's figures.

Every check reads the matplotlib objects (labels, scales, line colours, the legend's box), not pixels.
"""

from __future__ import annotations

import numpy as np
import pytest

pytest.importorskip("matplotlib")

from fuzzy_mujoco.study import figures  # noqa: E402
from fuzzy_mujoco.study.labels import metric_label, run_labels  # noqa: E402
from fuzzy_mujoco.study.overlay import make_overlay, run_colour  # noqa: E402


def _series(n=400, p=2, nussbaum=False, scale=1.0):
    t = np.linspace(0.0, 4.0, n)
    s = {
        "t": t,
        "e": scale * np.c_[np.sin(t), np.cos(t)][:, :p],
        "u": np.c_[t, -t][:, :p],
        "theta_norm": np.c_[t + 1, t + 2][:, :p],
    }
    if nussbaum:
        s["N"] = -t
    return s


def _flat(ctype, **extra):
    base = {"controller.type": ctype, "plant.type": "arm", "sim.timestep": 0.001, "controller.kp": None}
    base.update({"controller.adaptation.gamma0": None if ctype in ("smc", "pd") else [500.0, 500.0]})
    if ctype == "smc":
        base["controller.lam"] = [5.0, 5.0]
    if ctype == "pd":
        base["controller.kp"] = [100.0, 100.0]
    base.update(extra)
    return base


def test_run_labels_name_the_controller_and_tell_apart_runs_that_differ_only_by_type():
    cfgs = [_flat("direct"), _flat("smc"), _flat("pd")]
    names = run_labels(cfgs, ["ex1-c1", "smc", "pd"])
    assert names == ["direct", "smc", "pd"]  # keys only one controller has are not noise in the label
    cfgs = [_flat("direct", **{f"k{i}": i for i in range(6)}), _flat("direct", **{f"k{i}": -i for i in range(6)})]
    names = run_labels(cfgs, ["a", "b"])
    assert all(n.startswith("direct, ") for n in names) and "…" not in "".join(names)
    assert names[0] != names[1] and "+2 keys" in names[0]  # k0 is equal; k1..k5 differ: 3 shown, 2 counted
    same = run_labels([_flat("direct"), _flat("direct")], ["run-a", "run-b"])
    assert same == ["direct (run-a)", "direct (run-b)"]


def test_metric_labels_carry_the_declared_unit():
    assert metric_label("rms_error_tail.1", ("rad", "N·m")) == "tail RMS e1 (rad)"
    assert metric_label("control_energy.2", ("rad", "N·m")) == "∫u2²dt (N·m²·s)"
    assert metric_label("zeta_final", ("rad", "N·m")) == "final ζ (–)"
    assert metric_label("something_new.1", ("rad", "N·m")) == "something_new.1"


def test_overlay_one_colour_per_run_in_every_panel_legend_inside_units_and_time_ticks():
    runs = [("direct", _series()), ("indirect", _series(scale=2)), ("nussbaum", _series(nussbaum=True))]
    runs[2] = ("nussbaum, " + "a very long label " * 12, runs[2][1])
    fig = make_overlay(runs, ("rad", "N·m"))
    fig.canvas.draw()
    axes = [ax for ax in fig.axes if ax.get_visible()]
    assert [ax.get_ylabel() for ax in axes] == [
        "e1 (rad)", "e2 (rad)", "u1 (N·m)", "u2 (N·m)", "‖θ1‖ (N·m)", "‖θ2‖ (N·m)", "N(ζ) (–)"]
    for ax in axes[:-1]:
        assert [line.get_color() for line in ax.get_lines()] == [run_colour(k, 3) for k in range(3)]
    assert [line.get_color() for line in axes[-1].get_lines()] == [run_colour(2, 3)]  # N(ζ): controller 3's colour
    legend = fig.legends[0]
    box, page = legend.get_window_extent(), fig.bbox
    assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0 and box.y1 <= page.y1
    assert [h.get_color() for h in legend.legend_handles] == [run_colour(k, 3) for k in range(3)]
    bottoms = [axes[-1], axes[-2]]  # N(ζ) ends column 1, ‖θ2‖ ends column 2
    for ax in bottoms:
        assert ax.get_xlabel() == "t (s)"
        assert any(t.get_visible() and t.get_text() for t in ax.get_xticklabels())
    figures._plt().close(fig)


@pytest.fixture
def captured(monkeypatch):
    """The figures compare would write, kept open instead of saved."""
    kept = []

    def keep(fig, path, tight=True):
        kept.append(fig)
        return path

    monkeypatch.setattr(figures, "save", keep)
    yield kept
    for fig in kept:
        figures._plt().close(fig)


def _gain_table():
    rows, run = [], 0
    for g in (50.0, 200.0, 500.0, 1000.0, 2000.0):
        for sigma in (0.0005, 0.05):
            for k0 in (0.05, 0.2, 0.8):
                err = (10.0 / g if sigma < 0.01 else 1.5) * (1 + k0)
                rows.append({"run": run, "gamma": g, "sigma": sigma, "k0": k0, "status": "completed",
                             "rms_error_tail.1": err})
                run += 1
    return rows


def test_line_plot_one_line_per_other_value_log_axes_units_and_tolerance(captured, tmp_path):
    ctx = figures.Context(tolerance=0.05)
    figures.line_plot(_gain_table(), "gamma", "rms_error_tail.1", tmp_path / "x.png", ["sigma", "k0"], ctx)
    (fig,) = captured
    ax = fig.axes[0]
    assert ax.get_xscale() == "log" and ax.get_yscale() == "log"  # γ 50-2000 and errors 0.005-3
    assert ax.get_ylabel() == "tail RMS e1 (rad)"
    names = [line.get_label() for line in ax.get_lines()]
    assert names[:6] == [f"sigma={s}, k0={k}" for s in ("0.0005", "0.05") for k in ("0.05", "0.2", "0.8")]
    colours = {line.get_label(): line.get_color() for line in ax.get_lines()}
    assert colours["sigma=0.0005, k0=0.05"] == colours["sigma=0.0005, k0=0.8"] != colours["sigma=0.05, k0=0.05"]
    tol = [line for line in ax.get_lines() if line.get_label().startswith("tracking tolerance")]
    assert len(tol) == 1 and tol[0].get_ydata()[0] == 0.05 and tol[0].get_label() == "tracking tolerance 0.05 rad"
    line = next(v for v in ax.get_lines() if v.get_label() == "sigma=0.0005, k0=0.2")
    assert np.allclose(line.get_ydata(), [10.0 / g * 1.2 for g in (50.0, 200.0, 500.0, 1000.0, 2000.0)])


def test_heatmap_cell_labels_contrast_with_their_cell(captured, tmp_path):
    figures.heatmap(_gain_table(), ["gamma", "sigma"], "rms_error_tail.1", tmp_path / "h.png", figures.Context(), ["k0"])
    (fig,) = captured
    ax = fig.axes[0]
    image = ax.get_images()[0]
    for text in ax.texts:
        x, y = text.get_position()
        rgba = image.cmap(image.norm(image.get_array()[int(y), int(x)]))
        lin = [c / 12.92 if c <= 0.04045 else ((c + 0.055) / 1.055) ** 2.4 for c in rgba[:3]]
        cell = 0.2126 * lin[0] + 0.7152 * lin[1] + 0.0722 * lin[2]
        contrast = {"k": (cell + 0.05) / 0.05, "w": 1.05 / (cell + 0.05)}  # WCAG contrast ratios
        assert contrast[text.get_color()] == max(contrast.values()), (text.get_text(), rgba)
        assert contrast[text.get_color()] >= 4.5  # WCAG AA for text
    assert {t.get_color() for t in ax.texts} == {"k", "w"}  # viridis: dark and yellow cells both present
    assert "over k0, samples" in fig.axes[1].get_ylabel()


def test_box_plot_spanning_decades_is_logarithmic(captured, tmp_path):
    rows = [{"run": i, "base": b, "status": "completed", "rms_error_tail.1": v * (1 + 0.1 * i)}
            for i in range(5) for b, v in (("c1", 0.05), ("c3", 0.001))]
    figures.box_plot(rows, ["base"], "rms_error_tail.1", tmp_path / "b.png", figures.Context())
    ax = captured[0].axes[0]
    assert ax.get_yscale() == "log" and ax.get_ylabel() == "tail RMS e1 (rad)"
    near = [{**r, "rms_error_tail.1": 1.0 + 0.01 * r["run"]} for r in rows]
    figures.box_plot(near, ["base"], "rms_error_tail.1", tmp_path / "b.png", figures.Context())
    assert captured[1].axes[0].get_yscale() == "linear"


def test_log_axes_for_log_spaced_parameters_only():
    assert figures.log_spaced([50, 200, 500, 1000, 2000]) and figures.log_spaced([0.0005, 0.005, 0.05, 0.5])
    assert figures.log_spaced([1e-4, 2e-4, 2.5e-4, 3e-4, 4e-4, 5e-4, 1e-3, 2e-3, 5e-3, 1e-2])
    assert not figures.log_spaced([1, 5, 10]) and not figures.log_spaced([0.2, 0.4, 0.6])
    assert not figures.log_spaced(np.random.default_rng(0).uniform(0.0, 0.5, 50))  # sampled x0: linear
    assert not figures.log_spaced([-1.0, 10.0, 100.0])


def test_overlay_draws_a_chattering_series_as_means_over_a_band_in_the_runs_colour():
    import matplotlib.colors

    s = _series(n=5000)
    s["u"] = s["u"] + 8.0 * (-1.0) ** np.arange(5000)[:, None]  # switching at the step rate
    fig = make_overlay([("smooth", _series(n=300)), ("chatter", s)])
    u1 = next(ax for ax in fig.axes if ax.get_ylabel() == "u1 (N·m)")
    (band,) = u1.collections
    assert tuple(band.get_facecolor()[0][:3]) == matplotlib.colors.to_rgb(run_colour(1, 2))
    line = u1.get_lines()[1]
    assert line.get_ydata()[0] == s["u"][0, 0] and len(line.get_xdata()) <= 901  # first sample, then bin means
    x, y = line.get_xdata()[1:], line.get_ydata()[1:]
    assert np.all(np.abs(y - x) < 2.0)  # u = t ± 8: the bin means stay near t, the samples would not
    figures._plt().close(fig)
