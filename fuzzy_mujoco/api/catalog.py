"""What the package ships and knows: packaged experiments, controllers, plants, and config lookup by name."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError, PluginError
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


def controllers() -> list[str]:
    """Names accepted by ``controller.type``: the built-ins and installed plugins."""
    from fuzzy_mujoco.controllers import available_controllers

    return list(available_controllers())


def plants() -> list[str]:
    """Names accepted by ``plant.type``."""
    from fuzzy_mujoco.plants import plant as registry

    lister: Any = getattr(registry, "available_plants", None)
    if callable(lister):
        return list(lister())
    return sorted(getattr(registry, "_PLANTS", {}))


# ---- plugins: their origins, loading and blame live in fuzzy_mujoco.plugin_origin (re-exported here) ----


@dataclass(frozen=True)
class PluginStatus:
    """One line of ``fuzzy-mujoco controllers``: a name and, for an entry point that does not load, why."""

    name: str
    origin: PluginOrigin
    problem: str = ""

    def line(self) -> str:
        """``name`` or ``name  (does not load: ...)``, with the package for a plugin."""
        pkg = f"  [{self.origin.package}]" if self.origin.package and self.origin.package != "fuzzy-mujoco" else ""
        return f"{self.name}{pkg}" + (f"  (does not load: {self.problem})" if self.problem else "")


def plugin_status(kind: str = "controller") -> list[PluginStatus]:
    """Every name ``controller.type`` (or ``plant.type``) may take, each loaded to show those that do not."""
    names = controllers() if kind == "controller" else plants()
    out = []
    for name in names:
        try:
            if kind == "controller":
                from fuzzy_mujoco.controllers import get_controller_class

                cls: Any = get_controller_class(name)
            else:
                from fuzzy_mujoco.plants.plant import get_plant_class

                cls = get_plant_class(name)
            out.append(PluginStatus(name, origin_of(kind, cls)))
        except PluginError as exc:
            org = PluginOrigin(name, kind, exc.entry_point, exc.package)
            out.append(PluginStatus(name, org, f"{exc.stage}: {exc.message.removeprefix('does not load: ')}"))
        except FuzzyMujocoError as exc:
            out.append(PluginStatus(name, PluginOrigin(name, kind), str(exc)))
        except Exception as exc:  # noqa: BLE001 - a plant registry that does not wrap its plugins' faults yet
            out.append(PluginStatus(name, PluginOrigin(name, kind), _error_text(exc)))
    return out
