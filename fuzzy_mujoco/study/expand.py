"""From a spec to its runs: run index → swept values → resolved config, lazily and deterministically.

Runs are numbered ``run = point · n + sample`` with the grid points in Cartesian order (the last grid
axis fastest, a zip block one axis) and the ``n`` samples innermost, so a grid of 6 points with
``n: 10`` gives runs 0-59 and run 17 is sample 7 of point 1.

Random draws (:meth:`Plan.values`): key ``k`` of sample ``s`` is drawn from
``numpy.random.SeedSequence([seed, s, crc32(k)])``. It depends only on the seed, the sample index and
the key: every grid point sees the same ``n`` samples (common random numbers, so a difference between
two controllers is not sampling noise), adding a key or a grid value leaves the other draws alone, and
no draw depends on workers, backend or order. The random streams inside a run start from
``sim.seed`` = the first word of ``SeedSequence([seed, run])`` (:func:`run_seed`).
Nothing is held per run: a run's values and config are recomputed from its index when needed.
"""

from __future__ import annotations

import copy
import math
import zlib
from collections.abc import Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np

from fuzzy_mujoco.config.loader import (
    parse_override,
    read_yaml,
    resolve_config,
    resolve_plan,
)
from fuzzy_mujoco.config.section_memo import plain_copy
from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError
from fuzzy_mujoco.sim.run_plan import RunPlan
from fuzzy_mujoco.study.spec import Spec, parse_key

KEEP_RESOLVED = 5000  # run plans validate() keeps for the runs (≈10 kB each, a reference.file's table more)
VALUES_KEPT = 64  # runs whose swept values values() keeps (each asked for a few times in a row)
MAX_SHAPES = 16  # kinds of run (controller type, plant type) validate() notes for --resume's header check


def run_seed(seed: int, run: int) -> int:
    """``sim.seed`` of run ``run``: the first 32-bit word of ``SeedSequence([seed, run])``."""
    return int(np.random.SeedSequence([seed, run]).generate_state(1, dtype=np.uint32)[0])


def draw(kind: str, args: list[Any], seed: int, sample: int, key: str) -> Any:
    """One draw of ``kind`` (uniform, normal, loguniform, choice) for sample ``sample`` of key ``key``."""
    rng = np.random.default_rng(np.random.SeedSequence([seed, sample, zlib.crc32(key.encode())]))
    if kind == "uniform":
        return float(rng.uniform(args[0], args[1]))
    if kind == "normal":
        return float(rng.normal(args[0], args[1]))
    if kind == "loguniform":
        return float(math.exp(rng.uniform(math.log(args[0]), math.log(args[1]))))
    return copy.deepcopy(args[int(rng.integers(len(args)))])


def config_tree(ref: Any, folder: Path, where: str, source: str) -> dict[str, Any]:
    """The raw config mapping a ``base`` reference names: a mapping, a YAML path, or a packaged name."""
    if isinstance(ref, dict):
        return copy.deepcopy(ref)
    if not isinstance(ref, str):
        raise ConfigError(
            f"expected a config path, a packaged name or a mapping, got {ref!r}", key=where, source=source
        )
    from fuzzy_mujoco.io.resources import config_path

    for cand in (folder / ref, Path(ref)):
        if cand.is_file():
            return read_yaml(cand)
    name = ref if ref.endswith((".yaml", ".yml")) else ref + ".yaml"
    try:
        return read_yaml(config_path(name))
    except FuzzyMujocoError:
        raise ConfigError(
            f"no config file or packaged config {ref!r} (packaged names look like paper/ex1_controller1)",
            key=where,
            source=source,
        ) from None


def _set_path(tree: dict[str, Any], path: list[str | int], value: Any, resolved: Mapping[str, Any], key: str) -> None:
    """Set ``path`` (dotted parts and list indices) in the raw tree; a list not in it is copied from ``resolved``."""
    node: Any = tree
    full: Any = resolved
    for i, part in enumerate(path[:-1]):
        full = full[part] if isinstance(full, (dict, list)) and _has(full, part) else None  # type: ignore[index]
        nxt = path[i + 1]
        if isinstance(part, int):
            child = node[part]
        else:
            child = node.get(part)
            if isinstance(nxt, int) and not isinstance(child, list):
                child = copy.deepcopy(full) if isinstance(full, list) else child  # e.g. x0 from the plant's default
                node[part] = child
            elif child is None:
                child = node[part] = {}
        if isinstance(nxt, int) and not (isinstance(child, list) and nxt < len(child)):
            raise ConfigError(f"index {nxt} is out of range of {child!r}", key=key)
        if not isinstance(nxt, int) and not isinstance(child, dict):
            raise ConfigError(f"cannot set a key below {child!r}", key=key)
        node = child
    node[path[-1]] = copy.deepcopy(value)


def _own_path(tree: dict[str, Any], path: list[str | int]) -> None:
    """Replace each mapping or list on the way to ``path``'s last part by a shallow copy of it (in place),
    so :func:`_set_path` changes this tree only; stops where the way ends (``_set_path`` reports that)."""
    node: Any = tree
    for part in path[:-1]:
        if type(node) is dict and isinstance(part, str):
            child = node.get(part)
        elif type(node) is list and type(part) is int and 0 <= part < len(node):
            child = node[part]
        else:
            return
        if type(child) is dict:
            child = node[part] = dict(child)
        elif type(child) is list:
            child = node[part] = list(child)
        else:
            return
        node = child


def shares_parts(tree: Any) -> bool:
    """Whether one mapping or list appears twice in ``tree`` (a YAML anchor and its alias)."""
    seen: set[int] = set()
    stack = [tree]
    while stack:
        v = stack.pop()
        if isinstance(v, (dict, list)):
            if id(v) in seen:
                return True
            seen.add(id(v))
            stack.extend(v.values() if isinstance(v, dict) else v)
    return False


def _has(node: Any, part: str | int) -> bool:
    return part in node if isinstance(node, dict) else isinstance(part, int) and part < len(node)


class Plan:
    """The runs of a spec: their swept values and resolved configs, computed from the run index."""

    def __init__(self, spec: Spec):
        self.spec = spec
        self._paths = {k: parse_key(k, k, spec.source) for k in spec.swept_keys if k != "base"}
        self._bases: dict[str, tuple[dict[str, Any], dict[str, Any]]] = {}
        self._shared: dict[str, bool] = {}  # whether a base's tree holds one mapping or list in two places
        refs = next((a.values[a.keys.index("base")] for a in spec.axes if "base" in a.keys), [spec.base])
        for ref in refs:
            self._base(ref)
        self._cache: dict[int, RunPlan] = {}
        self._values: dict[int, dict[str, Any]] = {}
        self._kept_values: dict[int, dict[str, Any]] = {}  # the swept values of the runs whose plans are kept
        self.shapes: dict[str, int] = {}  # (controller type, plant type) → its first run, from validate()

    def __getstate__(self) -> dict[str, Any]:
        # resolved configs kept by validate() stay in this process (and in forked workers); Ray and
        # spawned workers resolve again from the index
        state = dict(self.__dict__)
        state["_cache"] = {}
        state["_values"] = {}
        state["_kept_values"] = {}
        return state

    def _base(self, ref: Any) -> tuple[dict[str, Any], dict[str, Any]]:
        """(raw tree with the spec's overrides, its resolution) of one base reference, cached."""
        tag = repr(ref)
        if tag not in self._bases:
            where = "base"
            if isinstance(ref, str) and ref in self.spec.bases:
                raw = copy.deepcopy(self.spec.bases[ref])
            else:
                raw = config_tree(ref, self.spec.folder, where, self.spec.source) if ref is not None else {}
            if isinstance(ref, str):
                self.spec.bases.setdefault(ref, copy.deepcopy(raw))  # sweep.yaml keeps what was read
            label = f"{self.spec.source}: base {ref}" if isinstance(ref, str) else f"{self.spec.source}: base"
            for text in self.spec.overrides:
                parts, value = parse_override(text)
                try:
                    _set_path(raw, list(parts), value, {}, ".".join(parts))
                except ConfigError as exc:  # e.g. a key below a number: name the spec, as resolve_config does
                    raise ConfigError(exc.message, key=exc.key, source=label) from None
            resolved = resolve_config(raw, source=label, base_dir=self.spec.folder)
            self._bases[tag] = (raw, resolved)
            self._shared[tag] = shares_parts(raw)
        return self._bases[tag]

    def __len__(self) -> int:
        return self.spec.n_runs

    def values(self, run: int) -> dict[str, Any]:
        """The swept values of run ``run``: each grid key's value and each sampled key's draw.

        A run asks for its values a few times (its row, its config, whether it records series): the
        last few runs' values are kept (the draws are pure in the seed, the sample and the key), and those
        of the runs whose plans :meth:`validate` keeps, until the plan is handed out."""
        kept = self._values.get(run)
        if kept is None:
            kept = self._kept_values.get(run)
            if kept is None:
                kept = self._values_of(run)
            if len(self._values) >= VALUES_KEPT:
                self._values.clear()
            self._values[run] = kept
        return {k: copy.deepcopy(v) if isinstance(v, (dict, list)) else v for k, v in kept.items()}

    def _values_of(self, run: int) -> dict[str, Any]:
        if not 0 <= run < len(self):
            raise IndexError(run)
        point, sample = divmod(run, self.spec.n)
        out: dict[str, Any] = {}
        for axis in reversed(self.spec.axes):  # last axis fastest
            point, j = divmod(point, len(axis))
            for k, vals in zip(axis.keys, axis.values):
                out[k] = vals[j]
        out = {k: out[k] for a in self.spec.axes for k in a.keys}  # back to spec order
        for key, (kind, args) in self.spec.distributions.items():
            out[key] = draw(kind, args, self.spec.seed, sample, key)
        return out

    def raw_config(self, run: int, values: Mapping[str, Any] | None = None) -> dict[str, Any]:
        """The raw config tree of run ``run`` (base, overrides, swept values, ``sim.seed``).

        Only the mappings and lists on the way to a swept key are copied; the rest is shared with the
        base's tree, so copy it before changing it (:func:`~fuzzy_mujoco.config.loader.resolve_plan`
        does). A base that shares a part between two places (YAML anchors) is copied whole, as before,
        so a swept value set in the shared part reaches both places."""
        values = self.values(run) if values is None else values
        ref = values.get("base", self.spec.base)
        raw, resolved = self._base(ref)
        whole = self._shared.get(repr(ref), True)
        raw = plain_copy(raw) if whole else dict(raw)
        for key, value in values.items():
            if key != "base":
                if not whole:
                    _own_path(raw, self._paths[key])
                _set_path(raw, self._paths[key], value, resolved, key)
        if "sim.seed" not in values:
            if not whole:
                _own_path(raw, ["sim", "seed"])
            raw.setdefault("sim", {})["seed"] = run_seed(self.spec.seed, run)
        return raw

    def config(self, run: int) -> dict[str, Any]:
        """The resolved config of run ``run``; ConfigError naming the run and the key if it is invalid."""
        return self.run_plan(run).cfg

    def run_plan(self, run: int, keep: bool = False) -> RunPlan:
        """The :class:`~fuzzy_mujoco.sim.run_plan.RunPlan` of run ``run`` (its stages built once, while it is
        validated); ConfigError naming the run and the key if it is invalid.

        A plan kept by :meth:`validate` is handed out once; ``keep=True`` leaves it kept (the driver's probe
        of a run, so the worker that runs it later does not build it again)."""
        cached = self._cache.get(run) if keep else self._cache.pop(run, None)
        if cached is not None:
            if not keep:
                self._kept_values.pop(run, None)
            return cached
        source = f"{self.spec.source}: run {run}"
        try:
            return resolve_plan(self.raw_config(run), source=source, base_dir=self.spec.folder)
        except ConfigError as exc:
            raise ConfigError(exc.message, key=exc.key, source=source) from None

    def validate(self, runs: Iterator[int] | None = None, keep: int = KEEP_RESOLVED) -> int:
        """Resolve every run's config (or those of ``runs``); the first bad one raises. Returns the count.

        The first ``keep`` plans are kept for :meth:`run_plan` (each is handed out once), so a small sweep
        resolves each run once, not twice; a large one keeps memory flat.
        """
        count = 0
        for run in range(len(self)) if runs is None else runs:
            rp = self.run_plan(run)
            if len(self.shapes) < MAX_SHAPES:
                self.shapes.setdefault(f"{rp.controller_type}/{rp.plant_type}", run)
            if count < keep:
                self._cache[run] = rp
                if run in self._values:  # the values its config was made of: the worker asks for them again
                    self._kept_values[run] = self._values[run]
            count += 1
        return count

    def asks_series(self, run: int) -> bool:
        """Whether run ``run``'s config sets ``output.timeseries`` to something other than off."""
        values = self.values(run)
        if "output.timeseries" in values:
            return values["output.timeseries"] not in (None, "off", False)
        raw, _ = self._base(values.get("base", self.spec.base))
        return (raw.get("output") or {}).get("timeseries") not in (None, "off", False)
