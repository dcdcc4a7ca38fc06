"""Config keys, the markers of a plugin's ``DEFAULTS``, and a plugin's own section, typed and read-only.

:class:`Key` is one config key; :class:`Vec`, :class:`List` and :class:`MapOf` mark defaults;
:class:`Section` is the typed read-only view of a controller's or plant's validated section.

This module sits at the bottom of the package (it imports nothing of it), so a controller, a plant or a
third-party plugin declares its keys without importing the config machinery above it
(:mod:`fuzzy_mujoco.config.schema` gathers the keys; :mod:`fuzzy_mujoco.config.validator` checks them).
"""

from __future__ import annotations

import keyword
from collections.abc import Iterable, Iterator, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np


class Vec(float):
    """Marks a per-output default in ``DEFAULTS``: a scalar broadcast to a list of length p."""


class List:
    """Marks a typed list default in ``DEFAULTS``: ``List(float, 4)`` is four numbers (default zeros),
    ``List(float, 3, [1.0, 2.0, 3.0])`` gives the default, ``List(str)`` any number of strings.

    Parameters
    ----------
    item
        ``float``, ``int``, ``str`` or ``bool``: the type of every entry.
    n
        The required length; None: any length.
    default
        The default list (zeros / empty when omitted); None makes the key nullable with a null default.
    """

    ITEMS = (float, int, str, bool)

    def __init__(self, item: type = float, n: int | None = None, default: Any = ()):
        if item not in self.ITEMS:
            raise TypeError(f"List item must be one of float, int, str, bool, got {item!r}")
        if n is not None and (not isinstance(n, int) or isinstance(n, bool) or n < 0):
            raise TypeError(f"List length must be a non-negative integer or None, got {n!r}")
        self.item, self.n = item, n
        if default == ():
            default = [item()] * (n or 0)
        self.value = None if default is None else list(default)

    def __repr__(self) -> str:
        return f"List({self.item.__name__}, {self.n!r}, {self.value!r})"


class MapOf(dict):
    """Marks a mapping NAME → partial copy of the sibling section ``template`` (an empty dict otherwise).

    E.g. ``"universes": MapOf("universe")``: each ``universes.q1`` may set any key of ``universe``.
    """

    def __init__(self, template: str):
        super().__init__()
        self.template = template

    def __reduce__(self):  # deep copies and pickles keep the marker
        return (MapOf, (self.template,), None, None, iter(self.items()))


@dataclass(frozen=True)
class Key:
    """One config key.

    Attributes
    ----------
    path
        Dotted key, e.g. ``sim.timestep``.
    default
        The value a config that does not set the key gets (``None``: see ``doc``).
    doc
        One line: what the key means (and what ``null`` means when it is allowed).
    unit
        Physical unit of the value, empty when it has none.
    kind
        The type (see the module docstring); inferred from ``default`` when empty.
    rule
        ``"positive"``, ``"nonnegative"``, ``"int>=N"``, a tuple of allowed values, or None.
    nullable
        Whether ``null`` is accepted (it then means what ``doc`` says).
    aliases
        Deprecated value → the value it resolves to, with a deprecation notice.
    template
        For ``map_of``: the dotted key of the section each entry partially copies.
    items
        For ``list``: (entry type, required length or None), from :class:`List` or a list default.
    """

    path: str
    default: Any
    doc: str
    unit: str = ""
    kind: str = ""
    rule: Any = None
    nullable: bool = False
    aliases: Mapping[str, str] = field(default_factory=dict)
    template: str = ""
    items: tuple[type, int | None] | None = None  # kind "list": (entry type, length or None)

    def __post_init__(self):
        if not self.kind:
            object.__setattr__(self, "kind", infer_kind(self.default))


def infer_kind(default: Any) -> str:
    """The kind of a plugin default: its Python type, or the marker it carries."""
    if isinstance(default, Vec):
        return "vec"
    for typ, kind in ((bool, "bool"), (int, "integer"), (float, "number"), (str, "string"), (MapOf, "map_of")):
        if isinstance(default, typ):
            return kind
    return "mapping" if isinstance(default, dict) else "any"


# ---- a plugin's DEFAULTS / CONSTRAINTS, checked when it registers (config.plugin_keys turns them into Keys) ----

RULE_WORDS = ("positive", "nonnegative")
TRACKER_LAMBDA = "lambda"
"""The key of λ_i (eq. 5), which the chain's tracker reads for S (eq. 7) and v (eq. 27) of every run."""


def _flatten(tree: Mapping[str, Any], prefix: str = "") -> Iterable[tuple[str, Any]]:
    for k, v in tree.items():
        rel = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict) and v and not isinstance(v, MapOf):
            yield from _flatten(v, rel)
        else:
            yield rel, v


def _list_items(default: Any) -> tuple[type, int | None] | None:
    """(entry type, length) of a plugin's plain list default, None when its entries are not all of one type."""
    if not default:
        return (float, None)
    if all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in default):
        return (float, len(default))
    for typ in (str, bool):
        if all(isinstance(v, typ) for v in default):
            return (typ, len(default))
    return None


def rule_problem(rule: Any) -> str | None:
    """Why ``rule`` is not a constraint the validator knows, or None."""
    if isinstance(rule, tuple):
        return None if rule else "an empty tuple of allowed values"
    if isinstance(rule, str) and (rule in RULE_WORDS or (rule.startswith("int>=") and rule[5:].lstrip("-").isdigit())):
        return None
    return f"unknown constraint {rule!r}"


def _default_problem(rel: str, default: Any) -> str | None:
    if isinstance(default, (Vec, List, MapOf, bool, int, float, str, dict)) or default is None:
        return None
    if isinstance(default, list):
        return None if _list_items(default) else f"default of {rel!r} mixes types; use List(float, n) or List(str)"
    return (
        f"default of {rel!r} is a {type(default).__name__}; expected a number, Vec(x), List(float, n), "
        "a string, true/false, a list, None or a mapping"
    )


def plugin_key_problems(defaults: Any, constraints: Any, implicit: tuple[str, ...] = ()) -> list[str]:
    """What is wrong with a plugin's ``DEFAULTS`` / ``CONSTRAINTS`` (empty when they are sound).

    Checked when the plugin registers: every default of a known kind, every constraint a known rule on a
    declared key (``implicit``: keys the schema declares for it, e.g. ``lambda``), and a size rule
    (``positive``, ``nonnegative``, ``int>=N``) only on a numeric key.
    """
    if not isinstance(defaults, Mapping):
        return [f"DEFAULTS is a {type(defaults).__name__}; expected a dict of key: default"]
    if not isinstance(constraints, Mapping):
        return [f"CONSTRAINTS is a {type(constraints).__name__}; expected a dict of key: rule"]
    flat = dict(_flatten(defaults))
    problems = [p for rel, d in flat.items() if (p := _default_problem(rel, d))]
    for rel, rule in constraints.items():
        if rel not in flat and rel not in implicit:
            problems.append(f"CONSTRAINTS names {rel!r}, which DEFAULTS does not declare (keys: {', '.join(flat)})")
            continue
        why = rule_problem(rule)
        if why:
            problems.append(f"CONSTRAINTS[{rel!r}]: {why}; expected 'positive', 'nonnegative', 'int>=N' or a tuple")
            continue
        d = flat.get(rel)
        numeric = isinstance(d, (int, float)) and not isinstance(d, bool)
        numeric = numeric or (isinstance(d, List) and d.item in (int, float)) or d is None or rel in implicit
        numeric = numeric or (isinstance(d, list) and (_list_items(d) or (str, None))[0] is float)
        if isinstance(rule, str) and not numeric:
            problems.append(f"CONSTRAINTS[{rel!r}] = {rule!r} applies to numbers; {rel!r} defaults to {d!r}")
    return problems


# ---- a plugin's own section, typed and read-only (what a controller or plant reads instead of a raw dict) ----

_UNDECLARED = object()
_SCALARS = frozenset({float, int, str, bool, type(None)})


def _frozen_array(value: Any, dtype: type) -> Any:
    arr: np.ndarray = np.array(value, dtype=dtype)
    arr.flags.writeable = False
    return arr


def _typed(value: Any, default: Any, siblings: Mapping[str, Any], key: str) -> Any:
    """One validated value, typed by its declared default (``_UNDECLARED``: by its own shape)."""
    if type(value) in _SCALARS and type(default) in _SCALARS:  # a scalar under a scalar default: as it is
        return value
    if default is _UNDECLARED and key == TRACKER_LAMBDA:
        default = Vec(1.0)  # the schema declares λ for a controller that does not (per output)
    if isinstance(default, Vec):
        return _frozen_array(np.atleast_1d(np.asarray(value, float)), float)
    if isinstance(default, List) and default.item in (float, int) and value is not None:
        return _frozen_array(value, float if default.item is float else np.int64)
    if isinstance(default, MapOf) and isinstance(value, Mapping):
        template = siblings.get(default.template)
        template = template if isinstance(template, Mapping) else {}
        return Section({k: Section(v, template) if isinstance(v, Mapping) else v for k, v in value.items()})
    if isinstance(default, Mapping) and isinstance(value, Mapping):
        return Section(value, default)
    if isinstance(default, list) and value is not None and (_list_items(default) or (str,))[0] is float:
        return _frozen_array(value, float)
    return _frozen_generic(value)


def _frozen_generic(value: Any) -> Any:
    if isinstance(value, Section):
        return value
    if isinstance(value, Mapping):
        return Section(value)
    if isinstance(value, (list, tuple)):
        return tuple(_frozen_generic(v) for v in value)
    if isinstance(value, np.ndarray):
        return _frozen_array(value, value.dtype)
    return value


def _plain(value: Any) -> Any:
    if isinstance(value, Section):
        return value.to_dict()
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, tuple):
        return [_plain(v) for v in value]
    return value


class Section(Mapping[str, Any]):
    """One validated config section as a typed, read-only object: ``sec.kp``, ``sec.robust.k``.

    Built once from the section (after validation, so every declared key is there) and the class's
    ``DEFAULTS``, which give each value its type: a :class:`Vec` key is a float array of length p, a
    ``List(float, n)`` (or a list-of-numbers default) a float array, a nested dict a nested Section, a
    :class:`MapOf` a Section of Sections; numbers, strings, booleans and None are as validated; any other
    list is a tuple. Arrays are not writeable and nothing can be assigned. A key that is a Python keyword
    reads with a trailing underscore (``sec.lambda_``); ``sec["lambda"]`` works too (a Section is a
    read-only mapping, so code written for the raw dict keeps working on it).

    Parameters
    ----------
    values
        The section's validated values (a mapping; a Section is taken as it is).
    defaults
        The declaring class's ``DEFAULTS`` for this section (None: type every value by its own shape).
    """

    __slots__ = ("_values",)
    _values: dict[str, Any]

    def __init__(self, values: Mapping[str, Any], defaults: Mapping[str, Any] | None = None):
        if not isinstance(values, Mapping):
            raise TypeError(f"a Section is built from a mapping, got {type(values).__name__}")
        if isinstance(values, Section) and defaults is None:
            typed = dict(values._values)
        else:
            decl: Mapping[str, Any] = defaults if isinstance(defaults, Mapping) else {}
            typed = {str(k): _typed(v, decl.get(k, _UNDECLARED), decl, str(k)) for k, v in values.items()}
        object.__setattr__(self, "_values", typed)

    def __getattr__(self, name: str) -> Any:
        values = object.__getattribute__(self, "_values")
        key = name[:-1] if name.endswith("_") and keyword.iskeyword(name[:-1]) else name
        try:
            return values[key]
        except KeyError:
            raise AttributeError(f"the section has no key {key!r} (keys: {', '.join(values) or 'none'})") from None

    def __setattr__(self, name: str, value: Any) -> None:
        raise AttributeError(f"a Section is read-only: cannot set {name!r}")

    def __delattr__(self, name: str) -> None:
        raise AttributeError(f"a Section is read-only: cannot delete {name!r}")

    def __getitem__(self, key: str) -> Any:
        return self._values[key]

    def __iter__(self) -> Iterator[str]:
        return iter(self._values)

    def __len__(self) -> int:
        return len(self._values)

    def __repr__(self) -> str:
        return f"Section({self.to_dict()!r})"

    def __eq__(self, other: object) -> bool:  # by value, arrays included (Mapping's would compare arrays)
        if isinstance(other, Section):
            return self.to_dict() == other.to_dict()
        return isinstance(other, Mapping) and self.to_dict() == _plain(Section(other))

    __hash__ = None  # type: ignore[assignment]  # a mapping: not hashable

    def __reduce__(self):  # pickles and deep copies rebuild it (assignment is refused)
        return (Section, (self.to_dict(),))

    def to_dict(self) -> dict[str, Any]:
        """The values as plain Python (dicts, lists, numbers), e.g. to write back into a config."""
        return {k: _plain(v) for k, v in self._values.items()}
