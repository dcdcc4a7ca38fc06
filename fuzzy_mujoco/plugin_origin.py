"""Where a plugin class came from, loading it from its entry point, and blaming it for its faults.

At the bottom of the package (it imports only :mod:`fuzzy_mujoco.errors`), so the registries, the chain's
assembly and the plugin checks can name a plugin without importing the API above them.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

from fuzzy_mujoco.errors import PluginError, one_line, short_repr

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
