"""Record the golden series of the six Section 5 experiments (run once, on the commit to hold to).

The fixtures in ``tests/golden/`` were written by this script on main at commit 5dba8a1, before the
restructuring of the package; ``tests/paper/test_golden.py`` holds every later commit to them (1e-9 relative).
Re-record only when a change of the results is intended, and say why in the commit.

    python scripts/record_golden.py [--out tests/golden] [--metrics-only]

``--metrics-only`` rewrites only ``NAME.metrics.json`` and first checks that the run still gives the stored
series (to the test's 1e-9): for a change of what the metrics are taken over (issue 16's whole-period tail
window), never of the series.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

import fuzzy_mujoco as _fm

DECIMATE = 50  # every 50th step: 400 rows for a 1 ms, 20 s run
KEYS = ("e", "u", "theta_norm", "zeta", "N")
EXPERIMENTS = [f"ex{i}_controller{j}" for i in (1, 2) for j in (1, 2, 3)]


def _same_series(got: dict, path: Path, rtol: float = 1e-9) -> bool:
    with np.load(path) as gold:
        for key in gold.files:
            a, b = np.asarray(got[key], float), gold[key]
            scale = np.maximum(np.abs(b), 1e-12 * max(1.0, float(np.max(np.abs(b), initial=0.0))))
            if a.shape != b.shape or np.max(np.abs(a - b) / scale, initial=0.0) > rtol:
                return False
    return True


def record(name: str, out: Path, metrics_only: bool = False) -> None:
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.sim.engine import run

    root = Path(_fm.__file__).resolve().parent
    path = next(p for p in (root / "configs" / "paper" / f"{name}.yaml",
                            root.parent / "configs" / "paper" / f"{name}.yaml") if p.exists())
    cfg = load_config(path)
    res = run(cfg)
    arrays = {k: np.asarray(res.series[k])[::DECIMATE] for k in KEYS if k in res.series}
    arrays["t"] = np.asarray(res.series["t"])[::DECIMATE]
    if metrics_only:
        if not _same_series(arrays, out / f"{name}.npz"):
            raise SystemExit(f"{name}: the series moved; --metrics-only re-records metrics only")
    else:
        np.savez_compressed(out / f"{name}.npz", **arrays)
    keep = {k: v for k, v in res.metrics.items() if k != "wall_time_s"}
    (out / f"{name}.metrics.json").write_text(json.dumps(keep, indent=1, sort_keys=True) + "\n")
    print(name, res.status, {k: a.shape for k, a in arrays.items()})


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--out", default="tests/golden", metavar="DIR", help="folder for the fixtures (default: tests/golden)")
    ap.add_argument("--metrics-only", action="store_true", help="rewrite only the metrics (the series must not move)")
    args = ap.parse_args()
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    for name in EXPERIMENTS:
        record(name, out, args.metrics_only)


if __name__ == "__main__":
    main()
