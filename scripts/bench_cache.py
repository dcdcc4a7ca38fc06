"""Cost of the source-keyed disk cache's check on a cached run (fuzzy_mujoco/jit.py, issue 20 item 1).

Usage: python scripts/bench_cache.py [CONFIG] [--duration S]

Runs CONFIG once (to fill the cache), then in a fresh process runs it again with the check's two parts
timed in that process: ``packages_of`` (which packages a dispatcher draws from, at each decoration) and
``sources_hash`` (a SHA-256 of each package's .py files, once per package per process). Their sum is
what the check adds to a cached run over numba's own cache; it is printed beside the run's wall time.
Also prints the cold hash of this package alone (memo cleared), best of 20.
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys
import time

CHILD = r"""
import json, sys, time
t0 = time.perf_counter()
from fuzzy_mujoco import jit
spent = {"packages_of": 0.0, "sources_hash": 0.0}
calls = {"packages_of": 0, "sources_hash": 0}

def timed(name, fn):
    def wrapper(*a, **k):
        t = time.perf_counter()
        try:
            return fn(*a, **k)
        finally:
            spent[name] += time.perf_counter() - t
            calls[name] += 1
    return wrapper

jit.packages_of = timed("packages_of", jit.packages_of)
jit.sources_hash = timed("sources_hash", jit.sources_hash)
import fuzzy_mujoco as fm
r = fm.run(sys.argv[1], {"sim.duration": float(sys.argv[2])})
wall = time.perf_counter() - t0
run_spent, run_calls = dict(spent), dict(calls)  # before the cold hashes below
from fuzzy_mujoco.jit import _source_files
best = 1e9
for _ in range(20):
    jit.forget_sources()
    t = time.perf_counter()
    jit.sources_hash("fuzzy_mujoco")
    best = min(best, time.perf_counter() - t)
print(json.dumps({"spent": run_spent, "calls": run_calls, "wall": wall, "hash_cold_best": best,
                  "files": len(_source_files("fuzzy_mujoco"))}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("config", nargs="?", default="paper/ex1_controller1")
    ap.add_argument("--duration", type=float, default=1.0)
    a = ap.parse_args()
    cmd = [sys.executable, "-c", CHILD, a.config, str(a.duration)]
    t = time.perf_counter()
    subprocess.run(cmd, check=True, capture_output=True)  # fill the cache (a miss if anything changed)
    first = time.perf_counter() - t
    out = json.loads(subprocess.run(cmd, check=True, capture_output=True, text=True).stdout.splitlines()[-1])
    check = out["spent"]["packages_of"] + out["spent"]["sources_hash"]
    print(f"config {a.config}, {a.duration} s simulated; first run {first:.1f} s (process wall)")
    print(f"cached run: {out['wall'] * 1e3:.0f} ms from import to result")
    print(
        f"  check: {check * 1e3:.2f} ms = packages_of {out['spent']['packages_of'] * 1e3:.2f} ms "
        f"({out['calls']['packages_of']} calls) + sources_hash {out['spent']['sources_hash'] * 1e3:.2f} ms "
        f"({out['calls']['sources_hash']} calls, one hash per package)"
    )
    print(f"  hash of fuzzy_mujoco alone, memo cleared: {out['hash_cold_best'] * 1e3:.2f} ms ({out['files']} files)")


if __name__ == "__main__":
    main()
