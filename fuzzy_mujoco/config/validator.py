"""Check a raw config tree against a tree of schema keys; return it complete and in canonical form.

Every problem is a one-line :class:`ConfigError` naming the dotted key and what was expected; an unknown
key gets the nearest valid one suggested. Values in messages are truncated reprs, so no input makes a
message (or the work of building it) large.
"""

from __future__ import annotations

import copy
import difflib
import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any
from urllib.parse import urlsplit

from fuzzy_mujoco.config.schema import Key, Vec, lookup
from fuzzy_mujoco.errors import ConfigError, short_repr

MAX_NODES = 100_000  # values in one config after alias expansion; the largest real config has a few hundred
# Defaults used as they are, not copied: copy.deepcopy gives these very objects back (a Vec, an equal new
# Vec, which every kind of key only reads: converted to floats, or refused with the same message)
_AS_IS = frozenset((str, int, float, bool, type(None), Vec))
_CONTAINERS = (dict, list, tuple)


@dataclass
class Context:
    """What a check needs beyond the value: the plant's shape and where notices go."""

    p: int
    n_state: int
    tree: Mapping[str, Any]  # the key tree (for map_of templates)
    notices: list[str] = field(default_factory=list)
    hint: Callable[[str], str] = lambda path: ""  # extra words for an unknown key (e.g. its controller.type)


# Characters a reader confuses when typing a short key: l/1, o/0 (``controller.kl`` means ``k1``).
_LOOKALIKE = str.maketrans({"l": "1", "I": "1", "i": "1", "o": "0", "O": "0"})


def suggest(name: str, options: list[str]) -> str:
    """`` (did you mean 'x'?)`` for the nearest option, or an empty string."""
    name = str(name)[:100]
    close = [o for o in options if o.lower() == name.lower()] or difflib.get_close_matches(name, options, n=1)
    if not close:
        folded = {o.translate(_LOOKALIKE): o for o in options}
        hit = folded.get(name.translate(_LOOKALIKE))
        close = [hit] if hit else difflib.get_close_matches(name, options, n=1, cutoff=0.5 if len(name) <= 4 else 0.6)
    return f" (did you mean {close[0]!r}?)" if close else ""


def is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


_FLOAT_TEXT = re.compile(r"^[+-]?(\d+\.?\d*|\.\d+)[eE][+-]?\d+$")


def numeric_text(v: Any) -> Any:
    # YAML 1.1 reads "5e-4" (no dot) as a string; take it as the number it plainly is.
    if isinstance(v, str) and len(v) < 64 and _FLOAT_TEXT.match(v.strip()):
        return float(v)
    return v


def _number(value: Any, key: Key, ctx: Context) -> float:
    value = numeric_text(value)
    if not is_number(value) or not math.isfinite(value):
        raise ConfigError(f"expected a finite number, got {short_repr(value)}", key=key.path)
    return float(value)


def _integer(value: Any, key: Key, ctx: Context) -> int:
    if not isinstance(value, int) or isinstance(value, bool):
        raise ConfigError(f"expected an integer, got {short_repr(value)}", key=key.path)
    return value


def _bool(value: Any, key: Key, ctx: Context) -> bool:
    if not isinstance(value, bool):
        raise ConfigError(f"expected true or false, got {short_repr(value)}", key=key.path)
    return value


def _string(value: Any, key: Key, ctx: Context) -> str:
    choices = key.rule if isinstance(key.rule, tuple) else ()
    if isinstance(value, bool) and ("on" if value else "off") in choices:
        value = "on" if value else "off"  # YAML 1.1 reads a bare on / off as true / false
    if not isinstance(value, str):
        raise ConfigError(f"expected a string, got {short_repr(value)}", key=key.path)
    if value in key.aliases:
        ctx.notices.append(f"{key.path}: {value!r} is deprecated; it means {key.aliases[value]!r} (use that)")
        value = key.aliases[value]
    return value


def _vec(value: Any, key: Key, ctx: Context) -> list[float]:
    value = [numeric_text(v) for v in value] if isinstance(value, list) else numeric_text(value)
    vals = [value] * ctx.p if is_number(value) else value
    if not isinstance(vals, list) or not all(is_number(v) for v in vals):
        raise ConfigError(
            f"expected a number or a list of one number per output, got {short_repr(value)}", key=key.path
        )
    if len(vals) != ctx.p:
        raise ConfigError(f"expected {ctx.p} values (one per output), got {len(vals)}", key=key.path)
    out = [float(v) for v in vals]
    if not all(math.isfinite(v) for v in out):
        raise ConfigError(f"expected finite numbers, got {short_repr(value)}", key=key.path)
    return out


_ITEM_WORDS = {float: "number", int: "integer", str: "string", bool: "true/false"}


def _item(v: Any, typ: type) -> Any:
    """``v`` as an entry of type ``typ`` (a finite float, an int, a str, a bool), or raise ValueError."""
    if typ is float:
        v = numeric_text(v)
        if is_number(v) and math.isfinite(v):
            return float(v)
    elif typ is int:
        if isinstance(v, int) and not isinstance(v, bool):
            return v
    elif isinstance(v, typ):
        return v
    raise ValueError(v)


def _list(value: Any, key: Key, ctx: Context) -> list[Any]:
    """A typed list (a plugin's ``List(float, n)`` or list default): every entry of its type, n of them."""
    typ, n = key.items or (float, None)
    what = f"a list of {n if n is not None else 'any number of'} {_ITEM_WORDS[typ]}s"
    if not isinstance(value, list):
        raise ConfigError(f"expected {what}, got {short_repr(value)}", key=key.path)
    if n is not None and len(value) != n:
        raise ConfigError(f"expected {what}, got {len(value)} entries", key=key.path)
    try:
        return [_item(v, typ) for v in value]
    except ValueError as exc:
        raise ConfigError(f"expected {what}, got the entry {short_repr(exc.args[0])}", key=key.path) from None


def _optional(value: Any, key: Key, ctx: Context) -> float | list[float]:
    """A plugin key whose default is None: null, a finite number or a list of finite numbers."""
    value = [numeric_text(v) for v in value] if isinstance(value, list) else numeric_text(value)
    if is_number(value) and math.isfinite(value):
        return float(value)
    if isinstance(value, list) and all(is_number(v) and math.isfinite(v) for v in value):
        return [float(v) for v in value]
    raise ConfigError(
        f"expected null, a finite number or a list of finite numbers, got {short_repr(value)}", key=key.path
    )


def _state(value: Any, key: Key, ctx: Context) -> list[float]:
    n = ctx.n_state
    if not (isinstance(value, list) and len(value) == n and all(is_number(v) and math.isfinite(v) for v in value)):
        raise ConfigError(f"expected a list of {n} finite numbers, got {short_repr(value)}", key=key.path)
    return [float(v) for v in value]


def _per_state(value: Any, key: Key, ctx: Context) -> float | list[float]:
    """One finite number (for every state entry) or a list of one per state entry."""
    value = [numeric_text(v) for v in value] if isinstance(value, list) else numeric_text(value)
    if is_number(value) and math.isfinite(value):
        return float(value)
    n = ctx.n_state
    if not (isinstance(value, list) and len(value) == n and all(is_number(v) and math.isfinite(v) for v in value)):
        raise ConfigError(
            f"expected a number or a list of {n} finite numbers (one per state entry), got {short_repr(value)}",
            key=key.path,
        )
    return [float(v) for v in value]


def _stride(value: Any, key: Key, ctx: Context) -> str | int:
    if value is None or value == "auto":
        return "auto"
    if not (isinstance(value, int) and not isinstance(value, bool) and value >= 1):
        raise ConfigError(f"expected auto or an integer >= 1, got {short_repr(value)}", key=key.path)
    return value


def _timeseries(value: Any, key: Key, ctx: Context) -> str:
    from fuzzy_mujoco.io.series_store import parse_stride

    if value is False:  # YAML 1.1 reads a bare off as false
        value = "off"
    try:
        if value is None:
            raise ValueError(value)
        k = parse_stride(value)
    except ValueError:
        raise ConfigError(
            f"expected full, off or every:K with an integer K >= 1, got {short_repr(value)}", key=key.path
        ) from None
    return "off" if k == 0 else ("full" if k == 1 and value != "every:1" else f"every:{k}")


def url_host(url: str) -> str | None:
    """The host of a rerun URL (``rerun+http://127.0.0.1:9876/proxy`` → ``127.0.0.1``), or None."""
    try:
        return urlsplit(url).hostname
    except ValueError:
        return None


def _url(value: Any, key: Key, ctx: Context) -> str:
    if not isinstance(value, str) or not url_host(value):
        raise ConfigError(
            f"expected a URL like rerun+http://127.0.0.1:9876/proxy, got {short_repr(value)}", key=key.path
        )
    return value


def _mapping(value: Any, key: Key, ctx: Context) -> Any:
    if key.kind == "mapping" and not isinstance(value, dict):
        raise ConfigError(f"expected a mapping, got {short_repr(value)}", key=key.path)
    return copy.deepcopy(value)


def _map_of(value: Any, key: Key, ctx: Context) -> dict[str, Any]:
    """NAME → a partial copy of the template section: only the keys given, each checked."""
    template = lookup(ctx.tree, key.template)
    names = ", ".join(template) if isinstance(template, dict) else ""
    if not isinstance(value, dict):
        raise ConfigError(
            f"expected a mapping of names to mappings with {names}, got {short_repr(value)}", key=key.path
        )
    out = {}
    for name, entry in value.items():
        where = f"{key.path}.{name}"
        if not isinstance(name, str):
            raise ConfigError(f"expected a name, got {short_repr(name)}", key=key.path)
        if not isinstance(entry, dict):
            raise ConfigError(f"expected a mapping with {names}, got {short_repr(entry)}", key=where)
        for k in entry:
            if k not in template:
                raise ConfigError(
                    f"unknown key {short_repr(k)}{suggest(str(k), list(template))}; expected {names}", key=where
                )
        out[name] = {k: check_value(v, template[k], ctx, f"{where}.{k}") for k, v in entry.items()}
    return out


_KINDS: dict[str, Callable[[Any, Key, Context], Any]] = {
    "number": _number,
    "integer": _integer,
    "bool": _bool,
    "string": _string,
    "vec": _vec,
    "list": _list,
    "optional": _optional,
    "state": _state,
    "per_state": _per_state,
    "stride": _stride,
    "timeseries": _timeseries,
    "url": _url,
    "mapping": _mapping,
    "any": _mapping,
    "map_of": _map_of,
}


def check_rule(value: Any, rule: Any, path: str) -> None:
    """Raise ConfigError unless ``value`` (a number, a list of numbers or a choice) obeys ``rule``."""
    vals = value if isinstance(value, list) else [value]
    if isinstance(rule, tuple):
        for v in vals:  # a list's every entry (a typed list of choices), else the value itself
            if v not in rule:
                hint = suggest(v, [str(r) for r in rule]) if isinstance(v, str) else ""
                raise ConfigError(f"expected one of {', '.join(map(str, rule))}, got {short_repr(v)}{hint}", key=path)
    elif rule == "positive":
        if not all(v > 0 for v in vals):
            raise ConfigError(f"expected a positive finite number, got {short_repr(value)}", key=path)
    elif rule == "nonnegative":
        if not all(v >= 0 for v in vals):
            raise ConfigError(f"expected a non-negative number, got {short_repr(value)}", key=path)
    elif isinstance(rule, str) and rule.startswith("int>="):
        lo = int(rule[5:])
        if not all(isinstance(v, int) and not isinstance(v, bool) and v >= lo for v in vals):
            raise ConfigError(f"expected an integer >= {lo}, got {short_repr(value)}", key=path)


def check_value(value: Any, key: Key, ctx: Context, path: str | None = None) -> Any:
    """One value against its key: the canonical value (lists for *per output*, floats for numbers)."""
    if value is None and key.nullable and key.kind != "stride":
        return None
    try:
        out = _KINDS[key.kind](value, key, ctx)
        if key.rule is not None and out is not None:
            check_rule(out, key.rule, key.path)
    except ConfigError as exc:
        if path is not None:  # a map_of entry: name the entry, not the template
            exc.key = path
            exc.args = (str(exc),)
        raise
    return out


def validate(
    tree: Any,
    keys: Mapping[str, Any],
    ctx: Context,
    prefix: str = "",
    section: Callable[[str, Any, Mapping[str, Any]], Any] | None = None,
) -> dict[str, Any]:
    """Check ``tree`` against the key tree ``keys``; return every key, given or defaulted, checked.

    ``section(name, raw, node)``, when given, checks each nested mapping of this level instead of a
    recursive ``validate`` (:func:`fuzzy_mujoco.config.section_memo.validate_config` checks the top-level
    sections through its memo so).
    """
    if not isinstance(tree, dict):
        raise ConfigError(f"expected a mapping, got {short_repr(tree)}", key=prefix or None)
    for k in tree:
        if not isinstance(k, str) or k not in keys:
            where = f"{prefix}.{k}" if prefix else str(k)
            raise ConfigError(f"unknown key{suggest(str(k), list(keys))}{ctx.hint(where)}", key=where)
    out: dict[str, Any] = {}
    for k, node in keys.items():
        if isinstance(node, Key):
            if k in tree:
                value = tree[k]
            else:  # a default: copied only when it is used, and only if it can be changed
                value = node.default if type(node.default) in _AS_IS else copy.deepcopy(node.default)
            out[k] = check_value(value, node, ctx)
        elif section is not None:
            out[k] = section(f"{prefix}.{k}" if prefix else k, tree.get(k, {}), node)
        else:
            out[k] = validate(tree.get(k, {}), node, ctx, f"{prefix}.{k}" if prefix else k)
    return out


def count_nodes(tree: Any, limit: int = MAX_NODES) -> int:
    """The number of values in ``tree`` counting every shared or repeated reference; ConfigError past ``limit``.

    Iterative and stopped at the limit, so a structure that shares or contains itself costs at most
    ``limit`` steps.
    """
    n = 1
    stack = [tree] if isinstance(tree, _CONTAINERS) else []
    if n > limit:
        raise ConfigError(f"more than {limit} values (after expanding aliases); refused")
    push = stack.append
    while stack:  # only mappings, lists and tuples are pushed; each counts its entries (a key is one) at once
        v = stack.pop()
        if isinstance(v, dict):
            n += 2 * len(v)
            if n > limit:
                raise ConfigError(f"more than {limit} values (after expanding aliases); refused")
            for c in v.values():
                if isinstance(c, _CONTAINERS):
                    push(c)
            for c in v:
                if isinstance(c, _CONTAINERS):  # a tuple key
                    push(c)
        else:
            n += len(v)
            if n > limit:
                raise ConfigError(f"more than {limit} values (after expanding aliases); refused")
            for c in v:
                if isinstance(c, _CONTAINERS):
                    push(c)
    return n
