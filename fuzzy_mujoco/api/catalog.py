"""What the package ships and knows: packaged experiments, controllers, plants, and config lookup by name."""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import yaml

from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError, PluginError, one_line, short_repr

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


def list_configs() -> list[ConfigInfo]:
    """The packaged experiments under ``fuzzy_mujoco/configs/``, sorted by name.

    Returns
    -------
    list of ConfigInfo
        Each with its name (``paper/ex1_controller1``, ...), figure, plant, controller and timestep.
    """
    # configs/studies/ holds sweep specs (fuzzy-mujoco sweep), not experiments
    return [
        _describe(p)
        for p in sorted(CONFIGS_DIR.rglob("*.yaml"))
        if p.relative_to(CONFIGS_DIR).parts[0] != "studies" and p.stat().st_size <= MAX_CATALOG_BYTES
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


# ---- plugins: where a controller or plant class came from, loading it, and blaming it for its faults ----

GROUPS = {"controller": "fuzzy_mujoco.controllers", "plant": "fuzzy_mujoco.plants"}
"""The entry-point group of each kind of plugin."""


@dataclass(frozen=True)
class PluginOrigin:
    """Where a plugin class came from, as its errors name it.

    Attributes
    ----------
    name
        ``controller.type`` / ``plant.type``.
    kind
        ``controller`` or ``plant``.
    entry_point
        ``module:Class`` (None for a class registered in code).
    package
        The distribution declaring the entry point (``fuzzy-mujoco`` for a built-in), None if unknown.
    """

    name: str
    kind: str
    entry_point: str | None = None
    package: str | None = None

    def error(self, message: str, stage: str | None = None, expected: str | None = None) -> PluginError:
        """A :class:`PluginError` naming this plugin."""
        return PluginError(
            message,
            plugin=self.name,
            kind=self.kind,
            entry_point=self.entry_point,
            package=self.package,
            stage=stage,
            expected=expected,
        )


_ORIGINS: dict[tuple[str, str], PluginOrigin] = {}


def note_origin(kind: str, cls: Any) -> None:
    """Remember where a class registered in code came from (a third party's: its module, no package)."""
    if not is_builtin(cls) and (kind, cls.name) not in _ORIGINS:
        _ORIGINS[(kind, cls.name)] = PluginOrigin(cls.name, kind, f"{cls.__module__}:{cls.__qualname__}", None)


def origin_of(kind: str, cls_or_name: Any) -> PluginOrigin:
    """The :class:`PluginOrigin` of a registered class or name (built-ins: package ``fuzzy-mujoco``)."""
    name = cls_or_name if isinstance(cls_or_name, str) else str(getattr(cls_or_name, "name", "") or cls_or_name)
    found = _ORIGINS.get((kind, name))
    if found is not None:
        return found
    module = "" if isinstance(cls_or_name, str) else str(getattr(cls_or_name, "__module__", ""))
    is_ours = module == "fuzzy_mujoco" or module.startswith("fuzzy_mujoco.")
    where = f"{module}:{getattr(cls_or_name, '__qualname__', '')}" if module else None
    return PluginOrigin(name, kind, None if is_ours else where, "fuzzy-mujoco" if is_ours else None)


def is_builtin(cls: Any) -> bool:
    """Whether ``cls`` is one of this package's own classes (not a third party's)."""
    module = str(getattr(cls, "__module__", ""))
    return module == "fuzzy_mujoco" or module.startswith("fuzzy_mujoco.")


def _error_text(exc: BaseException) -> str:
    return f"{type(exc).__name__}: {one_line(str(exc)).strip() or 'no message'}"


def load_entry_point(ep: Any, kind: str, base: type, check: Any = None) -> type:
    """The class an entry point names, or a one-line :class:`PluginError` naming it and its package.

    Parameters
    ----------
    ep
        An ``importlib.metadata.EntryPoint`` of the group :data:`GROUPS` ``[kind]``.
    kind
        ``controller`` or ``plant``.
    base
        The class it must subclass.
    check
        Called with (class, origin); returns a list of problems (e.g. undeclared constraint keys).
    """
    dist = getattr(ep, "dist", None)
    package = getattr(dist, "name", None) or (dist.metadata["Name"] if dist is not None else None)
    origin = PluginOrigin(ep.name, kind, ep.value, package)
    expected = f"{ep.value} to name a {base.__module__}.{base.__qualname__} subclass"
    try:
        obj = ep.load()
    except Exception as exc:  # noqa: BLE001 - any fault of a plugin's import is the plugin's
        raise origin.error(f"does not load: {_error_text(exc)}", "import", expected) from None
    if not (isinstance(obj, type) and issubclass(obj, base)):
        raise origin.error(f"names {short_repr(obj)}", "register", expected)
    if getattr(obj, "name", None) != ep.name:
        obj.name = ep.name  # type: ignore[attr-defined]  # the entry point's name is the one configs use
    problems = list(check(obj)) if check is not None else []
    if problems:
        raise origin.error("; ".join(problems), "register")
    _ORIGINS[(kind, ep.name)] = origin
    return obj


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


def _loaded_entry_points() -> list[PluginOrigin]:
    """Origins of the installed entry points whose module is imported (a plant registry that loads its
    plugins itself, without :func:`load_entry_point`, still gets its faults named)."""
    import sys
    from importlib.metadata import entry_points

    out = []
    for kind, group in GROUPS.items():
        for ep in entry_points(group=group):
            if ep.value.split(":")[0] in sys.modules:
                dist = getattr(ep, "dist", None)
                out.append(PluginOrigin(ep.name, kind, ep.value, getattr(dist, "name", None)))
    return out


def blame(
    exc: BaseException, default_stage: str | None = None, candidates: list[PluginOrigin] | None = None
) -> PluginError | None:
    """A :class:`PluginError` for ``exc`` when its innermost frames are in a plugin's module, else None.

    The frames of the traceback are matched against the source files of the plugins loaded in this
    process (entry points, and classes registered from outside this package), innermost first; the
    stage is the plugin function that raised. ``candidates`` (e.g. the run's own plugins) are tried first.
    """
    import sys
    import traceback

    roots: list[tuple[str, PluginOrigin]] = []
    for org in list(candidates or []) + list(_ORIGINS.values()) + _loaded_entry_points():
        top = sys.modules.get((org.entry_point or "").split(":")[0].split(".")[0])
        path = getattr(top, "__file__", None)
        if path:  # a package: every file under its folder; a module: its file
            p = Path(path).resolve()
            roots.append((str(p.parent) + "/" if p.name == "__init__.py" else str(p), org))
    for frame in reversed(traceback.extract_tb(exc.__traceback__)):
        f = str(Path(frame.filename).resolve())
        hit = next((o for root, o in roots if f == root or (root.endswith("/") and f.startswith(root))), None)
        if hit is not None:
            where = f"{frame.name} (line {frame.lineno})"
            return hit.error(f"raised {_error_text(exc)}", where if default_stage is None else default_stage)
    return None
