"""The sweep specification: reading, checking and bounding a ``sweep`` YAML file.

A spec has these parts (every one optional except that a sweep needs at least one run)::

    base: paper/ex1_controller1        # a config path, a packaged name, or an inline mapping
    overrides: [sim.duration=10]        # KEY=VALUE strings, as `run --set`
    grid:                               # Cartesian product of the lists, last key fastest
      controller.adaptation.sigma: [0.0005, 0.005]
      zip:                              # one axis: lists paired element by element
        controller.adaptation.gamma0: [100, 500]
        controller.adaptation.gamma1: [100, 500]
    samples:                            # n draws per grid point
      n: 10
      seed: 0
      plant.params.me: {uniform: [1, 4]}
      plant.x0[0]: {normal: [0.25, 0.05]}
    per_run_folders: false              # true: a run folder (config, metrics, series) per run
    rank_by: rms_error_tail.1           # the metric of the summary's best and worst runs

A grid may also sweep whole configs with the key ``base`` (a list of config references).
Everything here is data; nothing in a spec runs code. :func:`check_spec` bounds its size and the number
of runs (:data:`MAX_RUNS`) before anything is built.
"""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fuzzy_mujoco.config.bounded_yaml import MAX_CONFIG_BYTES
from fuzzy_mujoco.config.loader import parse_override, read_yaml
from fuzzy_mujoco.config.validator import count_nodes as config_count_nodes
from fuzzy_mujoco.errors import ConfigError

MAX_RUNS = 1_000_000  # a sweep larger than this is refused before anything runs
MAX_SPEC_BYTES = 1_000_000  # a spec file larger than this is refused unread
MAX_SPEC_CHARS = 1_000_000  # characters of text (keys and scalars) a parsed spec may hold, whatever made it
MAX_STORED_BYTES = MAX_CONFIG_BYTES  # sweep.yaml (the spec, base configs inline): checked at start, read on resume
MAX_NODES = 200_000  # YAML nodes (lists, mappings, scalars) a spec may hold; stops alias bombs
MAX_LIST = 100_000  # entries of one grid list or choice list
SPEC_KEYS = ("base", "bases", "overrides", "grid", "samples", "seed", "per_run_folders", "rank_by", "description")
DISTRIBUTIONS = ("uniform", "normal", "choice", "loguniform")
DEFAULT_RANK_BY = "rms_error_tail.1"
_SEGMENT = re.compile(r"^([A-Za-z_][A-Za-z0-9_]*)((?:\[\d{1,6}\])*)$")


@dataclass
class Axis:
    """One grid axis: one key, or several keys zipped (their lists paired element by element)."""

    keys: list[str]
    values: list[list[Any]]  # values[j] is the list of key j
    zipped: bool = False  # from a zip block (even of one key)

    def __len__(self) -> int:
        return len(self.values[0])


@dataclass
class Spec:
    """A checked sweep spec (see the module docstring); ``source`` names it in error messages."""

    source: str
    base: Any
    overrides: list[str]
    axes: list[Axis]
    n: int = 1
    seed: int = 0
    distributions: dict[str, tuple[str, list[Any]]] = field(default_factory=dict)
    per_run_folders: bool = False
    rank_by: str = DEFAULT_RANK_BY
    description: str = ""
    folder: Path = field(default_factory=Path.cwd)  # relative config paths are looked up here first
    bases: dict[str, dict[str, Any]] = field(default_factory=dict)  # reference → its config tree (sweep.yaml)

    @property
    def grid_points(self) -> int:
        return math.prod(len(a) for a in self.axes)

    @property
    def n_runs(self) -> int:
        return self.grid_points * self.n

    @property
    def swept_keys(self) -> list[str]:
        """The columns of the swept values, in spec order: grid keys, then sampled keys."""
        return [k for a in self.axes for k in a.keys] + list(self.distributions)

    def to_mapping(self) -> dict[str, Any]:
        """The spec as plain YAML-able data (what ``sweep.yaml`` holds)."""
        # The axes keep their order (it numbers the runs): the zip blocks sit where the first one was,
        # which is where the spec's ``zip`` key was.
        grid: dict[str, Any] = {}
        for a in self.axes:
            if len(a.keys) == 1 and not a.zipped:
                grid[a.keys[0]] = a.values[0]
            else:
                grid.setdefault("zip", []).append(dict(zip(a.keys, a.values)))
        samples: dict[str, Any] = {"n": self.n, "seed": self.seed}
        samples.update({k: {kind: args} for k, (kind, args) in self.distributions.items()})
        return {
            "description": self.description,
            "base": self.base,
            "overrides": list(self.overrides),
            "grid": grid,
            "samples": samples,
            "seed": self.seed,
            "per_run_folders": self.per_run_folders,
            "rank_by": self.rank_by,
            "bases": dict(self.bases),
        }


def parse_key(key: Any, where: str, source: str) -> list[str | int]:
    """``"plant.x0[0]"`` → ``["plant", "x0", 0]``; ConfigError naming the key if it is not of that form."""
    if not isinstance(key, str) or not key:
        raise ConfigError(f"expected a dotted key like sim.timestep, got {key!r}", key=where, source=source)
    out: list[str | int] = []
    for seg in key.split("."):
        m = _SEGMENT.match(seg)
        if m is None:
            raise ConfigError(f"expected a dotted key like plant.x0[0], got {key!r}", key=where, source=source)
        out.append(m.group(1))
        out += [int(i) for i in re.findall(r"\[(\d+)\]", m.group(2))]
    return out


def count_nodes(tree: Any, limit: int = MAX_NODES) -> int:
    """Number of YAML nodes in ``tree`` (the config loader's bounded count), with a spec's own message."""
    try:
        return config_count_nodes(tree, limit)
    except ConfigError:
        raise ConfigError(f"the spec holds more than {limit} values; split the sweep") from None


def text_size(tree: Any, limit: int = MAX_SPEC_CHARS) -> int:
    """Characters of the keys and scalars of a parsed tree (counting stops just past ``limit``)."""
    total, stack = 0, [tree]
    while stack and total <= limit:
        node = stack.pop()
        if isinstance(node, dict):
            stack.extend(node.keys())
            stack.extend(node.values())
        elif isinstance(node, (list, tuple)):
            stack.extend(node)
        else:
            total += len(str(node)) if isinstance(node, str) else 8
    return total


def read_spec(path: str | Path, max_bytes: int = MAX_SPEC_BYTES) -> dict[str, Any]:
    """Read a spec file (bounded: ``max_bytes``, :data:`MAX_NODES`) with the config loader's reader.

    ``path`` is a file, or a packaged spec name such as ``studies/gain_sensitivity`` (with or without
    ``.yaml``); a file that exists wins. ``sweep.yaml`` is read with :data:`MAX_STORED_BYTES`.
    """
    path = _packaged(Path(path))
    if path.is_file() and path.stat().st_size > max_bytes:
        raise ConfigError(f"file is larger than {max_bytes} bytes; a sweep spec is small", source=str(path))
    raw = read_yaml(path)
    try:
        count_nodes(raw)
    except ConfigError as exc:
        exc.source = str(path)
        exc.args = (str(exc),)
        raise
    return raw


def _packaged(path: Path) -> Path:
    from fuzzy_mujoco.api.catalog import CONFIGS_DIR

    if path.is_file() or path.is_absolute() or ".." in path.parts:
        return path
    candidate = CONFIGS_DIR / (path if path.suffix in (".yaml", ".yml") else path.with_suffix(".yaml"))
    return candidate if candidate.is_file() else path


def _list(value: Any, key: str, source: str) -> list[Any]:
    if not isinstance(value, list) or not value:
        raise ConfigError(f"expected a non-empty list of values, got {value!r}", key=key, source=source)
    if len(value) > MAX_LIST:
        raise ConfigError(f"expected at most {MAX_LIST} values, got {len(value)}", key=key, source=source)
    return value


def _axes(grid: Any, source: str) -> list[Axis]:
    if grid is None:
        return []
    if not isinstance(grid, dict):
        raise ConfigError(f"expected a mapping of dotted key to a list, got {grid!r}", key="grid", source=source)
    axes = []
    for key, value in grid.items():
        if key == "zip":
            blocks = value if isinstance(value, list) else [value]
            for i, block in enumerate(blocks):
                where = "grid.zip" + (f"[{i}]" if isinstance(value, list) else "")
                if not isinstance(block, dict) or not block:
                    raise ConfigError(
                        f"expected a mapping of dotted key to a list, got {block!r}", key=where, source=source
                    )
                keys = list(block)
                lists = [_list(block[k], f"{where}.{k}", source) for k in keys]
                for k in keys:
                    parse_key(k, f"{where}.{k}", source)
                if len({len(v) for v in lists}) != 1:
                    lens = ", ".join(f"{k}: {len(v)}" for k, v in zip(keys, lists))
                    raise ConfigError(f"zipped lists must have the same length, got {lens}", key=where, source=source)
                axes.append(Axis(keys, lists, zipped=True))
            continue
        parse_key(key, f"grid.{key}", source)
        axes.append(Axis([key], [_list(value, f"grid.{key}", source)]))
    return axes


def _distribution(key: str, value: Any, source: str) -> tuple[str, list[Any]]:
    where = f"samples.{key}"
    if not isinstance(value, dict) or len(value) != 1 or next(iter(value)) not in DISTRIBUTIONS:
        raise ConfigError(
            f"expected one of {{uniform: [lo, hi]}}, {{normal: [mu, sd]}}, {{loguniform: [lo, hi]}}, "
            f"{{choice: [...]}}, got {value!r}",
            key=where,
            source=source,
        )
    kind, args = next(iter(value.items()))
    if kind == "choice":
        return kind, _list(args, where, source)
    ok = (
        isinstance(args, list)
        and len(args) == 2
        and all(isinstance(a, (int, float)) and not isinstance(a, bool) and math.isfinite(a) for a in args)
    )
    if ok and kind in ("uniform", "loguniform"):
        ok = args[0] <= args[1] and (kind == "uniform" or args[0] > 0)
    if ok and kind == "normal":
        ok = args[1] >= 0
    if not ok:
        need = {
            "uniform": "[lo, hi] with lo <= hi",
            "loguniform": "[lo, hi] with 0 < lo <= hi",
            "normal": "[mu, sd] with sd >= 0",
        }[kind]
        raise ConfigError(f"{kind}: expected {need}, got {args!r}", key=where, source=source)
    return kind, [float(a) for a in args]


def _samples(samples: Any, source: str) -> tuple[int, int | None, dict[str, tuple[str, list[Any]]]]:
    if samples is None:
        return 1, None, {}
    if not isinstance(samples, dict):
        raise ConfigError(
            f"expected a mapping with n, seed and distributions, got {samples!r}", key="samples", source=source
        )
    n = samples.get("n", 1)
    if not isinstance(n, int) or isinstance(n, bool) or not 1 <= n <= MAX_RUNS:
        raise ConfigError(f"expected an integer from 1 to {MAX_RUNS}, got {n!r}", key="samples.n", source=source)
    seed = samples.get("seed")
    if seed is not None and (not isinstance(seed, int) or isinstance(seed, bool) or seed < 0):
        raise ConfigError(f"expected a non-negative integer, got {seed!r}", key="samples.seed", source=source)
    dists = {}
    for key, value in samples.items():
        if key in ("n", "seed"):
            continue
        parse_key(key, f"samples.{key}", source)
        if key == "base":
            raise ConfigError("whole configs can be swept in grid, not sampled", key="samples.base", source=source)
        dists[key] = _distribution(key, value, source)
    return n, seed, dists


def check_spec(raw: Mapping[str, Any], source: str = "<spec>", folder: Path | None = None) -> Spec:
    """Check a raw spec mapping and return a :class:`Spec`.

    Raises
    ------
    ConfigError
        One line naming ``source``, the key and what was expected; also when the sweep would have
        no run or more than :data:`MAX_RUNS` runs, or a key is both swept and sampled.
    """
    if not isinstance(raw, dict):
        raise ConfigError(f"expected a mapping at the top level, got {type(raw).__name__}", source=source)
    count_nodes(raw)
    own = {k: v for k, v in raw.items() if k != "bases"}  # bases: configs read back from sweep.yaml
    if text_size(own) > MAX_SPEC_CHARS:
        raise ConfigError(
            f"the spec holds more than {MAX_SPEC_CHARS} characters of text; a sweep spec is small", source=source
        )
    for k in raw:
        if k not in SPEC_KEYS:
            raise ConfigError(f"unknown key; expected one of {', '.join(SPEC_KEYS)}", key=str(k), source=source)
    base = raw.get("base")
    if base is not None and not isinstance(base, (str, dict)):
        raise ConfigError(
            f"expected a config path, a packaged name or a mapping, got {base!r}", key="base", source=source
        )
    overrides = raw.get("overrides") or []
    if not isinstance(overrides, list) or not all(isinstance(o, str) for o in overrides):
        raise ConfigError(f"expected a list of KEY=VALUE strings, got {overrides!r}", key="overrides", source=source)
    for o in overrides:
        try:
            parse_override(o)
        except ConfigError as exc:
            raise ConfigError(exc.message, key="overrides", source=source) from None
    axes = _axes(raw.get("grid"), source)
    n, sample_seed, dists = _samples(raw.get("samples"), source)
    seed = raw.get("seed", sample_seed if sample_seed is not None else 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise ConfigError(f"expected a non-negative integer, got {seed!r}", key="seed", source=source)
    if sample_seed is not None and "seed" in raw and raw["seed"] != sample_seed:
        raise ConfigError(
            f"seed {raw['seed']!r} and samples.seed {sample_seed!r} differ; give one", key="seed", source=source
        )
    keys = [k for a in axes for k in a.keys] + list(dists)
    dup = next((k for i, k in enumerate(keys) if k in keys[:i]), None)
    if dup is not None:
        raise ConfigError("swept twice (a key is in at most one grid list or distribution)", key=dup, source=source)
    per_run = raw.get("per_run_folders", False)
    if not isinstance(per_run, bool):
        raise ConfigError(f"expected true or false, got {per_run!r}", key="per_run_folders", source=source)
    rank_by = raw.get("rank_by", DEFAULT_RANK_BY)
    if not isinstance(rank_by, str):
        raise ConfigError(
            f"expected a metric column like rms_error_tail.1, got {rank_by!r}", key="rank_by", source=source
        )
    bases = raw.get("bases") or {}
    if not isinstance(bases, dict) or not all(isinstance(k, str) and isinstance(v, dict) for k, v in bases.items()):
        raise ConfigError("expected a mapping of config reference to config mapping", key="bases", source=source)
    spec = Spec(
        source,
        base,
        list(overrides),
        axes,
        n,
        seed,
        dists,
        per_run,
        rank_by,
        str(raw.get("description") or ""),
        folder or Path.cwd(),
        dict(bases),
    )
    if spec.n_runs > MAX_RUNS:
        raise ConfigError(
            f"{spec.grid_points} grid points × {spec.n} samples = {spec.n_runs} runs; at most {MAX_RUNS} are allowed",
            key="grid",
            source=source,
        )
    return spec


def set_spec_key(raw: dict[str, Any], text: str) -> bool:
    """Apply one ``--set`` meant for the spec (``grid.*``, ``samples.*``, ``seed``, ...); False if it is not."""
    key, eq, _ = text.partition("=")
    head = key.split(".", 1)[0]
    if head not in ("grid", "samples", "seed", "per_run_folders", "rank_by") or not eq:
        return False
    _, parsed = parse_override(text)
    if head in ("grid", "samples") and "." in key:
        node = raw.setdefault(head, {}) or {}
        raw[head] = node
        node[key.split(".", 1)[1]] = parsed  # dotted keys inside grid/samples are single entries
    else:
        raw[key] = parsed
    return True
