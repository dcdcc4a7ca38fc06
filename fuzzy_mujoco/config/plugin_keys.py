"""A plugin's config keys: its ``DEFAULTS`` / ``CONSTRAINTS`` as schema :class:`Key` entries, checked at registration.

A controller's ``DEFAULTS`` (below ``controller.``) and a plant's ``PARAM_DEFAULTS`` (below ``plant.params.``)
declare every key, its default and so its type: a number, ``Vec(x)`` (*per output*), ``List(float, n)``
(a typed list; a plain list default means a list of that many entries of its type), a string, true/false,
``None`` (null or a number, or a list of numbers), or a nested dict (a section). ``CONSTRAINTS`` maps a
declared dotted key to ``"positive"``, ``"nonnegative"``, ``"int>=N"`` or a tuple of allowed values.
:func:`plugin_key_problems` finds what is wrong with them when the plugin registers, so a misspelled rule
or a rule on an undeclared key is an error naming the plugin, never a silently unchecked key.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from dataclasses import replace
from typing import Any

from fuzzy_mujoco.config.schema import BUILTIN_DOCS, BUILTIN_TEMPLATES, Key, List, MapOf, Vec


def _flatten(tree: Mapping[str, Any], prefix: str = "") -> Iterable[tuple[str, Any]]:
    for k, v in tree.items():
        rel = f"{prefix}.{k}" if prefix else str(k)
        if isinstance(v, dict) and v and not isinstance(v, MapOf):
            yield from _flatten(v, rel)
        else:
            yield rel, v


# Built-in plugin keys whose None default is checked by their consumer, not as a nullable number.
BUILTIN_KINDS = {"controller.fuzzy.inputs": "any"}
RULE_WORDS = ("positive", "nonnegative")
TRACKER_LAMBDA = "lambda"
"""The key of λ_i (eq. 5), which the chain's tracker reads for S (eq. 7) and v (eq. 27) of every run."""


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


def _plugin_key(path: str, rel: str, default: Any, rule: Any, doc: str, unit: str) -> Key:
    template = default.template if isinstance(default, MapOf) else BUILTIN_TEMPLATES.get(path, "")
    if isinstance(default, MapOf):
        template = path.rsplit(".", 1)[0] + "." + template
    if template:
        return Key(path, default, doc, unit=unit, rule=rule, kind="map_of", template=template)
    if isinstance(default, List):
        items = (default.item, default.n)
        return Key(path, default.value, doc, unit, "list", rule, nullable=default.value is None, items=items)
    if isinstance(default, list):
        return Key(path, list(default), doc, unit, "list", rule, items=_list_items(default) or (float, None))
    if default is None:
        kind = BUILTIN_KINDS.get(path, "optional")
        return Key(path, None, doc, unit, kind, rule, nullable=True)
    return Key(path, default, doc, unit=unit, rule=rule)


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


def plugin_keys(
    prefix: str,
    defaults: Mapping[str, Any],
    constraints: Mapping[str, Any],
    docs: Mapping[str, str] | None = None,
    units: Mapping[str, str] | None = None,
) -> list[Key]:
    """The :class:`Key` entries of a plugin's defaults below ``prefix`` (``controller`` or ``plant.params``)."""
    docs, units = dict(docs or {}), dict(units or {})
    fallback = BUILTIN_DOCS.get(prefix, {})
    keys = []
    for rel, default in _flatten(defaults):
        doc, unit = fallback.get(rel, ("", ""))
        keys.append(_plugin_key(f"{prefix}.{rel}", rel, default, constraints.get(rel), docs.get(rel, doc), unit))
        if rel in units:
            keys[-1] = replace(keys[-1], unit=units[rel])
    return keys


def controller_keys(ctrl_cls: Any) -> list[Key]:
    """The keys below ``controller.`` of a controller class (beside ``controller.type``).

    A controller that does not declare ``lambda`` gets it from the schema: the chain computes S (eq. 7)
    and v (eq. 27) for every controller, so λ is always a key, never a hidden requirement.
    """
    constraints = getattr(ctrl_cls, "CONSTRAINTS", {})
    keys = plugin_keys(
        "controller", ctrl_cls.DEFAULTS, constraints, getattr(ctrl_cls, "DOCS", None), getattr(ctrl_cls, "UNITS", None)
    )
    if TRACKER_LAMBDA not in ctrl_cls.DEFAULTS:
        doc = "λ_i of S = ė + λe (eq. 7) and v = ÿ_d + λė (eq. 27), which the chain computes for every controller"
        keys.insert(0, Key("controller.lambda", Vec(1.0), doc, "1/s", rule=constraints.get(TRACKER_LAMBDA, "positive")))
    return keys
