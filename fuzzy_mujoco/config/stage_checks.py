"""Load-time checks of the realism keys (issue 11) the schema cannot make key by key.

``disturbance`` may be a list of terms; each term is checked against the ``disturbance`` section's keys.
A relative ``reference.file`` is made absolute. The rest (``controller.period`` and ``actuator.delay``
whole multiples of ``sim.timestep``, a ``reference.file`` a readable bounded CSV covering the run, the
``events`` naming parameters that can change mid-run, the payload and events on the arm only) is checked
by building the stages once, into the run's plan (:mod:`fuzzy_mujoco.config.plan_builder`).
"""

from __future__ import annotations

import os
from collections.abc import Mapping
from pathlib import Path
from typing import Any

from fuzzy_mujoco.config.validator import Context, validate
from fuzzy_mujoco.errors import ConfigError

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
