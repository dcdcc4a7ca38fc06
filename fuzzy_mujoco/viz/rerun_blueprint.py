"""The default rerun blueprint: the panels of Figs. 2-7 beside the 3D view.

Used by :mod:`fuzzy_mujoco.viz.rerun_log`, which sends it with the first batch of a recording.
"""

from __future__ import annotations

from typing import Any

from fuzzy_mujoco.viz.rerun_scene import E_COLOR, E_DOT_COLOR, TRAIL_SECONDS, Scene3D, plant_camera


def _visible(width: int, i: int) -> list[bool]:
    return [j == i for j in range(width)]


def build_blueprint(
    p: int,
    *,
    nussbaum: bool,
    scene: bool,
    plant_name: str = "arm",
    extra: tuple[str, ...] = (),
    labels: tuple[str, ...] | None = None,
    camera: tuple[list[float], list[float]] | None = None,
) -> Any:
    """The default layout: the panels of Figs. 2-7 in a grid of two columns, the 3D view beside.

    Parameters
    ----------
    p
        Number of outputs: one error panel per output ((a), (b), ...).
    nussbaum
        Add panels N(ζ) and ζ (Figs. 4 and 7, (e) and (f)).
    scene
        Add the 3D view (and tabs with the other streams below it).
    plant_name
        ``arm`` names the error panels after the links, as the paper does.
    extra
        Paths of further streams, each a tab under the 3D view (e.g. ``/adaptation/k0``).
    labels, camera
        What the figures call each output, and the 3D view's (eye, target); None: from the plant registry
        (:func:`~fuzzy_mujoco.viz.plot_text.output_label`, :func:`~fuzzy_mujoco.viz.rerun_scene.plant_camera`).
        The writer child gets them from its parent, so that it never imports the plants.
    """
    import rerun as rr
    import rerun.blueprint as rrb

    letters = "abcdefghijklmnopqrstuvwxyz"
    legend = rrb.PlotLegend(corner="RightTop", visible=True)
    panels = []
    for i in range(p):
        if labels is not None and i < len(labels):
            who = labels[i]
        else:  # (the writer child always has the labels: it never imports plot_text, nor yaml with it)
            from fuzzy_mujoco.viz.plot_text import output_label

            who = output_label(plant_name, i)
        panels.append(
            rrb.TimeSeriesView(
                name=f"({letters[i]}) e{i + 1} and ė{i + 1}, {who}",
                origin="/errors",
                contents=["/errors/e", "/errors/e_dot"],
                plot_legend=legend,
                overrides={
                    "/errors/e": rr.SeriesLines(visible_series=_visible(p, i), colors=[E_COLOR] * p),
                    "/errors/e_dot": rr.SeriesLines(visible_series=_visible(p, i), colors=[E_DOT_COLOR] * p),
                },
            )
        )
    k = p
    panels.append(
        rrb.TimeSeriesView(
            name=f"({letters[k]}) control u", origin="/control", contents="/control/u", plot_legend=legend
        )
    )
    panels.append(
        rrb.TimeSeriesView(
            name=f"({letters[k + 1]}) ‖θ‖", origin="/adaptation", contents="/adaptation/theta_norm", plot_legend=legend
        )
    )
    if nussbaum:
        panels.append(
            rrb.TimeSeriesView(
                name=f"({letters[k + 2]}) N(ζ)", origin="/nussbaum", contents="/nussbaum/N", plot_legend=legend
            )
        )
        panels.append(
            rrb.TimeSeriesView(
                name=f"({letters[k + 3]}) ζ", origin="/nussbaum", contents="/nussbaum/zeta", plot_legend=legend
            )
        )
    grid = rrb.Grid(*panels, grid_columns=2, name="Figs. 2-7")
    tabs = [
        rrb.TimeSeriesView(name="y and y_d", origin="/outputs", plot_legend=legend),
        rrb.TimeSeriesView(name="S", origin="/errors", contents="/errors/S", plot_legend=legend),
        rrb.TimeSeriesView(name="disturbance d", origin="/control", contents="/control/d", plot_legend=legend),
        rrb.TimeSeriesView(
            name="true D and minors", origin="/plant", contents=["/plant/D", "/plant/minors"], plot_legend=legend
        ),
    ]
    titles = {"/nussbaum/zeta_dot": "ζ̇", "/adaptation/k0": "k0", "/adaptation/n_active": "active rules"}
    tabs += [
        rrb.TimeSeriesView(name=titles.get(path, path.rsplit("/", 1)[-1]), origin=path, plot_legend=legend)
        for path in extra
    ]
    side: list[Any] = []
    if scene:
        eye, target = camera if camera is not None else plant_camera(plant_name)
        trail_range = rrb.VisibleTimeRanges(
            timeline="sim_time",
            start=rrb.TimeRangeBoundary.cursor_relative(seconds=-TRAIL_SECONDS),
            end=rrb.TimeRangeBoundary.cursor_relative(seconds=0.0),
        )
        side.append(
            rrb.Spatial3DView(
                name="3D: actual (solid) and desired (ghost)",
                origin=Scene3D.ROOT,
                eye_controls=rrb.EyeControls3D(position=eye, look_target=target, eye_up=[0.0, 0.0, 1.0]),
                overrides={f"{Scene3D.ROOT}/trail/{which}": trail_range for which in ("actual", "desired")},
                line_grid=rrb.LineGrid3D(visible=True),
            )
        )
    side.append(rrb.Tabs(*tabs))
    right = rrb.Vertical(*side, row_shares=[3, 2] if scene else None)
    return rrb.Blueprint(
        rrb.Horizontal(grid, right, column_shares=[3, 2]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline="sim_time", play_state="following"),
    )


# ------------------------------------------------------------------------------------------- sink
