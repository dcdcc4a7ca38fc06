#!/usr/bin/env python
"""A table of a sweep of fuzzy_mujoco/configs/studies/robustness.yaml (the plain robustness sweep).

The published benchmark is docs/benchmark.md (``fuzzy-mujoco benchmark``, scripts/benchmark_docs.py);
docs/robustness.md reads it. This script tabulates the older plain sweep:

    fuzzy-mujoco sweep fuzzy_mujoco/configs/studies/robustness.yaml --out sweeps/robustness
    python scripts/robustness_table.py sweeps/robustness [--out docs/studies/robustness_sweep.md]

Runs are numbered point·n + sample, the grid's last axis (the conditions) varying fastest, so a run's
controller is run // (n·conditions) and its condition (run // n) % conditions. Per controller and
condition the table gives, over the seeds: how many runs completed and tracked (tail RMS of every output
at most 0.05 rad), the median worst-output tail RMS error, the median peak |u| after the first step, the
median control energy ∫u² dt, and the first failure's message.
"""

from __future__ import annotations

import argparse
import math
import statistics
from pathlib import Path
from typing import Any

import yaml

from fuzzy_mujoco.study.results import read_table

CONTROLLERS = ["controller 1 (direct)", "controller 2 (indirect)", "controller 3 (paper)",
               "controller 3 (dead zone)", "computed torque", "SMC", "PD"]
CONDITIONS = ["nominal", "noise 1e-3 rad", "14-bit encoders", "1 kHz ctrl / 0.1 ms step", "2 ms delay",
              "friction 0.5 N·m", "payload +1 kg", "+1 kg at t = 10 s"]
TOL = 0.05  # rad, metrics.tracking_tolerance's default


def _num(r: dict[str, Any], key: str) -> float:
    v = r.get(key)
    return float(v) if isinstance(v, (int, float)) and not isinstance(v, bool) else math.nan


def worst(r: dict[str, Any], name: str) -> float:
    vals = [_num(r, k) for k in r if k.startswith(name + ".")]
    vals = [v for v in vals if not math.isnan(v)]
    return max(vals) if vals else math.nan


def _med(values: list[float]) -> float:
    vals = [v for v in values if not math.isnan(v)]
    return statistics.median(vals) if vals else math.nan


def _fmt(v: float) -> str:
    return "–" if math.isnan(v) else f"{v:.3g}"


def cells(rows: list[dict[str, Any]], n: int) -> dict[tuple[int, int], dict[str, Any]]:
    out: dict[tuple[int, int], dict[str, Any]] = {}
    nc = len(CONDITIONS)
    for r in rows:
        run = int(r["run"])
        key = (run // (n * nc), (run // n) % nc)
        out.setdefault(key, {"rows": []})["rows"].append(r)
    for c in out.values():
        rs = c["rows"]
        ok = [r for r in rs if r["status"] == "completed"]
        c["completed"] = len(ok)
        c["tracking"] = sum(1 for r in ok if worst(r, "rms_error_tail") <= TOL)
        c["tail"] = _med([worst(r, "rms_error_tail") for r in ok])
        c["peak"] = _med([worst(r, "max_abs_torque_after_first_step") for r in ok])
        c["energy"] = _med([sum(_num(r, k) for k in r if k.startswith("control_energy.")) for r in ok])
        bad = [r for r in rs if r["status"] != "completed"]
        c["failure"] = f"{bad[0]['status']}: {bad[0].get('message', '')}" if bad else ""
    return out


def verdict(c: dict[str, Any], n: int) -> str:
    if c["completed"] < n:
        return f"**{n - c['completed']}/{n} diverged**"
    if c["tracking"] < n:
        return f"*{n - c['tracking']}/{n} not tracking*"
    return "tracks"


def markdown(cs: dict[tuple[int, int], dict[str, Any]], n: int, source: str) -> str:
    lines = ["# The robustness benchmark", "",
             f"Source: `{source}` (the sweep of `fuzzy_mujoco/configs/studies/robustness.yaml`, {n} seeds per cell); "
             "made by `python scripts/robustness_table.py`. Each cell: the verdict over the seeds, then the median "
             "worst-output tail RMS error (rad, last 25 % of 20 s), median peak |u| after the first step (N·m) and "
             "median control energy ∫u² dt summed over both joints (N²·m²·s), over the runs that completed.", ""]
    lines += ["| controller | " + " | ".join(CONDITIONS) + " |", "| --- |" + " --- |" * len(CONDITIONS)]
    for i, name in enumerate(CONTROLLERS):
        row = [name]
        for j in range(len(CONDITIONS)):
            c = cs.get((i, j))
            if c is None:
                row.append("not run")
                continue
            row.append(f"{verdict(c, n)}<br>e {_fmt(c['tail'])}<br>u {_fmt(c['peak'])}<br>E {_fmt(c['energy'])}")
        lines.append("| " + " | ".join(row) + " |")
    fails = [(CONTROLLERS[i], CONDITIONS[j], c["failure"]) for (i, j), c in sorted(cs.items()) if c["failure"]]
    if fails:
        lines += ["", "First failure per cell:", "", "| controller | condition | status: message |", "| --- | --- | --- |"]
        lines += [f"| {a} | {b} | {m} |" for a, b, m in fails]
    return "\n".join(lines) + "\n"


def figure(cs: dict[tuple[int, int], dict[str, Any]], n: int, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    grid = np.full((len(CONTROLLERS), len(CONDITIONS)), np.nan)
    for (i, j), c in cs.items():
        grid[i, j] = c["tail"] if c["completed"] == n else np.nan
    fig, ax = plt.subplots(figsize=(11, 4.6), dpi=100)
    im = ax.imshow(np.log10(grid), cmap="viridis_r", aspect="auto")
    for (i, j), c in cs.items():
        text = "diverged" if c["completed"] < n else f"{c['tail']:.2g}"
        ax.text(j, i, text, ha="center", va="center", fontsize=8,
                color="red" if c["completed"] < n else ("white" if c["tail"] > 1e-2 else "black"))
    ax.set_xticks(range(len(CONDITIONS)), CONDITIONS, rotation=25, ha="right")
    ax.set_yticks(range(len(CONTROLLERS)), CONTROLLERS)
    fig.colorbar(im, ax=ax, label="log10 median tail RMS e (rad)")
    ax.set_title("Example 1: median worst-output tail RMS error per controller and condition (red: a seed diverged)")
    fig.tight_layout()
    fig.savefig(path)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("sweep", help="the sweep folder (with sweep.yaml and results.csv)")
    ap.add_argument("--out", default="docs/studies/robustness_sweep.md", help="the Markdown table to write")
    ap.add_argument("--figure", default="docs/studies/robustness_sweep.png", help="the heat map to write (needs matplotlib)")
    args = ap.parse_args()
    folder = Path(args.sweep)
    spec = yaml.safe_load((folder / "sweep.yaml").read_text())
    n = int(spec["samples"]["n"])
    rows = read_table(folder)
    cs = cells(rows, n)
    Path(args.out).write_text(markdown(cs, n, str(folder)) + f"\n![robustness heat map]({Path(args.figure).name})\n")
    figure(cs, n, Path(args.figure))
    print(args.out, args.figure)


if __name__ == "__main__":
    main()
