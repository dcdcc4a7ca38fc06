"""The words on a comparison figure: metric names with their units, swept keys with theirs, run labels.

A metric column of a sweep table is ``NAME`` or ``NAME.i`` (output i). :data:`METRICS` declares, per
metric name, what it measures and its unit in terms of the plant's output unit ``{y}`` (rad for the
arm) and input unit ``{u}`` (N·m), so an axis reads ``tail RMS e1 (rad)`` rather than
``rms_error_tail.1``. A config key's unit is the schema's (:class:`fuzzy_mujoco.config.schema.Key`).
"""

from __future__ import annotations

import contextlib
import json
from collections.abc import Mapping, Sequence
from typing import Any

METRICS: dict[str, tuple[str, str]] = {
    "rms_error": ("RMS e{i}", "{y}"),
    "rms_error_tail": ("tail RMS e{i}", "{y}"),
    "iae": ("IAE ∫|e{i}|dt", "{y}·s"),
    "ise": ("ISE ∫e{i}²dt", "{y}²·s"),
    "max_abs_error_tail": ("tail max |e{i}|", "{y}"),
    "max_abs_torque": ("peak |u{i}|", "{u}"),
    "max_abs_torque_after_first_step": ("peak |u{i}| after the first step", "{u}"),
    "control_energy": ("∫u{i}²dt", "{u}²·s"),
    "theta_norm_max": ("max ‖θ{i}‖", "{u}"),
    "theta_norm_final": ("final ‖θ{i}‖", "{u}"),
    "zeta_final": ("final ζ", "–"),
    "nussbaum_max_abs": ("max |N(ζ)|", "–"),
    "k0_final": ("final k0,{i}", "{u}"),
    "saturated_fraction": ("saturated fraction of u{i}", "–"),
    "t_end": ("t_end", "s"),
    "wall_time_s": ("wall time", "s"),
    "n_steps": ("steps", "–"),
}
"""Metric name → (what it is, unit); ``{i}`` is the output, ``{y}``/``{u}`` the plant's units."""

TOLERANCE_METRICS = ("rms_error_tail",)
"""Metrics that ``metrics.tracking_tolerance`` bounds (a run tracks when each output's is at most it)."""


def split_column(column: str) -> tuple[str, str]:
    """``"rms_error_tail.1"`` → (``"rms_error_tail"``, ``"1"``); ``"zeta_final"`` → (``"zeta_final"``, ``""``)."""
    name, _, idx = column.rpartition(".")
    return (name, idx) if name and idx.isdigit() else (column, "")


def metric_unit(column: str, units: tuple[str, str]) -> str:
    """The unit of a metric column, given the plant's (output unit, input unit); "" when undeclared."""
    name, _ = split_column(column)
    if name not in METRICS:
        return ""
    return METRICS[name][1].format(y=units[0], u=units[1])


def metric_label(column: str, units: tuple[str, str]) -> str:
    """``"tail RMS e1 (rad)"`` for ``rms_error_tail.1`` on the arm; the column itself when undeclared."""
    name, idx = split_column(column)
    if name not in METRICS:
        return column
    what = METRICS[name][0].format(i=idx)
    unit = metric_unit(column, units)
    return f"{what} ({unit})" if unit else what


def plant_units(plant_types: Sequence[str]) -> tuple[str, str]:
    """(output unit, input unit) of the plants of a comparison; several plants: their units joined by " or "."""
    from fuzzy_mujoco.viz.plot_text import plant_units as one

    outs, ins = [], []
    for p in dict.fromkeys(plant_types or ["arm"]):
        o, i = one(p, 1)
        outs.append(o[0])
        ins.append(i[0])
    return " or ".join(dict.fromkeys(outs)), " or ".join(dict.fromkeys(ins))


def key_unit(path: str, plant_type: str = "arm", ctrl_type: str = "direct") -> str:
    """The schema's unit of a config key (``plant.x0[0]`` reads ``plant.x0``); "" when it has none."""
    from fuzzy_mujoco.config import schema
    from fuzzy_mujoco.controllers import get_controller_class
    from fuzzy_mujoco.errors import FuzzyMujocoError
    from fuzzy_mujoco.plants.plant import get_plant_class

    path = path.split("[", 1)[0]
    with contextlib.suppress(FuzzyMujocoError, LookupError, AttributeError, TypeError):
        keys = schema.config_keys(get_plant_class(plant_type), get_controller_class(ctrl_type))
        for k in keys:
            if k.path == path:
                return str(k.unit or "")
    return ""


def key_label(path: str, plant_type: str = "arm", ctrl_type: str = "direct") -> str:
    """``"sim.timestep (s)"``; the key alone when the schema gives it no unit."""
    unit = key_unit(path, plant_type, ctrl_type)
    return f"{path} ({unit})" if unit else path


def format_value(v: Any) -> str:
    """A config value in a label: 4 significant digits, a list of equal entries once."""
    from fuzzy_mujoco.viz.plot_text import format_value as fmt

    return fmt(v)


def _differ(configs: Sequence[Mapping[str, Any]], keys: Sequence[str]) -> list[str]:
    return [k for k in keys if len({json.dumps(c.get(k), sort_keys=True, default=str) for c in configs}) > 1]


MAX_KEYS = 3
"""Differing keys spelt out per run label beside ``controller.type`` (the rest are counted)."""


def run_labels(configs: Sequence[Mapping[str, Any]], names: Sequence[str]) -> list[str]:
    """A legend entry per run: its ``controller.type``, then the keys that tell it from the others.

    Keys below ``controller.`` are compared only between runs of the same controller type (a key one
    controller has and another lacks says nothing the type does not); other keys between all runs. At
    most :data:`MAX_KEYS` are spelt out, then "+N keys"; if two labels are still equal, the folder
    ``names`` tell them apart. ``sim.seed`` counts only when nothing else differs.
    """
    keys = sorted({k for c in configs for k in c if k != "controller.type"})
    common = _differ(configs, [k for k in keys if not k.startswith("controller.")])
    types = [str(c.get("controller.type", "?")) for c in configs]
    per_type: dict[str, list[str]] = {}
    for t in dict.fromkeys(types):
        group = [c for c, ct in zip(configs, types) if ct == t]
        per_type[t] = _differ(group, [k for k in keys if k.startswith("controller.")]) if len(group) > 1 else []
    out = []
    for c, t in zip(configs, types):
        differ = common + per_type[t]
        differ = [k for k in differ if not k.startswith("sim.seed")] or differ
        parts = [f"{k}={format_value(c.get(k))}" for k in differ[:MAX_KEYS]]
        if len(differ) > MAX_KEYS:
            parts.append(f"+{len(differ) - MAX_KEYS} keys")
        out.append(", ".join([t, *parts]))
    if len(set(out)) < len(out):
        out = [f"{label} ({name})" for label, name in zip(out, names)]
    return out
