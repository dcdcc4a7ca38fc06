"""The benchmark: the standard suite and robustness margins for the built-ins and any controller.

:func:`benchmark` (``fm.benchmark``, ``fuzzy-mujoco benchmark``) takes the condition library
(:mod:`fuzzy_mujoco.study.conditions`), its built-in controllers and any extra registered controller
(a plugin included), and for every controller not yet in the cache:

1. the *suite*: every condition × every seed (one run each);
2. the *margins*: per axis of the library, the largest value (encoder bits: the fewest) at which at least
   ``seeds.pass`` of the seeds track, by bisection: both ends first, then the geometric midpoint (the
   integer one for bits; on the fine physics grid for timing axes) until ``hi/lo <= 1.05`` or the two
   values are one grid step apart. All controllers' bisections advance together, one sweep per round.

Every run goes through the sweep machinery (:func:`fuzzy_mujoco.study.driver.run_sweep` over a spec whose
``bases`` are the runs' configs), so workers, Ray and determinism are the sweep's. A controller's results
are cached under a key that hashes the library's text, the controller's entry and overrides, the source
of its class and the package version: scoring a new plugin runs only the plugin.
"""

from __future__ import annotations

import ast
import hashlib
import inspect
import json
import time
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any, Unpack

from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError
from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.study.benchmark_margins import Margin, decided, next_value, record
from fuzzy_mujoco.study.conditions import Library, load_library, run_config
from fuzzy_mujoco.study.execution import Execution, ExecutionOptions

DEFAULT_CACHE = Path("sweeps") / "benchmark-cache"


# ---- controllers, keys, cache -----------------------------------------------------------------------------


def entries(lib: Library, extra: Sequence[str] = (), sets: Sequence[str] = (), builtins: bool = True) -> list[dict]:
    """The controller entries: the library's built-ins, then each ``extra`` registered controller type.

    ``sets`` are ``NAME:KEY=VALUE`` strings; each goes to the entry called NAME (its ``sets``).
    """
    from fuzzy_mujoco.controllers.controller import available_controllers

    out = [dict(e, sets=[]) for e in lib.controllers] if builtins else []
    names = {e["name"] for e in out}
    for name in extra:
        if name in names:
            continue
        if name not in available_controllers():
            known = ", ".join(available_controllers())
            raise ConfigError(f"no registered controller {name!r}; expected one of {known}", key="--controller")
        out.append({"name": name, "label": name, "controller": {"type": name}, "sets": []})
        names.add(name)
    by_name = {e["name"]: e for e in out}
    for text in sets:
        name, colon, rest = text.partition(":")
        if not colon or "=" not in rest:
            raise ConfigError(f"expected NAME:KEY=VALUE, got {text!r}", key="--set")
        if name not in by_name:
            raise ConfigError(
                f"no controller {name!r} in this benchmark; expected one of {', '.join(by_name)}", key="--set"
            )
        by_name[name]["sets"].append(rest)
    return out


def _class_digest(entry: Mapping[str, Any], lib: Library) -> str:
    """sha256 of the code of the module defining the entry's controller class, docstrings and comments left
    out (its AST), so editing the documentation does not throw away cached results but a change of code does."""
    from fuzzy_mujoco.controllers.controller import get_controller_class
    from fuzzy_mujoco.study.conditions import controller_section

    kind = controller_section(entry, "arm")[0].get("type", "direct")
    try:
        tree = ast.parse(inspect.getsource(inspect.getmodule(get_controller_class(kind))))  # type: ignore[arg-type]
    except (OSError, TypeError, SyntaxError):
        return hashlib.sha256(kind.encode("utf-8")).hexdigest()
    for node in ast.walk(tree):
        body = getattr(node, "body", None)
        first = body[0] if isinstance(body, list) and body else None
        if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
            body[0] = ast.Pass()  # type: ignore[index]
    return hashlib.sha256(ast.dump(tree).encode("utf-8")).hexdigest()


def entry_key(lib: Library, entry: Mapping[str, Any]) -> str:
    """The cache key of a controller's results: library text, entry, overrides, class source, version."""
    from fuzzy_mujoco import __version__
    from fuzzy_mujoco.study.conditions import controller_section

    tasks = sorted({str((c.get("facts") or {}).get("task", "arm")) for c in lib.conditions} | {"arm"})
    sections = [controller_section(entry, t) for t in tasks]  # what a config reference holds, not its name
    blob = json.dumps(
        [
            lib.digest,
            {k: entry[k] for k in sorted(entry) if k != "label"},
            sections,
            _class_digest(entry, lib),
            __version__,
        ],
        sort_keys=True,
        default=repr,
    )
    return hashlib.sha256(blob.encode("utf-8")).hexdigest()


def cache_path(cache: Path, entry: Mapping[str, Any], key: str) -> Path:
    return cache / f"{entry['name']}-{key[:16]}.json"


def load_cached(cache: Path, entry: Mapping[str, Any], key: str) -> dict[str, Any] | None:
    path = cache_path(cache, entry, key)
    if not path.is_file():
        return None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError):
        return None
    return data if isinstance(data, dict) and data.get("key") == key else None


# ---- running batches through the sweep machinery ---------------------------------------------------------


def _record_of(row: Mapping[str, str]) -> dict[str, Any]:
    """The benchmark's record of a sweep row: status, verdict, worst-output tail RMS, peak |u|, window."""

    def nums(prefix: str) -> list[float]:
        out = []
        for k in sorted(row):
            if k.startswith(prefix) and k[len(prefix) :].isdigit() and row[k] not in ("", None):
                out.append(float(row[k]))
        return out

    tail = nums("rms_error_tail.")
    peak = nums("max_abs_torque_after_first_step.")
    return {
        "status": row.get("status", ""),
        "tracks": row.get("status") == "completed" and row.get("tracking") == "true",
        "e_tail": max(tail) if tail and row.get("status") == "completed" else None,
        "u_peak": max(peak) if peak and row.get("status") == "completed" else None,
        "t_end": float(row["t_end"]) if row.get("t_end") else None,
        "tail_window": row.get("tail_window", ""),
        "message": row.get("message", ""),
    }


def run_batch(lib: Library, jobs: list[dict[str, Any]], folder: Path, opts: Mapping[str, Any]) -> list[dict[str, Any]]:
    """Run ``jobs`` (each: entry, facts, seed, tag) as one sweep in ``folder``; their records, in order."""
    from fuzzy_mujoco.study.driver import run_sweep
    from fuzzy_mujoco.study.results import read_rows

    bases, names = {}, []
    for i, job in enumerate(jobs):
        name = f"{i:06d}|{job['tag']}"
        bases[name] = run_config(lib, job["entry"], job["facts"], job["seed"], job["entry"].get("sets", ()))
        names.append(name)
    spec = {
        "description": f"benchmark batch of {len(jobs)} runs ({folder.name})",
        "bases": bases,
        "grid": {"zip": {"base": names, "sim.seed": [bases[n]["sim"]["seed"] for n in names]}},
    }
    where: Execution = opts.get("execution") or Execution()
    outcome = run_sweep(spec, out=folder, progress=bool(opts.get("progress")), **where.options())
    if outcome.interrupted:
        raise FuzzyMujocoError(f"benchmark stopped; the finished runs are in {outcome.folder}")
    _, rows = read_rows(outcome.folder / "results.csv")
    by_base = {r["base"]: r for r in rows}
    out = []
    for name, job in zip(names, jobs):
        rec = _record_of(by_base.get(name, {"status": "missing"}))
        out.append({**{k: v for k, v in job.items() if k != "entry"}, "controller": job["entry"]["name"], **rec})
    return out


def _suite_jobs(lib: Library, entry: dict[str, Any]) -> list[dict[str, Any]]:
    return [
        {
            "entry": entry,
            "facts": dict(c.get("facts") or {}),
            "seed": s,
            "condition": c["name"],
            "tag": f"{entry['name']}|{c['name']}|{s}",
        }
        for c in lib.conditions
        for s in range(lib.n_seeds)
    ]


def _margins(lib: Library, todo: list[dict[str, Any]], out: Path, opts: Mapping[str, Any], log: Any) -> dict[str, Any]:
    """Bisect every axis of every entry in ``todo`` together; {entry name: (margin rows, evaluation records)}.

    A value first runs ``seeds.pass`` seeds; the remaining ones run only when those leave it undecided
    (with 4 of 5: when exactly 3 of the first 4 track), so the verdict is the one all n seeds would give.
    """
    bis = {(e["name"], a["name"]): (e, Margin(e["name"], a)) for e in todo for a in lib.axes}
    pending: dict[tuple[str, str], tuple[float, list[bool]]] = {}  # a value under way and its seeds' verdicts
    evals: dict[str, list[dict[str, Any]]] = {e["name"]: [] for e in todo}
    n, passing = lib.n_seeds, lib.passing
    rnd = 0
    while True:
        jobs = []
        for (name, axis), (entry, m) in bis.items():
            if (name, axis) in pending:
                v, seen = pending[(name, axis)]
                seeds = range(len(seen), n)
            else:
                nv = next_value(m, lib)
                if nv is None:
                    m.done = True
                    continue
                v, seeds = nv, range(min(passing, n))
                pending[(name, axis)] = (v, [])
            for s in seeds:
                tag = f"{name}|{axis}={v!r}|{s}"
                jobs.append({"entry": entry, "facts": {axis: v}, "seed": s, "axis": axis, "value": v, "tag": tag})
        if not jobs:
            break
        log(f"margins, round {rnd}: {len(jobs)} runs")
        for r in run_batch(lib, jobs, out / f"margins-{rnd:02d}", opts):
            pending[(r["controller"], r["axis"])][1].append(bool(r["tracks"]))
            evals[r["controller"]].append(r)
        for key, (v, seen) in list(pending.items()):
            verdict = decided(sum(seen), len(seen), n, passing)
            if verdict is not None or len(seen) >= n:
                record(bis[key][1], v, sum(seen), len(seen), passing)
                del pending[key]
        rnd += 1
    return {name: ([m.to_row() for (n2, _), (_, m) in bis.items() if n2 == name], evals[name]) for name in evals}


def benchmark(
    controllers: Sequence[str] = (),
    *,
    sets: Sequence[str] = (),
    out: str | Path = "benchmark",
    library: str | Path | None = None,
    cache: str | Path | None = DEFAULT_CACHE,
    builtins: bool = True,
    progress: bool = False,
    figures: bool = True,
    log: Any = None,
    **execution: Unpack[ExecutionOptions],
) -> Any:
    """Run (or reuse) the benchmark for the built-ins and ``controllers``; write the report folder ``out``.

    Parameters
    ----------
    controllers
        Extra registered controller types (plugins included), each scored like a built-in.
    sets
        ``NAME:KEY=VALUE`` overrides of one controller's ``controller.*`` (or ``sim.timestep``).
    out
        The report folder: results.csv, margins.csv, margin_runs.csv, report.md, figures, sweeps/.
    library
        A condition library YAML (default: the packaged ``benchmark/conditions.yaml``).
    cache
        Where controllers' results are kept by key (None: no cache).
    builtins
        False: score only ``controllers``.
    progress
        Draw each sweep's progress bar on stderr.
    figures
        Draw the report's figures (the ``plot`` extra).
    log
        Called with one line per stage (``suite: ...``, ``margins, round k: ...``); default: silent.
    **execution
        ``workers``, ``backend``, ``ray_address``, ``local_mode``: where the runs go, as for
        :func:`fuzzy_mujoco.study.driver.run_sweep` (:class:`~fuzzy_mujoco.study.execution.Execution`).

    Returns
    -------
    BenchmarkReport
        The tables, the folder and what was run or reused.
    """
    from fuzzy_mujoco.study.benchmark_figures import write_report
    from fuzzy_mujoco.study.benchmark_report import BenchmarkReport

    where = Execution.of(execution, "benchmark")
    log = log or (lambda text: None)
    t0 = time.perf_counter()
    lib = load_library(library)
    ents = entries(lib, controllers, sets, builtins)
    if not ents:
        raise ConfigError("nothing to score: no built-ins and no --controller", key="--controller")
    folder = Path(out)
    if folder.exists() and any(folder.iterdir()):
        raise FuzzyMujocoError(f"{folder}: exists and is not empty; give a new --out")
    cache_dir = Path(cache) if cache is not None else None
    keys = {e["name"]: entry_key(lib, e) for e in ents}
    results: dict[str, dict[str, Any]] = {}
    for e in ents:
        hit = load_cached(cache_dir, e, keys[e["name"]]) if cache_dir is not None else None
        if hit is not None:
            results[e["name"]] = dict(hit, cached=True)
    todo = [e for e in ents if e["name"] not in results]
    opts = {"execution": where, "progress": progress}
    sweeps = folder / "sweeps"
    if todo:
        log(f"suite: {len(todo)} controller(s) × {len(lib.conditions)} conditions × {lib.n_seeds} seeds")
        suite = run_batch(lib, [j for e in todo for j in _suite_jobs(lib, e)], sweeps / "suite", opts)
        margins = _margins(lib, todo, sweeps, opts, log)
        for e in todo:
            data = {
                "key": keys[e["name"]],
                "entry": e,
                "suite": [r for r in suite if r["controller"] == e["name"]],
                "margins": margins[e["name"]][0],
                "margin_runs": margins[e["name"]][1],
            }
            if cache_dir is not None:
                cache_dir.mkdir(parents=True, exist_ok=True)
                atomic_write_bytes(cache_path(cache_dir, e, keys[e["name"]]), json.dumps(data).encode("utf-8"))
            results[e["name"]] = dict(data, cached=False)
    folder.mkdir(parents=True, exist_ok=True)
    report = BenchmarkReport(lib, [results[e["name"]] for e in ents], folder, time.perf_counter() - t0)
    write_report(report, figures=figures)
    return report


__all__ = ["Margin", "benchmark", "decided", "entries", "entry_key", "next_value", "record"]
