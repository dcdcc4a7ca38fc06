"""Streaming a run to rerun: the paper's signals on the ``sim_time`` and ``step`` timelines.

Columns are sent in chunks as the run goes (one ``send_columns`` per entity per chunk, never
one log call per step), so a live viewer follows the run and saving costs little. ``every``
decimates what is streamed; ``timeseries.npz`` keeps every step.

Entity paths (one series per output in each):

=========================  ==============================================
``/errors/e``              e_i = y_di - y_i (eq. 3)
``/errors/e_dot``          ė_i
``/errors/S``              S_i (eq. 7)
``/outputs/y``             y_i
``/outputs/yd``            y_di
``/control/u``             u_i (N·m for the arm)
``/control/d``             d_i, the disturbance
``/adaptation/theta_norm`` ‖θ_i‖
``/adaptation/k0``         k0i when it adapts (Remark 9(b))
``/nussbaum/zeta``         ζ (eq. 69), controller 3
``/nussbaum/N``            N(ζ) (eq. 68), controller 3
=========================  ==============================================
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, Mapping

import numpy as np

from .errors import FuzzyMujocoError

# series key → (entity path, per-output series name prefix)
STREAMS: dict[str, tuple[str, str]] = {
    "e": ("/errors/e", "e"),
    "e_dot": ("/errors/e_dot", "ė"),
    "S": ("/errors/S", "S"),
    "y": ("/outputs/y", "y"),
    "yd": ("/outputs/yd", "y_d"),
    "u": ("/control/u", "u"),
    "d": ("/control/d", "d"),
    "theta_norm": ("/adaptation/theta_norm", "‖θ‖"),
    "k0": ("/adaptation/k0", "k0"),
    "zeta": ("/nussbaum/zeta", "ζ"),
    "N": ("/nussbaum/N", "N(ζ)"),
}


class RerunSink:
    """Sends recorded rows to a rerun recording.

    Parameters
    ----------
    mode
        ``save`` (headless, to ``path``), ``spawn`` (the bundled viewer) or ``connect``
        (a running viewer at ``url``).
    path
        The ``.rrd`` file for ``save``.
    url
        gRPC URL for ``connect`` (rerun's default when None).
    every
        Stream every k-th step only.
    application_id
        rerun application id.
    """

    def __init__(self, mode: str, path: str | Path | None = None, url: str | None = None, every: int = 1,
                 application_id: str = "fuzzy_mujoco", recording_id: str | None = None):
        import rerun as rr

        self.rr = rr
        self.every = max(1, int(every))
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        try:
            if mode == "save":
                self.rec.save(str(path))
            elif mode == "spawn":
                self.rec.spawn()
            elif mode == "connect":
                self.rec.connect_grpc(url) if url else self.rec.connect_grpc()
            else:
                raise FuzzyMujocoError(f"--rerun: unknown mode {mode!r}; expected off, save, spawn or connect")
        except FuzzyMujocoError:
            raise
        except Exception as exc:  # the viewer binary or the server may be missing
            raise FuzzyMujocoError(f"--rerun {mode}: cannot start rerun: {exc}") from None
        self._named: set[str] = set()

    def _names(self, key: str, width: int) -> None:
        if key in self._named:
            return
        path, prefix = STREAMS[key]
        names = [prefix] if width == 1 else [f"{prefix}{i + 1}" for i in range(width)]
        self.rec.log(path, self.rr.SeriesLines(names=names), static=True)
        self._named.add(key)

    def write(self, buf: Mapping[str, np.ndarray], lo: int, hi: int) -> None:
        """Send rows [lo, hi) of the recorder's buffers (decimated to every k-th step)."""
        rr = self.rr
        start = lo + (-lo) % self.every
        idx = np.arange(start, hi, self.every)
        if idx.size == 0:
            return
        t = buf["t"][idx]
        indexes = [rr.TimeColumn("sim_time", duration=t), rr.TimeColumn("step", sequence=idx)]
        for key, (path, _) in STREAMS.items():
            if key not in buf:
                continue
            vals = buf[key][idx]
            vals = vals.reshape(len(idx), -1)
            self._names(key, vals.shape[1])
            self.rec.send_columns(path, indexes=indexes, columns=rr.Scalars.columns(scalars=vals))

    def close(self) -> None:
        """Flush everything and finish the file, so that it reads back whole."""
        self.rec.flush()
        self.rec.disconnect()


def make_sink(cfg: Mapping[str, Any], run_dir: Path, experiment: Any) -> RerunSink:
    """The rerun sink of a run: mode, URL and decimation from ``output.*``; ``run.rrd`` in ``run_dir``."""
    out = cfg["output"]
    return RerunSink(out["rerun"], path=Path(run_dir) / "run.rrd", url=out["rerun_url"], every=out["rerun_every"],
                     recording_id=Path(run_dir).name)
