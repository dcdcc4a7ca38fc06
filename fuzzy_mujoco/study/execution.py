"""Where a sweep's runs execute, as one keyword group: ``workers``, ``backend``, ``ray_address``, ``local_mode``.

:func:`fuzzy_mujoco.study.driver.run_sweep` and :func:`fuzzy_mujoco.study.benchmark_suite.benchmark` take
these four as keywords (``**execution``, typed by :class:`ExecutionOptions`) and check them once, here, as
an :class:`Execution`, so neither lists them in its own signature and a new one is added in one place.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import asdict, dataclass, fields
from typing import Any, TypedDict

from fuzzy_mujoco.errors import FuzzyMujocoError

BACKENDS = ("local", "ray")


class ExecutionOptions(TypedDict, total=False):
    """The keywords of :class:`Execution` (for ``**execution: Unpack[ExecutionOptions]``)."""

    workers: int | None
    backend: str
    ray_address: str | None
    local_mode: str | None


@dataclass(frozen=True)
class Execution:
    """Where the runs go; checked when made (one-line :class:`FuzzyMujocoError` naming the flag).

    Attributes
    ----------
    workers
        Parallel runs (None: every core, :func:`fuzzy_mujoco.study.backends.default_workers`).
    backend
        ``local`` (processes or threads here) or ``ray`` (a Ray cluster).
    ray_address
        The Ray cluster's address (None: a local Ray).
    local_mode
        ``process`` or ``thread`` for the local backend (None: its default).
    """

    workers: int | None = None
    backend: str = "local"
    ray_address: str | None = None
    local_mode: str | None = None

    def __post_init__(self) -> None:
        if self.backend not in BACKENDS:
            raise FuzzyMujocoError(f"--backend: expected one of {', '.join(BACKENDS)}, got {self.backend!r}")
        w = self.workers
        if w is not None and (isinstance(w, bool) or not isinstance(w, int) or w < 1):
            raise FuzzyMujocoError(f"--workers: expected an integer >= 1, got {w!r}")

    @classmethod
    def of(cls, options: Mapping[str, Any], caller: str) -> Execution:
        """The :class:`Execution` of a caller's ``**execution`` keywords; TypeError for an unknown one."""
        known = {f.name for f in fields(cls)}
        for name in options:
            if name not in known:
                raise TypeError(f"{caller}() got an unexpected keyword argument {name!r}")
        return cls(**options)

    def options(self) -> ExecutionOptions:
        """The keywords again, to pass on (``run_sweep(spec, **execution.options())``)."""
        return ExecutionOptions(**asdict(self))  # type: ignore[typeddict-item]
