"""What the package ships and knows: packaged experiments, controllers, plants, and config lookup by name.

``fm.list_controllers()`` and ``fm.list_plants()`` return :class:`~fuzzy_mujoco.registry.PluginRecord` s, read
from the one registry of each kind (:mod:`fuzzy_mujoco.registry`).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

import yaml

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.plugin_origin import (  # noqa: F401  (re-exported: the API's names for them)
    GROUPS,
    PluginOrigin,
    _error_text,
    blame,
    is_builtin,
    load_entry_point,
    note_origin,
    origin_of,
)
from fuzzy_mujoco.registry import PluginRecord

CONFIGS_DIR = Path(__file__).resolve().parent.parent / "configs"
MAX_CATALOG_BYTES = 1_000_000  # a packaged experiment is a few kB


@dataclass(frozen=True)
class ConfigInfo:
    """One packaged experiment, as ``fuzzy-mujoco configs`` lists it.

    Attributes
    ----------
    name
        ``paper/ex1_controller3`` (what :func:`fuzzy_mujoco.run` and ``fuzzy-mujoco run`` accept).
    path
        The YAML file.
    figure
        The paper's section and figure, from the file's first comment (e.g. ``Section 5.1(c), Fig. 4``).
    plant, controller
        ``plant.type`` and ``controller.type``.
    timestep
        ``sim.timestep`` (s), None if the file leaves the default.
    """

    name: str
    path: Path
    figure: str
    plant: str
    controller: str
    timestep: float | None

    def line(self) -> str:
        """``name  figure  plant  controller  dt`` in fixed columns."""
        dt = f"dt = {self.timestep:g} s" if self.timestep is not None else "dt = default"
        return f"{self.name:<22} {self.figure:<34} plant {self.plant:<9} controller {self.controller:<9} {dt}"


_PARTS = (re.compile(r"Example \d+"), re.compile(r"Section [\d.]+(?:\([a-z]\))?"), re.compile(r"Figs?\. [\d-]+"))


def _figure(first_line: str) -> str:
    """``Example 1, Section 5.1(c), Fig. 4`` from the file's first comment line."""
    found = [m.group(0) for m in (p.search(first_line) for p in _PARTS) if m]
    return ", ".join(found) if found else first_line.lstrip("# ")[:40]


def _describe(path: Path) -> ConfigInfo:
    text = path.read_text(encoding="utf-8")
    data = yaml.safe_load(text) or {}
    first = next((ln for ln in text.splitlines() if ln.startswith("#")), "")
    plant = data.get("plant", {}) or {}
    ctrl = data.get("controller", {}) or {}
    sim = data.get("sim", {}) or {}
    dt = sim.get("timestep")
    return ConfigInfo(
        name=path.relative_to(CONFIGS_DIR).with_suffix("").as_posix(),
        path=path,
        figure=_figure(first),
        plant=str(plant.get("type", "arm")),
        controller=str(ctrl.get("type", "direct")),
        timestep=float(dt) if isinstance(dt, (int, float)) and not isinstance(dt, bool) else None,
    )


NOT_EXPERIMENTS = ("studies", "benchmark")
"""Folders of ``configs/`` that hold other documents than run configs."""


def list_configs() -> list[ConfigInfo]:
    """The packaged experiments under ``fuzzy_mujoco/configs/``, sorted by name.

    Returns
    -------
    list of ConfigInfo
        Each with its name (``paper/ex1_controller1``, ...), figure, plant, controller and timestep.
    """
    # configs/studies/ holds sweep specs (fuzzy-mujoco sweep) and configs/benchmark/ the benchmark's
    # condition library (fuzzy-mujoco benchmark), not experiments
    return [
        _describe(p)
        for p in sorted(CONFIGS_DIR.rglob("*.yaml"))
        if p.relative_to(CONFIGS_DIR).parts[0] not in NOT_EXPERIMENTS and p.stat().st_size <= MAX_CATALOG_BYTES
    ]


def config_source(name: str | Path) -> Path:
    """The YAML file a ``run``/``validate`` argument names.

    A path that exists wins; otherwise a packaged name, with or without ``.yaml``
    (``paper/ex1_controller3``). A name that is neither is a ConfigError listing the packaged names.
    """
    path = Path(name)
    if path.exists():
        return path
    text = str(name)
    if ".." not in Path(text).parts and not Path(text).is_absolute():
        candidate = CONFIGS_DIR / (text if text.endswith((".yaml", ".yml")) else f"{text}.yaml")
        if candidate.is_file():
            return candidate
    names = ", ".join(c.name for c in list_configs())
    raise ConfigError(
        f"file not found, and not a packaged experiment (fuzzy-mujoco configs lists them: {names})", source=text
    )


def list_controllers() -> list[PluginRecord]:
    """Every ``controller.type``: built-ins, classes registered in code and installed entry points.

    Returns
    -------
    list of PluginRecord
        In name order; each with its origin and package, the config keys it declares, the first line of
        its docstring, and whether it loads (``problem`` says why not: a plugin's fault is listed, not raised).
    """
    from fuzzy_mujoco.controllers.controller import CONTROLLERS

    return CONTROLLERS.records()


def list_plants() -> list[PluginRecord]:
    """Every ``plant.type``, as :func:`list_controllers` lists the controllers."""
    from fuzzy_mujoco.plants.plant import PLANTS

    return PLANTS.records()


def plugin_status(kind: str = "controller") -> list[PluginRecord]:
    """:func:`list_controllers` (``kind="controller"``) or :func:`list_plants`: one line each with
    :meth:`PluginRecord.line` (``fuzzy-mujoco controllers``)."""
    return list_controllers() if kind == "controller" else list_plants()
