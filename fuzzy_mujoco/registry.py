"""One registry for every kind of plugin (controllers, plants): classes registered in code, entry points
loaded on demand, and the typed records :func:`fuzzy_mujoco.list_controllers` / :func:`fuzzy_mujoco.list_plants`
return.

A kind's module makes one :class:`Registry` and hands it what differs between kinds: the module whose import
registers the built-ins, the check a class must pass when it registers, how an entry point is loaded (and
its faults worded), and the config keys a class declares. Everything else (the name table, the entry-point
group, the look-up and its one-line errors, the listing) is here, once. At the bottom of the package: it
imports only :mod:`fuzzy_mujoco.errors`, :mod:`fuzzy_mujoco.keys` and :mod:`fuzzy_mujoco.plugin_origin`.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from importlib.metadata import EntryPoint, entry_points
from typing import Any, Generic, TypeVar

from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError, PluginError
from fuzzy_mujoco.keys import _flatten
from fuzzy_mujoco.plugin_origin import GROUPS, _error_text, is_builtin, note_origin, origin_of

T = TypeVar("T")

ORIGINS = ("built-in", "entry point", "code")
"""Where a registered class comes from: this package, a third party's entry point, or a ``register_*`` call
of someone else's code."""


@dataclass(frozen=True)
class PluginRecord:
    """One controller or plant as :func:`fuzzy_mujoco.list_controllers` / :func:`fuzzy_mujoco.list_plants`
    list it.

    Attributes
    ----------
    name
        The ``controller.type`` / ``plant.type`` it answers to.
    kind
        ``controller`` or ``plant``.
    origin
        One of :data:`ORIGINS`.
    package
        The distribution that ships it (``fuzzy-mujoco`` for a built-in), None if unknown.
    entry_point
        ``module:Class`` of an entry point, None for a built-in.
    keys
        The config keys the class declares (dotted, e.g. ``controller.kp``); empty if it does not load.
    doc
        The first line of the class's docstring ('' without one, or if it does not load).
    loads
        Whether the class loads and passes the registry's checks.
    problem
        Why it does not load ('' when it does): the stage and the one-line reason.
    """

    name: str
    kind: str
    origin: str
    package: str | None
    entry_point: str | None
    keys: tuple[str, ...]
    doc: str
    loads: bool
    problem: str = ""

    def line(self) -> str:
        """``name`` or ``name  (does not load: ...)``, with the package for a third party's plugin (the lines of
        ``fuzzy-mujoco controllers``)."""
        pkg = f"  [{self.package}]" if self.package and self.package != "fuzzy-mujoco" else ""
        return f"{self.name}{pkg}" + (f"  (does not load: {self.problem})" if self.problem else "")


def key_paths(defaults: Mapping[str, Any], prefix: str) -> list[str]:
    """The dotted keys of a class's nested ``DEFAULTS`` below ``prefix`` (``controller`` → ``controller.kp``)."""
    return [f"{prefix}.{path}" for path, _ in _flatten(defaults)] if isinstance(defaults, Mapping) else []


def doc_summary(cls: Any) -> str:
    """The first non-empty line of a class's own docstring ('' without one)."""
    doc = cls.__dict__.get("__doc__") if isinstance(cls, type) else None
    lines = [ln.strip() for ln in (doc or "").strip().splitlines()]
    return lines[0] if lines else ""


class Registry(Generic[T]):
    """The classes of one kind of plugin, by name.

    Parameters
    ----------
    kind
        ``controller`` or ``plant`` (a key of :data:`~fuzzy_mujoco.plugin_origin.GROUPS`: its entry-point group).
    builtins
        The module whose import registers the built-ins (imported on the first look-up, by name, so this
        module does not import the layers above it).
    check
        Raises (a :class:`PluginError` or the kind's own error) when a class registered in code is unsound.
    load
        The class an entry point names, checked; raises the kind's one-line error naming the plugin.
    keys
        The dotted config keys a class declares.
    """

    def __init__(
        self,
        kind: str,
        builtins: str,
        *,
        check: Callable[[type[T]], None],
        load: Callable[[EntryPoint], type[T]],
        keys: Callable[[type[T]], Iterable[str]],
    ) -> None:
        self.kind, self.group, self.builtins = kind, GROUPS[kind], builtins
        self._check, self._load, self._keys = check, load, keys
        self.classes: dict[str, type[T]] = {}
        """Name → class: the built-ins, those registered in code and the entry points loaded so far."""

    def register(self, cls: type[T]) -> type[T]:
        """Make ``cls`` available under its ``name`` (checked first; the class decorator of a kind)."""
        self._check(cls)
        note_origin(self.kind, cls)
        self.classes[cls.name] = cls  # type: ignore[attr-defined]  # check() made sure it has one
        return cls

    def entry_points(self) -> dict[str, EntryPoint]:
        """The installed entry points of this kind's group, by name (not loaded)."""
        return {ep.name: ep for ep in entry_points(group=self.group)}

    def _register_builtins(self) -> None:
        importlib.import_module(self.builtins)

    def names(self) -> list[str]:
        """Every name this kind's ``type`` key accepts: built-ins, classes registered in code, entry points."""
        self._register_builtins()
        return sorted(set(self.classes) | set(self.entry_points()))

    def get(self, name: Any) -> type[T]:
        """The class registered as ``name``, loading its entry point on first use.

        Raises
        ------
        ConfigError
            If ``name`` is not a string or no class has that name (the message lists those that exist).
        PluginError
            (or the kind's own error) if its entry point does not load or its class is unsound.
        """
        self._register_builtins()
        key = f"{self.kind}.type"
        if not isinstance(name, str):
            raise ConfigError(f"expected a {self.kind} name, got {name!r}", key=key)
        if name in self.classes:
            return self.classes[name]
        eps = self.entry_points()
        if name in eps:
            cls = self._load(eps[name])
            self.classes[name] = cls
            return cls
        raise ConfigError(f"unknown {self.kind} {name!r}; expected one of {', '.join(self.names())}", key=key)

    def record(self, name: str, eps: dict[str, EntryPoint] | None = None) -> PluginRecord:
        """The :class:`PluginRecord` of ``name``, loading it to see whether it loads (never raises for a
        plugin's fault: that is the record's ``problem``)."""
        eps = self.entry_points() if eps is None else eps
        ep = eps.get(name)
        ep_package = getattr(getattr(ep, "dist", None), "name", None) if ep is not None else None
        try:
            cls = self.get(name)
        except PluginError as exc:
            problem = f"{exc.stage}: {exc.message.removeprefix('does not load: ')}"
            return PluginRecord(name, self.kind, "entry point", exc.package, exc.entry_point, (), "", False, problem)
        except FuzzyMujocoError as exc:
            return self._failed(name, ep, ep_package, str(exc))
        except Exception as exc:  # noqa: BLE001 - someone else's code: listed with the reason, never raised
            return self._failed(name, ep, ep_package, _error_text(exc))
        org = origin_of(self.kind, cls)
        where = "built-in" if is_builtin(cls) else ("entry point" if ep is not None else "code")
        entry = org.entry_point or (ep.value if ep is not None else None)
        keys = tuple(self._keys(cls))
        return PluginRecord(name, self.kind, where, org.package or ep_package, entry, keys, doc_summary(cls), True)

    def _failed(self, name: str, ep: EntryPoint | None, package: str | None, problem: str) -> PluginRecord:
        entry = ep.value if ep is not None else None
        return PluginRecord(name, self.kind, "entry point" if ep else "code", package, entry, (), "", False, problem)

    def records(self) -> list[PluginRecord]:
        """One :class:`PluginRecord` per name of :meth:`names`, in name order."""
        eps = self.entry_points()
        return [self.record(name, eps) for name in self.names()]


__all__ = ["ORIGINS", "PluginRecord", "Registry", "doc_summary", "key_paths"]
