"""The words on a figure: units per plant, the title (experiment, status, overrides), reading the run folder.

Pure functions, so that tests can check each piece without drawing. The title states what a reader
needs to compare a figure with the paper's: which experiment, how the run ended, and which config keys
differ from the packaged config it most resembles (``configs/paper/*.yaml``) or from the built-in
defaults. A run folder holds only the resolved ``config.yaml``, not the file it came from, so the
nearest packaged config is the best reference the folder allows.
"""

from __future__ import annotations

import contextlib
import json
import math
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Callable

import yaml

DEFAULT_UNITS = ("a.u.", "a.u.")
"""Units of a plant that cannot be loaded here (a plug-in not installed): arbitrary units. Every plant
declares its own (``OUTPUT_UNITS`` / ``INPUT_UNITS`` of :class:`fuzzy_mujoco.plants.plant.Plant`)."""

CONTROLLERS = {"direct": "controller 1", "indirect": "controller 2", "nussbaum": "controller 3"}
PAPER_CONFIGS = tuple(f"paper/ex{e}_controller{c}.yaml" for e in (1, 2) for c in (1, 2, 3))
"""The packaged configs a run is compared with, for the title's list of overrides."""
IGNORED_PREFIXES = ("output.",)
"""Keys left out of the overrides: where the run streamed and how it printed progress do not change it."""
MAX_OVERRIDES = 6
"""At most this many overrides are spelt out in the title; the rest are counted."""
MAX_TEXT_BYTES = 1 << 20
"""config.yaml and metrics.json larger than this (1 MiB) are not read (a run writes a few kB)."""


def _per_output(value: Any, p: int, fallback: str) -> list[str]:
    if isinstance(value, str):
        return [value] * p
    if isinstance(value, (list, tuple)) and len(value) == p and all(isinstance(v, str) for v in value):
        return list(value)
    return [fallback] * p


def plant_units(plant_type: str, p: int) -> tuple[list[str], list[str]]:
    """(output units, input units), one string per output, for a ``plant.type``.

    The plant class's ``OUTPUT_UNITS`` / ``INPUT_UNITS`` (a string, or one per output); :data:`DEFAULT_UNITS`
    for a plant that cannot be loaded here.
    """
    from fuzzy_mujoco.plants.plant import known_plant

    cls: Any = known_plant(plant_type)
    return (
        _per_output(getattr(cls, "OUTPUT_UNITS", None), p, DEFAULT_UNITS[0]),
        _per_output(getattr(cls, "INPUT_UNITS", None), p, DEFAULT_UNITS[1]),
    )


def experiment_title(plant_type: Any) -> str:
    """The plant's ``EXPERIMENT`` (``Example 1 (two-link arm)``), else its type as written."""
    from fuzzy_mujoco.plants.plant import known_plant

    cls = known_plant(plant_type)
    return (getattr(cls, "EXPERIMENT", "") if cls is not None else "") or str(plant_type)


def output_label(plant_type: Any, i: int) -> str:
    """What a figure calls output i (0-based): the plant's ``label(i)`` (``link 1``), else ``output i+1``."""
    from fuzzy_mujoco.plants.plant import known_plant

    cls = known_plant(plant_type)
    return cls.label(i) if cls is not None else f"output {i + 1}"


def rate_unit(unit: str) -> str:
    """Unit of a time derivative: ``rad`` → ``rad/s``; a dimensionless unit → ``1/s``."""
    if unit.strip() in ("", "-", "–", "1"):
        return "1/s"
    return f"{unit}/s"


def read_small_text(path: Path) -> str | None:
    """The text of ``path`` if it is a regular file of at most :data:`MAX_TEXT_BYTES`, else None."""
    try:
        if not path.is_file() or path.stat().st_size > MAX_TEXT_BYTES:
            return None
        return path.read_text(encoding="utf-8", errors="replace")
    except OSError:
        return None


def read_config(run_dir: Path) -> dict[str, Any] | None:
    """The run's resolved ``config.yaml`` as a dict, or None when missing or unreadable."""
    text = read_small_text(run_dir / "config.yaml")
    if text is None:
        return None
    try:
        cfg = yaml.safe_load(text)
    except yaml.YAMLError:
        return None
    return cfg if isinstance(cfg, dict) else None


def read_metrics(run_dir: Path) -> dict[str, Any] | None:
    """The run's ``metrics.json`` as a dict, or None when missing or unreadable."""
    text = read_small_text(run_dir / "metrics.json")
    if text is None:
        return None
    try:
        m = json.loads(text)
    except ValueError:
        return None
    return m if isinstance(m, dict) else None


def config_value(cfg: Mapping[str, Any] | None, key: str, kind: type) -> Any:
    """``cfg[a][b]`` for ``key = "a.b"`` if present and of type ``kind`` (lists: of numbers), else None."""
    node: Any = cfg
    for part in key.split("."):
        if not isinstance(node, Mapping):
            return None
        node = node.get(part)
    if kind is list:
        return _numbers(node)
    return node if isinstance(node, kind) else None


def flatten(tree: Mapping[str, Any], prefix: str = "") -> dict[str, Any]:
    """Dotted key → leaf value (lists are leaves)."""
    flat: dict[str, Any] = {}
    for k, v in tree.items():
        key = f"{prefix}{k}"
        if isinstance(v, Mapping):
            flat.update(flatten(v, key + "."))
        else:
            flat[key] = v
    return flat


def _same(a: Any, b: Any) -> bool:
    if isinstance(a, bool) or isinstance(b, bool):
        return a is b
    if isinstance(a, (int, float)) and isinstance(b, (int, float)):
        return float(a) == float(b) or (math.isnan(float(a)) and math.isnan(float(b)))
    if isinstance(a, list) and isinstance(b, list):
        return len(a) == len(b) and all(_same(x, y) for x, y in zip(a, b))
    return a == b


def config_diff(run: Mapping[str, Any], ref: Mapping[str, Any]) -> list[tuple[str, Any]]:
    """(key, run's value) for every leaf of ``run`` that differs from ``ref`` or is absent from it.

    Keys under :data:`IGNORED_PREFIXES` are skipped; keys only ``ref`` has are listed with None.
    """
    a, b = flatten(run), flatten(ref)
    keys = [k for k in a if k not in b or not _same(a[k], b[k])] + [k for k in b if k not in a]
    return [(k, a.get(k)) for k in keys if not k.startswith(IGNORED_PREFIXES)]


def _reference_configs(plant: Any, ctrl: Any) -> list[tuple[str, dict[str, Any]]]:
    """(name, resolved config as plain data) of the packaged paper configs and the built-in defaults."""
    from fuzzy_mujoco.config.loader import dump_config, load_config, resolve_config
    from fuzzy_mujoco.errors import FuzzyMujocoError
    from fuzzy_mujoco.io.resources import config_path

    refs: list[tuple[str, dict[str, Any]]] = []
    loaders: list[tuple[str, Callable[..., dict[str, Any]]]] = [
        (f"configs/{name}", lambda name=name: load_config(config_path(name))) for name in PAPER_CONFIGS
    ]
    loaders.append(
        ("the built-in defaults", lambda: resolve_config({"plant": {"type": plant}, "controller": {"type": ctrl}}))
    )
    for label, load in loaders:
        # a packaged config that no longer loads, or a plug-in type not installed here, is no reference
        with contextlib.suppress(FuzzyMujocoError):
            refs.append((label, yaml.safe_load(dump_config(load()))))
    return refs


def config_overrides(cfg: Mapping[str, Any]) -> tuple[str, list[tuple[str, Any]]]:
    """(reference name, overrides): the packaged config (or the defaults) nearest to ``cfg``, and the diff.

    Nearest = fewest differing keys; ties go to the first in :data:`PAPER_CONFIGS` order.
    """
    plant = (cfg.get("plant") or {}).get("type") if isinstance(cfg.get("plant"), dict) else None
    ctrl = (cfg.get("controller") or {}).get("type") if isinstance(cfg.get("controller"), dict) else None
    best: tuple[str, list[tuple[str, Any]]] | None = None
    for name, ref in _reference_configs(plant, ctrl):
        diff = config_diff(cfg, ref)
        if best is None or len(diff) < len(best[1]):
            best = (name, diff)
    return best if best is not None else ("nothing", [])


def format_value(v: Any) -> str:
    """Short text of a config value: numbers with 4 significant digits, equal list entries once."""
    if isinstance(v, list) and v and all(_same(x, v[0]) for x in v):
        return format_value(v[0])
    if isinstance(v, list):
        return "[" + ", ".join(format_value(x) for x in v) + "]"
    if isinstance(v, bool) or v is None:
        return {True: "true", False: "false", None: "null"}[v]
    if isinstance(v, (int, float)):
        return f"{v:.4g}"
    return str(v)


def overrides_text(ref: str, diff: Sequence[tuple[str, Any]], limit: int = MAX_OVERRIDES) -> str:
    """``"overrides of configs/paper/ex1_controller3.yaml: none"`` or ``"...: sim.timestep=0.001, ..."``."""
    if not diff:
        return f"overrides of {ref}: none"
    shown = ", ".join(f"{k}={format_value(v)}" for k, v in diff[:limit])
    more = f" and {len(diff) - limit} more" if len(diff) > limit else ""
    return f"overrides of {ref}: {shown}{more}"


def _numbers(v: Any) -> list[float] | None:
    if isinstance(v, list) and v and all(isinstance(x, (int, float)) and not isinstance(x, bool) for x in v):
        return [float(x) for x in v]
    return None


def _figures(metrics: Mapping[str, Any], out_unit: str, in_unit: str) -> str:
    """``"tail RMS e = 0.00073, 0.0004 rad; peak |u| = 38.2, 28.9 N·m"`` from what metrics.json holds."""
    parts = []
    rms, peak = _numbers(metrics.get("rms_error_tail")), _numbers(metrics.get("max_abs_torque"))
    if rms:
        parts.append("tail RMS e = " + ", ".join(f"{v:.2g}" for v in rms) + f" {out_unit}")
    if peak:
        parts.append("peak |u| = " + ", ".join(f"{v:.3g}" for v in peak) + f" {in_unit}")
    return "; ".join(parts)


def status_text(
    metrics: Mapping[str, Any] | None, t_last: float | None, n_rows: int, units: tuple[str, str] = DEFAULT_UNITS
) -> str:
    """How the run ended, e.g. ``completed, tail RMS e = ... rad; ...`` or ``diverged: u exceeded ...``.

    Parameters
    ----------
    metrics
        The run's metrics.json (None when missing).
    t_last, n_rows
        Time (s) of the last sample and the number of samples in timeseries.npz.
    units
        (output unit, input unit) for the tail error and the peak input.
    """
    if n_rows == 0:
        rows = "no samples recorded"
    else:
        rows = f"{n_rows} sample{'s' if n_rows != 1 else ''} to t = {t_last:.4g} s" if n_rows < 100 else ""
    if metrics is None:
        return ", ".join(x for x in ("status unknown (no readable metrics.json)", rows) if x)
    status = str(metrics.get("status", "status unknown"))
    tracking = metrics.get("tracking")
    not_tracking = tracking is False or (isinstance(tracking, str) and tracking.startswith("not"))
    if not_tracking and status == "completed":  # a diverged or interrupted run says so already
        status += ", not tracking"
    message = " ".join(str(metrics.get("message") or "").split())[:100]
    t_end = metrics.get("t_end")
    if status.startswith(("diverged", "interrupted")):
        if message:
            status += f": {message}"
        elif isinstance(t_end, (int, float)):
            status += f" at t = {t_end:.4g} s"
    elif message:
        status += f" ({message})"
    figures = _figures(metrics, *units) if n_rows and status.startswith("completed") else ""
    return ", ".join(x for x in (status, rows, figures) if x)


def experiment_name(cfg: Mapping[str, Any] | None) -> str:
    """``"Example 1 (two-link arm), controller 3"``, or the plant and controller types as written."""
    if not cfg:
        return "run without a readable config.yaml"
    plant = (cfg.get("plant") or {}).get("type", "?") if isinstance(cfg.get("plant"), dict) else "?"
    ctrl = (cfg.get("controller") or {}).get("type", "?") if isinstance(cfg.get("controller"), dict) else "?"
    return f"{experiment_title(plant)}, {CONTROLLERS.get(ctrl, str(ctrl))}"


def figure_title(
    cfg: Mapping[str, Any] | None, metrics: Mapping[str, Any] | None, t_last: float | None, n_rows: int
) -> str:
    """Two lines: experiment and status; the overrides against the nearest packaged config."""
    out_u, in_u = plant_units(config_value(cfg, "plant.type", str) or "", 1)
    head = f"{experiment_name(cfg)}: {status_text(metrics, t_last, n_rows, (out_u[0], in_u[0]))}"
    if not cfg:
        return head
    return head + "\n" + overrides_text(*config_overrides(cfg))
