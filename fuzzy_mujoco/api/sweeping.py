"""``fm.sweep``: run a sweep spec, typed like :func:`fuzzy_mujoco.run`, and get a :class:`SweepResult`.

>>> import fuzzy_mujoco as fm
>>> res = fm.sweep("studies/gain_sensitivity", overrides=["sim.duration=5"], workers=2)  # doctest: +SKIP
>>> res.best()["rms_error_tail.1"], len(res.failed()), res.to_pandas().shape           # doctest: +SKIP

Like Ray Tune's ``ResultGrid``: the rows of the runs, the best by a metric, the runs that did not
complete, and the table as a DataFrame. ``fm.load_sweep(folder)`` still returns the DataFrame alone;
``SweepResult.load(folder)`` reads a finished sweep folder back as a result.
"""

from __future__ import annotations

import math
from collections.abc import Iterator, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from fuzzy_mujoco.api.configs import OverridesLike, override_strings
from fuzzy_mujoco.errors import FuzzyMujocoError

SpecLike = str | Path | Mapping[str, Any] | None
"""A spec YAML path, a packaged study name (``studies/timestep``), a spec mapping; None with ``resume``."""


@dataclass(repr=False)
class SweepResult:
    """A finished (or stopped) sweep: its folder, how its runs ended, and its table.

    Attributes
    ----------
    folder
        The sweep folder (``sweep.yaml``, ``results.csv``).
    rows
        One dict per run (parsed cells: numbers as numbers), in run order.
    rank_by
        The spec's default metric for :meth:`best` (``rms_error_tail.1`` unless the spec says otherwise).
    n_runs
        Runs the spec holds; more than ``len(rows)`` when the sweep was stopped.
    interrupted
        Whether SIGINT/SIGTERM stopped it (``fm.sweep(resume=folder)`` runs the rest).
    """

    folder: Path
    rows: list[dict[str, Any]] = field(default_factory=list)
    rank_by: str = "rms_error_tail.1"
    n_runs: int = 0
    interrupted: bool = False

    @classmethod
    def load(cls, folder: str | Path) -> SweepResult:
        """A sweep folder read back (its spec's ``rank_by``; ``n_runs`` = the rows present)."""
        import yaml

        from fuzzy_mujoco.study.results import SPEC_NAME, read_table

        folder = Path(folder)
        rows = read_table(folder)
        spec = yaml.safe_load((folder / SPEC_NAME).read_text()) if (folder / SPEC_NAME).is_file() else {}
        rank_by = str((spec or {}).get("rank_by") or "rms_error_tail.1")
        return cls(folder, sorted(rows, key=lambda r: int(r.get("run", 0))), rank_by, len(rows))

    def __repr__(self) -> str:
        counts = ", ".join(f"{v} {k}" for k, v in sorted(self.counts.items())) or "no runs"
        return f"SweepResult({str(self.folder)!r}: {len(self.rows)}/{self.n_runs} runs, {counts})"

    def __len__(self) -> int:
        return len(self.rows)

    def __iter__(self) -> Iterator[dict[str, Any]]:
        return iter(self.rows)

    def __getitem__(self, i: int) -> dict[str, Any]:
        return self.rows[i]

    @property
    def counts(self) -> dict[str, int]:
        """Runs per status (``completed``, ``diverged``, ``failed``, ...)."""
        out: dict[str, int] = {}
        for r in self.rows:
            out[str(r.get("status"))] = out.get(str(r.get("status")), 0) + 1
        return out

    def failed(self) -> list[dict[str, Any]]:
        """The rows of the runs that did not complete (diverged, failed, interrupted), in run order."""
        return [r for r in self.rows if r.get("status") != "completed"]

    def best(self, metric: str | None = None, mode: str = "min") -> dict[str, Any]:
        """The completed run with the smallest (``mode="min"``) or largest ``metric`` (default ``rank_by``).

        Runs that did not complete are left out: their metrics cover only the time they reached.

        Raises
        ------
        FuzzyMujocoError
            If ``metric`` is not a column, ``mode`` is neither ``min`` nor ``max``, or no completed run
            has a finite value.
        """
        metric = metric or self.rank_by
        if mode not in ("min", "max"):
            raise FuzzyMujocoError(f"mode: expected 'min' or 'max', got {mode!r}")
        if self.rows and not any(metric in r for r in self.rows):
            have = ", ".join(k for k in self.rows[0] if k.endswith(".1"))[:200]
            raise FuzzyMujocoError(f"metric={metric!r}: not a column of {self.folder}; metric columns include {have}")
        scored = [
            (float(r[metric]), int(r.get("run", 0)), r)
            for r in self.rows
            if r.get("status") == "completed"
            and isinstance(r.get(metric), (int, float))
            and not isinstance(r.get(metric), bool)
            and math.isfinite(float(r[metric]))
        ]
        if not scored:
            raise FuzzyMujocoError(f"{self.folder}: no completed run has a finite {metric}")
        sign = 1.0 if mode == "min" else -1.0
        return min(scored, key=lambda s: (sign * s[0], s[1]))[2]

    def to_pandas(self) -> Any:
        """The table as a pandas DataFrame, as :func:`fuzzy_mujoco.load_sweep` reads it (needs pandas)."""
        from fuzzy_mujoco.study.results import load_sweep

        return load_sweep(self.folder)


def sweep(
    spec: SpecLike = None,
    overrides: OverridesLike = None,
    *,
    out: str | Path | None = None,
    workers: int | None = None,
    backend: str = "local",
    ray_address: str | None = None,
    resume: str | Path | None = None,
    progress: bool = False,
    local_mode: str | None = None,
) -> SweepResult:
    """Run every grid point × sample of a sweep spec and return its :class:`SweepResult`.

    Parameters
    ----------
    spec
        A spec YAML path, a packaged study (``studies/gain_sensitivity``; :func:`fuzzy_mujoco.list_studies`)
        or a spec mapping (see :mod:`fuzzy_mujoco.study.spec`); None with ``resume``.
    overrides
        As for :func:`fuzzy_mujoco.run`: ``["sim.duration=5"]`` or ``{"sim.duration": 5}`` change the base
        config of every run; ``grid.KEY=[...]``, ``samples.n=N``, ``seed=S`` change the spec.
    out
        The new sweep folder (default ``sweeps/<time>-<spec name>``).
    workers, backend, ray_address, local_mode
        Parallel runs (default: all cores), ``local`` or ``ray``, a Ray cluster, ``process`` or ``thread``.
    resume
        A stopped sweep's folder: run only its missing runs.
    progress
        Draw a progress bar on stderr.

    Raises
    ------
    ConfigError, FuzzyMujocoError
        A bad spec, run, override or option (one line; nothing is written).
    """
    from fuzzy_mujoco.study.driver import run_sweep
    from fuzzy_mujoco.study.results import read_table

    outcome = run_sweep(
        spec,
        sets=override_strings(overrides),
        out=out,
        workers=workers,
        backend=backend,
        ray_address=ray_address,
        resume=resume,
        progress=progress,
        local_mode=local_mode,
    )
    rows = sorted(read_table(outcome.folder), key=lambda r: int(r.get("run", 0)))
    return SweepResult(outcome.folder, rows, outcome.rank_by, outcome.n_runs, outcome.interrupted)
