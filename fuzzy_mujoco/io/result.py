"""What a run produced: :class:`RunResult`, the object :func:`fuzzy_mujoco.run` returns."""

from __future__ import annotations

from collections.abc import MutableMapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError

if TYPE_CHECKING:  # pandas is an optional extra
    import pandas


@dataclass
class RunResult:
    """What a run produced: status, message, the time series, the metrics and the resolved config.

    Attributes
    ----------
    status
        ``"completed"``, ``"diverged"`` or ``"interrupted"``.
    message
        Why a run ended early (empty when it completed).
    series
        One row per recorded step (``output.timeseries``: every step, every K-th, or none): ``t`` (s), ``e``,
        ``e_dot``, ``S``, ``y``, ``yd``, ``u``, ``d``, ``x`` and the controller's diagnostics (``theta_norm``,
        ``zeta``, ``N``, ...), each of shape (n_rows, width). A run from the engine holds them on disk
        (:class:`fuzzy_mujoco.io.series_store.DiskSeries`) and reads each from its file when first used.
    metrics
        The figures of :func:`fuzzy_mujoco.io.metrics.compute_metrics` (with ``tail_window`` and the
        ``tracking`` verdict at the config's tolerance) plus ``engine``, the plant's sign report, ...
    wall_time
        Wall time of the stepping loop (s).
    extra
        Engine details (``engine``, ``timing``); not saved.
    config
        The resolved config the run used (every run finished by the engine carries it).
    run_dir
        The run folder it was saved to, if any.
    """

    status: str
    message: str
    series: MutableMapping[str, np.ndarray]
    metrics: dict[str, Any]
    wall_time: float = 0.0
    extra: dict[str, Any] = field(default_factory=dict)
    config: dict[str, Any] | None = None
    run_dir: Path | None = None

    def save(self, path: str | Path) -> Path:
        """Write the run folder the CLI writes: ``config.yaml``, ``metrics.json``, ``timeseries.npz``.

        Parameters
        ----------
        path
            A folder that must not exist yet (runs are never overwritten).

        Returns
        -------
        Path
            The folder written.

        Raises
        ------
        FuzzyMujocoError
            If ``path`` exists, cannot be created, or the result carries no config.
        """
        from fuzzy_mujoco.io.run_folder import save_run

        self.run_dir = save_run(path, self)
        return self.run_dir

    def plot(self, out: str | Path | None = None) -> list[Path]:
        """Figures in the paper's panel layout (needs matplotlib: ``pip install fuzzy-mujoco[plot]``).

        Parameters
        ----------
        out
            Folder for ``figure.png`` and ``figure.pdf``; default: the run folder (save first).

        Returns
        -------
        list of Path
            The files written.
        """
        from fuzzy_mujoco.viz.plotting import plot_run

        if self.run_dir is None:
            raise FuzzyMujocoError("plot needs a run folder: call .save(path) first")
        return [Path(p) for p in plot_run(self.run_dir, out)]

    def to_pandas(self) -> pandas.DataFrame:
        """The series as a DataFrame indexed by ``t`` (s), one column per signal and output (``e1``, ``e2``, ...).

        Raises
        ------
        FuzzyMujocoError
            If pandas is not installed (``pip install pandas``).
        """
        try:
            import pandas as pd
        except ImportError:
            raise FuzzyMujocoError("to_pandas needs pandas: pip install pandas") from None
        cols: dict[str, np.ndarray] = {}
        for key, values in self.series.items():
            if key == "t":
                continue
            arr = np.asarray(values)
            arr = arr.reshape(len(arr), -1)
            if arr.shape[1] == 1:
                cols[key] = arr[:, 0]
            else:
                cols.update({f"{key}{i + 1}": arr[:, i] for i in range(arr.shape[1])})
        index = pd.Index(np.asarray(self.series.get("t", np.arange(0))), name="t")
        return pd.DataFrame(cols, index=index)
