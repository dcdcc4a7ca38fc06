"""The key table of docs/config.md, generated from the schema (``python -m fuzzy_mujoco.config.schema_table --markdown``).

One row per key of :data:`fuzzy_mujoco.config.schema.BASE_KEYS`, of every built-in plant's parameters and
of every built-in controller, with the controller types (plant types) a key belongs to and, where they
differ, each one's default. ``--write docs/config.md`` replaces the table between the markers
``<!-- schema-table:start ... -->`` and ``<!-- schema-table:end -->``; ``--check docs/config.md`` exits 1
when the page's table differs from the generated one.
"""

from __future__ import annotations

import argparse
import re
import sys
from pathlib import Path
from typing import Any

from fuzzy_mujoco.config import schema

START = "<!-- schema-table:start (generated from fuzzy_mujoco/config/schema.py; do not edit by hand) -->"
END = "<!-- schema-table:end -->"
_BLOCK = re.compile(r"<!-- schema-table:start[^\n]*-->\n.*?<!-- schema-table:end -->", re.DOTALL)


def fmt(v: Any) -> str:
    """A default as the table shows it (YAML spelling, short numbers)."""
    if v is None:
        return "null"
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return f"{v:g}"
    if isinstance(v, (list, tuple)):
        return "[" + ", ".join(fmt(x) for x in v) + "]"
    if isinstance(v, dict):
        return "{}"
    return str(v)


def builtin_plugins() -> tuple[dict[str, Any], dict[str, Any]]:
    """The built-in plant and controller classes by name (installed third-party plugins left out)."""
    from fuzzy_mujoco.controllers import available_controllers, get_controller_class
    from fuzzy_mujoco.plants.plant import available_plants, get_plant_class

    ctrls = {n: get_controller_class(n) for n in available_controllers()}
    ctrls = {n: c for n, c in ctrls.items() if c.__module__.startswith("fuzzy_mujoco.")}
    plants = {n: get_plant_class(n) for n in available_plants()}
    plants = {n: c for n, c in plants.items() if c.__module__.startswith("fuzzy_mujoco.")}
    return plants, ctrls


def merged(keys_by_owner: dict[str, list[schema.Key]]) -> list[tuple[schema.Key, list[str], str]]:
    """Keys merged over owners: (first key, owners having it, default text)."""
    rows: dict[str, tuple[schema.Key, dict[str, str]]] = {}
    for owner, keys in keys_by_owner.items():
        for k in keys:
            rows.setdefault(k.path, (k, {}))[1][owner] = fmt(k.default)
    out = []
    for key, defaults in rows.values():
        values = set(defaults.values())
        text = values.pop() if len(values) == 1 else "; ".join(f"{o}: {d}" for o, d in defaults.items())
        out.append((key, list(defaults), text))
    return out


def rows() -> list[tuple[str, str, str, str]]:
    """(key, default, unit, meaning) for every key, in the order of a resolved config."""
    plants, ctrls = builtin_plugins()
    plant_rows = merged({n: schema.plant_keys(c) for n, c in plants.items() if c.PARAM_DEFAULTS})
    ctrl_rows = merged({n: schema.controller_keys(c) for n, c in ctrls.items()})
    out = []

    def add(key: schema.Key, default: str, owners: list[str], of: dict[str, Any], what: str) -> None:
        shown = key.path + (".NAME" if key.kind == "map_of" else "")
        who = f"({what} {', '.join(owners)}) " if set(owners) != set(of) else ""
        out.append((f"`{shown}`", f"`{default}`", key.unit, who + key.doc))

    for key in schema.BASE_KEYS:
        if key.path == "plant.x0":
            # a plant shaped by its config (mjcf) starts at its model's qpos0
            default = "; ".join(
                f"{n}: {'the model' if getattr(c, 'KEYS', ()) else fmt(list(c.X0_DEFAULT))}" for n, c in plants.items()
            )
            out.append((f"`{key.path}`", default, key.unit, key.doc))
            for n, c in plants.items():  # plant-level keys of a plant (plant.model of mjcf)
                for k in getattr(c, "KEYS", ()):
                    add(k, fmt(k.default), [n], plants, "plant.type")
            for k, owners, d in plant_rows:
                add(k, d, owners, plants, "plant.type")
            continue
        add(key, fmt(key.default), [], {}, "")
        if key.path == "controller.type":
            for k, owners, d in ctrl_rows:
                add(k, d, owners, ctrls, "controller.type")
    return out


def markdown() -> str:
    """The table with its markers."""
    lines = [START, "| key | default | unit | meaning |", "| --- | --- | --- | --- |"]
    lines += [f"| {k} | {d} | {u} | {m} |" for k, d, u, m in rows()]
    return "\n".join(lines + [END])


def readme_table(text: str) -> str | None:
    """The marked table of a README, or None."""
    m = _BLOCK.search(text)
    return m.group(0) if m else None


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(prog="python -m fuzzy_mujoco.config.schema", description=__doc__.splitlines()[0])
    ap.add_argument("--markdown", action="store_true", help="print the key table (with its markers)")
    ap.add_argument("--write", metavar="README", help="replace the marked table in this file")
    ap.add_argument("--check", metavar="README", help="exit 1 if this file's marked table is out of date")
    args = ap.parse_args(argv)
    table = markdown()
    for path in filter(None, (args.write, args.check)):
        text = Path(path).read_text(encoding="utf-8")
        if readme_table(text) is None:
            print(f"{path}: no schema-table markers", file=sys.stderr)
            return 2
        if args.check and readme_table(text) != table:
            print(
                f"{path}: the key table is out of date; run python -m fuzzy_mujoco.config.schema_table --write {path}",
                file=sys.stderr,
            )
            return 1
        if args.write:
            Path(path).write_text(_BLOCK.sub(lambda m: table, text, count=1), encoding="utf-8")
    if args.markdown or not (args.write or args.check):
        print(table)
    return 0


if __name__ == "__main__":  # pragma: no cover - python -m fuzzy_mujoco.config.schema_table --write docs/config.md
    raise SystemExit(main())
