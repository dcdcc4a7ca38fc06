"""Load-time checks of the realism keys (issue 11) that need more than one key or the plant.

The schema checks each key alone. Here, at load time (so a bad config fails before anything is
written), the stage builders themselves validate their section, with the one-line errors they raise
at run time: ``controller.period`` and ``actuator.delay`` must be whole multiples of ``sim.timestep``,
a ``reference.file`` must be a readable bounded CSV covering the run, the ``events`` must name
parameters that can change mid-run, and the payload and events need the arm plant. ``disturbance`` may be
a list of terms; each term is checked against the ``disturbance`` section's keys.
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fuzzy_mujoco.config.validator import Context, validate
from fuzzy_mujoco.errors import ConfigError, short_repr

MAX_DISTURBANCE_TERMS = 64


def pop_disturbance_list(raw: Any) -> list[Any] | None:
    """Remove a list-form ``disturbance`` from ``raw`` (validated separately); None for the mapping form."""
    dist = raw.get("disturbance")
    if not isinstance(dist, list):
        return None
    del raw["disturbance"]
    return dist


def check_disturbance_list(terms: list[Any], keys: Mapping[str, Any], ctx: Context) -> list[dict[str, Any]]:
    """Each term of a list-form ``disturbance``, complete (its defaults filled in) and checked."""
    if not terms or len(terms) > MAX_DISTURBANCE_TERMS:
        raise ConfigError(
            f"expected a mapping or a list of 1 to {MAX_DISTURBANCE_TERMS} mappings, got {len(terms)} terms",
            key="disturbance",
        )
    out = []
    for j, term in enumerate(terms):
        try:
            out.append(validate(term, keys["disturbance"], ctx, f"disturbance[{j}]"))
        except ConfigError as exc:  # a value error names the schema key: name the term instead
            if exc.key and exc.key.startswith("disturbance."):
                exc.key = f"disturbance[{j}]" + exc.key[len("disturbance") :]
                exc.args = (str(exc),)
            raise
    return out


def resolve_reference_file(cfg: dict[str, Any], base_dir: str | Path | None) -> None:
    """Make a relative ``reference.file`` absolute, relative to the config's folder (else the working one).

    ``''`` is refused whatever ``reference.type`` is: "no file" is ``null``, and an empty path would
    resolve to the folder itself (so the resolved config.yaml would name a different value).
    """
    name = cfg["reference"].get("file")
    if name == "":
        raise ConfigError("expected the path of a CSV file, or null for none, got ''", key="reference.file")
    if isinstance(name, str) and name and not os.path.isabs(name):
        cfg["reference"]["file"] = str((Path(base_dir or ".") / name).resolve())


def check_stages(cfg: dict[str, Any], degrees: tuple[int, ...]) -> None:
    """Build every realism stage of a resolved config once (raising its ConfigError), without running."""
    from fuzzy_mujoco.sim.actuators import make_actuator
    from fuzzy_mujoco.sim.disturbances import make_disturbance
    from fuzzy_mujoco.sim.reference_build import make_reference
    from fuzzy_mujoco.sim.sensors import make_sensor

    dt, p = float(cfg["sim"]["timestep"]), len(degrees)
    act = make_actuator(
        cfg["controller"].get("period"),
        cfg["actuator"]["delay"],
        cfg["actuator"]["time_constant"],
        cfg["sim"].get("torque_limit"),
        p,
        dt,
    )
    sensor = cfg["sensor"]
    if sensor["noise"]["std"] != 0.0 or sensor["quantization"] is not None or sensor["velocity"] != "measured":
        make_sensor(sensor, degrees, dt * act.period, 0)
    if cfg["reference"]["type"] != "sinusoid":
        make_reference(cfg["reference"], p, float(cfg["sim"]["duration"]))
    dist = cfg["disturbance"]
    if isinstance(dist, list) or dist["type"] not in ("none", "square", "sinusoid"):
        make_disturbance(dist, p, 0)
    pl = cfg["plant"]
    if float(pl["payload"]["mass"]) != 0.0 or cfg.get("events") or pl["payload"]["offset"] != [0.0, 0.0, 0.0]:
        _check_unmodelled(cfg)


def _check_unmodelled(cfg: dict[str, Any]) -> None:
    """Payload, joint terms and events: the arm only; the events scheduled on the model they will change."""
    from fuzzy_mujoco.plants.plant import known_plant

    if not getattr(known_plant(cfg["plant"]["type"]), "UNMODELLED", False):  # the plant says what it supports
        which = "events" if cfg.get("events") else "plant.payload.mass"
        raise ConfigError(
            f"unmodelled dynamics and events need a plant that declares UNMODELLED (of the built-ins, the arm only), not "
            f"{short_repr(cfg['plant']['type'])}",
            key=which,
        )
    from fuzzy_mujoco.plants.unmodelled import (
        _offset,
        event_schedule,
        model_from_config,
    )

    _offset(cfg["plant"]["payload"]["offset"], "plant.payload.offset")
    model = model_from_config(cfg)
    event_schedule(cfg.get("events") or [], model, float(cfg["sim"]["timestep"]), float(cfg["sim"]["duration"]))
