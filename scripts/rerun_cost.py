#!/usr/bin/env python
"""Wall-time cost of ``--rerun save`` against ``--rerun off``, as a user pays it.

    python scripts/rerun_cost.py [CONFIG] [--repeats 7] [--set KEY=VALUE ...]

Default: Example 1 with controller 3, ``configs/paper/ex1_controller3.yaml`` (20 s at 0.2 ms, 100,000
steps). Each repeat runs the whole ``fuzzy-mujoco run`` command twice, in alternating order, once with
``--rerun off`` and once with ``--rerun save`` (process start, imports, set-up, the run, the outputs and,
for ``save``, the finished ``run.rrd``), and the figure is the ratio of the medians (goal: ≤ 25 % more).
The first run of each mode is a warm-up (numba's cache, the OS file cache) and is not counted.
"""

from __future__ import annotations

import argparse
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

DEFAULT_CONFIG = Path(__file__).resolve().parents[1] / "configs" / "paper" / "ex1_controller3.yaml"


def one(config: str, mode: str, out: Path, sets: list[str]) -> float:
    cmd = [sys.executable, "-m", "fuzzy_mujoco", "run", config, "--rerun", mode, "--out", str(out), "--quiet"]
    for s in sets:
        cmd += ["--set", s]
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True)
    return time.perf_counter() - t0


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("config", nargs="?", default=str(DEFAULT_CONFIG), metavar="CONFIG",
                    help="the experiment to time (default: configs/paper/ex1_controller3.yaml)")
    ap.add_argument("--repeats", type=int, default=7,
                    help="timed runs per mode, after one warm-up run of each (default: 7)")
    ap.add_argument("--set", dest="sets", action="append", default=[], metavar="KEY=VALUE",
                    help="override a config key in both modes, as `fuzzy-mujoco run --set` (repeatable)")
    args = ap.parse_args(argv)
    times: dict[str, list[float]] = {"off": [], "save": []}
    with tempfile.TemporaryDirectory() as tmp:
        for i in range(args.repeats + 1):
            for mode in (("off", "save") if i % 2 == 0 else ("save", "off")):
                dt = one(args.config, mode, Path(tmp) / f"{mode}{i}", args.sets)
                if i:
                    times[mode].append(dt)
        size = (Path(tmp) / "save1" / "run.rrd").stat().st_size
    m_off, m_save = statistics.median(times["off"]), statistics.median(times["save"])
    print(f"config: {args.config} {' '.join(args.sets)}")
    for mode, m in (("off", m_off), ("save", m_save)):
        print(f"{mode:4s}: median {m:.3f} s ({', '.join(f'{v:.3f}' for v in times[mode])})")
    print(f"run.rrd {size / 1e6:.1f} MB; rerun save costs {100 * (m_save / m_off - 1):+.1f} % wall time")
    return 0


if __name__ == "__main__":
    sys.exit(main())
