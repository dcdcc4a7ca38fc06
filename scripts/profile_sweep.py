#!/usr/bin/env python
"""A sweep's per-run overhead, sampled: what a run costs beyond its compiled chain, function by function.

Two steps (py-spy is not a dependency: ``python -m pip install py-spy``)::

    py-spy record -o raw.txt -f raw -r 997 --nonblocking -- python scripts/profile_sweep.py run 480
    python scripts/profile_sweep.py read raw.txt 480

``run N`` makes one warm-up sweep, then N runs of 20 s of Example 1 on 1 worker (bench_sweep.py's spec,
a payload drawn per run: section 5 of bench_speed.py). ``read RAW N`` sums py-spy's raw stacks of the
measured sweep only, leaves out those inside the compiled chain's call (``--kernel``, the engine's
``_call``), and prints ms a run (a sample is ~1 ms at 997 Hz), inclusive and self, the largest first.
"""

from __future__ import annotations

import argparse
import collections
import re
import sys
import time
from pathlib import Path


def _measured(n: int) -> float:
    import bench_sweep as bs

    t = time.perf_counter()
    bs._time(bs._spec(n, 20.0), 1)
    return time.perf_counter() - t


def run(n: int) -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parent))
    import bench_sweep as bs

    bs._time(bs._spec(2, 0.01), 1)  # the chain loaded, outside the measured sweep
    print(f"{n} runs in {_measured(n):.2f} s")


def read(raw: Path, n: int, kernel: str, top: int) -> None:
    incl: collections.Counter[str] = collections.Counter()
    own: collections.Counter[str] = collections.Counter()
    total = inside = 0
    for line in raw.read_text(encoding="utf-8").splitlines():
        stack, _, count = line.rpartition(" ")
        frames = stack.split(";")
        if not count.isdigit() or not any(f.startswith("_measured (") for f in frames):
            continue
        if any(kernel in f for f in frames):
            inside += int(count)
            continue
        total += int(count)
        names = [re.sub(r":\d+\)$", ")", f) for f in frames]
        for name in dict.fromkeys(names):
            incl[name] += int(count)
        own[names[-1]] += int(count)
    print(f"samples a run: {total / n:.2f} outside the chain's call, {inside / n:.2f} inside it")
    for name, v in incl.most_common(top):
        print(f"{v / n:7.3f} {100 * v / max(total, 1):5.1f}% {name}")
    print("--- self")
    for name, v in own.most_common(30):
        print(f"{v / n:7.3f} {100 * v / max(total, 1):5.1f}% {name}")


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("run")
    r.add_argument("runs", type=int, nargs="?", default=240)
    d = sub.add_parser("read")
    d.add_argument("raw", type=Path)
    d.add_argument("runs", type=int)
    d.add_argument("--kernel", default="_call (fuzzy_mujoco/sim/engine.py")
    d.add_argument("--top", type=int, default=80)
    args = ap.parse_args(argv)
    if args.cmd == "run":
        run(args.runs)
    else:
        read(args.raw, args.runs, args.kernel, args.top)
    return 0


if __name__ == "__main__":
    sys.exit(main())
