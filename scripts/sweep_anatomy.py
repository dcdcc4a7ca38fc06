#!/usr/bin/env python
"""Where a short 2-worker sweep's wall time goes (docs/speed.md, "The 24-run speed-up").

Runs ``--sweeps`` sweeps of ``--runs`` runs of 20 s of Example 1 (bench_sweep.py's spec: a payload drawn
per run) on ``--workers`` local processes and prints, per sweep, in ms from its start: when the forks were
done and what each cost, when the first and the last row came back, what closing the workers cost, and
each worker's first run against the median run (``wall_time_s`` of the rows). The pool's pieces are timed
by wrapping them in this process; nothing in the package changes.

Usage::

    python scripts/sweep_anatomy.py [--runs 24] [--workers 2] [--sweeps 6]
"""

from __future__ import annotations

import argparse
import csv
import os
import statistics
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
import bench_sweep as bs  # noqa: E402

from fuzzy_mujoco.study import backends, pool  # noqa: E402
from fuzzy_mujoco.study.driver import run_sweep  # noqa: E402

MARKS: dict[str, list[float]] = {}


def _mark(name: str, value: float) -> None:
    MARKS.setdefault(name, []).append(value)


def _wrap() -> None:
    """Time the forks, the rows and the closes of every sweep run by this process."""
    slot_init, slot_close, processes = pool._Slot.__init__, pool._Slot.close, backends.run_processes

    def init(self, *args, **kwargs):
        t = time.perf_counter()
        slot_init(self, *args, **kwargs)
        _mark("fork", time.perf_counter() - t)
        _mark("forked_at", time.perf_counter())

    def close(self, *args, **kwargs):
        t = time.perf_counter()
        slot_close(self, *args, **kwargs)
        _mark("close", time.perf_counter() - t)

    def rows(*args, **kwargs):
        for batch in processes(*args, **kwargs):
            _mark("row_at", time.perf_counter())
            yield batch

    pool._Slot.__init__, pool._Slot.close, backends.run_processes = init, close, rows


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--runs", type=int, default=24)
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--sweeps", type=int, default=6)
    args = ap.parse_args(argv)
    _wrap()
    bs._time(bs._spec(2, 0.01), args.workers)  # the chain loaded before the first fork
    for _ in range(args.sweeps):
        MARKS.clear()
        with tempfile.TemporaryDirectory() as tmp:
            t0 = time.perf_counter()
            run_sweep(bs._spec(args.runs, 20.0), out=Path(tmp) / "s", workers=args.workers)
            wall = time.perf_counter() - t0
            with open(Path(tmp) / "s" / "results.csv", encoding="utf-8") as f:
                runs = [1e3 * float(r["wall_time_s"]) for r in csv.DictReader(f)]
        def ms(key: str, k: int, start: float = t0) -> float:
            return 1e3 * (MARKS[key][k] - start) if key in MARKS else float("nan")

        print(
            f"wall {1e3 * wall:4.0f} | forks {'+'.join(f'{1e3 * v:.1f}' for v in MARKS.get('fork', []))} done at "
            f"{ms('forked_at', -1):3.0f} | rows {ms('row_at', 0):3.0f}..{ms('row_at', -1):4.0f} | closes "
            f"{'+'.join(f'{1e3 * v:.1f}' for v in MARKS.get('close', []))} | first runs "
            f"{', '.join(f'{v:.0f}' for v in runs[: args.workers])} ms, median run {statistics.median(runs):.1f} ms "
            f"| load {os.getloadavg()[0]:.1f}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
