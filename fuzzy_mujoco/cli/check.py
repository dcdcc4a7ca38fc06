"""``fuzzy-mujoco check NAME``: is a controller (built-in or plugin) safe and sound to run?

Loads the controller (its entry point, its keys), builds it on the default plant (or ``--plant``),
checks its stages as a run would before its first compiled step (signatures, an interpreted trial with
bounds checks, shapes of u and the diagnostics, finiteness, a read-only ``torque``, compilation:
:mod:`fuzzy_mujoco.sim.plugin_check`), then runs ``--duration`` seconds on the chosen engine. One line
per stage passed; the first fault is one line naming the plugin and the stage, exit 2.
"""

from __future__ import annotations

import argparse
import sys
from typing import Any

from fuzzy_mujoco.errors import PluginError


def add_parser(sub: Any) -> None:
    """Register ``check`` on the CLI's subparsers."""
    ap = sub.add_parser("check", help="check a controller plugin: load, keys, stages, a short run")
    ap.add_argument("name", help="a controller.type (fuzzy-mujoco controllers lists them)")
    ap.add_argument("--plant", default=None, help="plant.type to check it on (default: the default plant)")
    ap.add_argument("--duration", type=float, default=0.2, help="seconds of the short run (default 0.2)")
    ap.add_argument("--engine", choices=("auto", "compiled", "interpreted"), default="auto")


def check(name: str, plant: str | None = None, duration: float = 0.2, engine: str = "auto") -> list[str]:
    """Check controller ``name``; the lines of what passed (PluginError / ConfigError at the first fault)."""
    from fuzzy_mujoco.api.catalog import origin_of
    from fuzzy_mujoco.config.loader import load_plan
    from fuzzy_mujoco.controllers import get_controller_class
    from fuzzy_mujoco.sim.engine import run
    from fuzzy_mujoco.sim.experiment import Experiment

    cls = get_controller_class(name)
    org = origin_of("controller", cls)
    where = ", ".join(x for x in (org.entry_point, org.package) if x) or "registered in code"
    lines = [f"loaded: {name} ({where})"]
    sets = [f"controller.type={name}", f"sim.duration={duration:g}", f"sim.engine={engine}"]
    sets += [f"plant.type={plant}"] if plant else []
    plan = load_plan(overrides=sets)
    lines.append(f"keys: {len(plan.controller) - 1} validated (fuzzy-mujoco validate --set controller.type={name})")
    notes: list[str] = []
    res = run(plan, experiment=Experiment.from_config(plan), notice=notes.append)
    lines += [f"notice: {n}" for n in notes]
    if res.status == "failed":
        raise PluginError(res.message.split(": ", 1)[-1], plugin=name, entry_point=org.entry_point, package=org.package)
    lines.append(
        f"stages: checked; ran {res.metrics.get('n_steps', 0)} steps {res.extra['engine']} on plant "
        f"{plan.plant_type}: {res.status}" + (f" ({res.message})" if res.message else "")
    )
    return lines


def cmd_check(args: argparse.Namespace) -> int:
    """``fuzzy-mujoco check NAME``: exit 0 when the controller passes, 2 (one line) at its first fault."""
    for line in check(args.name, args.plant, args.duration, args.engine):
        print(line)
    sys.stdout.flush()
    return 0
