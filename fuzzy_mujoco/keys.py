"""What a config key is, and the markers a plugin's ``DEFAULTS`` use: :class:`Key`, :class:`Vec`, :class:`List`
and :class:`MapOf`.

This module sits at the bottom of the package (it imports nothing of it), so a controller, a plant or a
third-party plugin declares its keys without importing the config machinery above it
(:mod:`fuzzy_mujoco.config.schema` gathers the keys; :mod:`fuzzy_mujoco.config.validator` checks them).
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import dataclass, field
from typing import Any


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
