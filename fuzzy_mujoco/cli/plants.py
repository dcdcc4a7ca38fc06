"""``fuzzy-mujoco plants``: the plants ``plant.type`` accepts, what each declares, and those that do not load.

One line per plant: name, outputs p, units, relative degrees, where it comes from (built-in or the
entry point's package) and its experiment title. A plugin whose entry point does not load, or whose
class breaks the plant interface, is listed as ``NOT LOADED`` with the one-line reason (the command still
exits 0: listing is not running). ``mjcf`` is shaped by its config (``plant.model``, ``plant.joints``), so
its p reads ``any``.

Wiring (in :mod:`fuzzy_mujoco.cli.main`): ``add_parsers(sub)`` and ``**handlers()``.
"""

from __future__ import annotations

import argparse
from collections.abc import Callable
from typing import Any

from fuzzy_mujoco.errors import FuzzyMujocoError, one_line


def add_parsers(subparsers: argparse._SubParsersAction) -> None:
    """Add the ``plants`` sub-command to the ``fuzzy-mujoco`` parser."""
    subparsers.add_parser("plants", help="list the available plants (outputs, units, origin; plugins that fail)")


def plant_lines() -> list[str]:
    """One line per plant name (built-in and entry points), in name order."""
    from fuzzy_mujoco.plants.plant import PLANTS, get_plant_class

    eps = PLANTS.entry_points()
    lines = []
    for name in PLANTS.names():
        ep = eps.get(name)
        origin = f"plugin {ep.value} ({getattr(ep.dist, 'name', '?')})" if ep is not None else "built-in"
        try:
            cls: Any = get_plant_class(name)
        except (FuzzyMujocoError, Exception) as exc:  # someone else's package: report, never crash
            lines.append(f"{name:<12} NOT LOADED  {origin}: {one_line(str(exc))[:300]}")
            continue
        p = "any" if getattr(cls, "KEYS", ()) else str(cls.P)
        y_units, u_units = cls.units()
        units = f"y [{', '.join(dict.fromkeys(y_units))}] u [{', '.join(dict.fromkeys(u_units))}]"
        title = cls.EXPERIMENT or (cls.__doc__ or "").strip().split("\n")[0]
        lines.append(f"{name:<12} p = {p:<4} {units:<28} {origin:<40} {title}")
    return lines


def cmd_plants(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco plants``."""
    print("\n".join(plant_lines()))
    return 0


def handlers() -> dict[str, Callable[[argparse.Namespace], int]]:
    """The dispatch entries of this module's sub-commands."""
    return {"plants": cmd_plants}
