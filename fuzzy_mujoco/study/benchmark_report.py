"""The benchmark's report folder: results.csv, margins.csv, margin_runs.csv, report.md and its figures.

Everything here is made from the records of :mod:`fuzzy_mujoco.study.benchmark_suite` and the condition
library; the text of "What breaks each controller first" is measured numbers only (readings belong in
docs/robustness.md, marked as such).
"""

from __future__ import annotations

import csv
import io
import statistics
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from datetime import UTC, datetime
from pathlib import Path
from typing import Any

from fuzzy_mujoco.io.safe_write import atomic_write_bytes
from fuzzy_mujoco.study.conditions import Library, condition_rows

SUITE_COLUMNS = [
    "controller",
    "label",
    "condition",
    "seed",
    "status",
    "tracks",
    "e_tail",
    "u_peak",
    "t_end",
    "tail_window",
    "cached",
    "message",
]
MARGIN_RUN_COLUMNS = ["controller", "axis", "value", "seed", "status", "tracks", "e_tail", "u_peak", "t_end", "message"]
MARGIN_COLUMNS = ["controller", "label", "axis", "unit", "margin", "fails_at", "bound", "evaluations"]


@dataclass
class BenchmarkReport:
    """What :func:`fuzzy_mujoco.study.benchmark_suite.benchmark` returns: the library, one result per controller
    (``entry``, ``suite`` records, ``margins`` rows, ``margin_runs``, ``cached``), the folder, the wall time."""

    library: Library
    results: list[dict[str, Any]]
    folder: Path
    wall_time: float

    @property
    def runs(self) -> int:
        """Runs made by this call (cached controllers cost none)."""
        return sum(len(r["suite"]) + len(r["margin_runs"]) for r in self.results if not r["cached"])

    def label(self, name: str) -> str:
        return next(r["entry"].get("label", name) for r in self.results if r["entry"]["name"] == name)

    def cell(self, name: str, condition: str) -> list[dict[str, Any]]:
        res = next(r for r in self.results if r["entry"]["name"] == name)
        return [s for s in res["suite"] if s["condition"] == condition]

    def margin(self, name: str, axis: str) -> dict[str, Any]:
        res = next(r for r in self.results if r["entry"]["name"] == name)
        return next(m for m in res["margins"] if m["axis"] == axis)


def _g(v: Any, digits: int = 3) -> str:
    return "–" if v is None else f"{v:.{digits}g}"


def summarise(recs: list[dict[str, Any]]) -> dict[str, Any]:
    """k of n seeds track; median, min, max of the tail RMS error over the completed seeds; divergences."""
    errs = [r["e_tail"] for r in recs if r["e_tail"] is not None]
    div = [r["t_end"] for r in recs if r["status"] == "diverged" and r["t_end"] is not None]
    return {
        "k": sum(bool(r["tracks"]) for r in recs),
        "n": len(recs),
        "median": statistics.median(errs) if errs else None,
        "min": min(errs) if errs else None,
        "max": max(errs) if errs else None,
        "diverged": len(div),
        "first_divergence": min(div) if div else None,
        "failed": sum(r["status"] == "failed" for r in recs),
    }


def cell_text(s: Mapping[str, Any]) -> str:
    head = f"**{s['k']}/{s['n']}**" if s["k"] < s["n"] else f"{s['k']}/{s['n']}"
    parts = [head]
    if s["median"] is not None:
        parts.append(f"e {_g(s['median'])}<br>[{_g(s['min'], 2)}–{_g(s['max'], 2)}]")
    if s["diverged"]:
        parts.append(f"{s['diverged']} div. (t ≥ {_g(s['first_divergence'])} s)")
    if s["failed"]:
        parts.append(f"{s['failed']} failed")
    return "<br>".join(parts)


def _unit_value(v: float | None, unit: str) -> str:
    if v is None:
        return "–"
    if unit == "s":
        return f"{v * 1e3:.3g} ms"
    if unit == "bits":
        return f"{int(v)} bits"
    return f"{v:.3g} {unit}".replace(" %", " %")


def margin_text(m: Mapping[str, Any], axis: Mapping[str, Any]) -> str:
    unit, down = axis.get("unit", ""), bool(axis.get("fewer_is_harder"))
    easy, hard = (axis["hi"], axis["lo"]) if down else (axis["lo"], axis["hi"])
    if m["bound"] == "fails at easiest" or m["margin"] is None:
        return f"{'>' if down else '<'} {_unit_value(easy, unit)}"
    if m["bound"] == "holds at hardest":
        return f"{'≤' if down else '≥'} {_unit_value(hard, unit)}"
    return f"{_unit_value(m['margin'], unit)}<br>(fails at {_unit_value(m['fails_at'], unit)})"


def conditions_table(lib: Library) -> str:
    """The markdown table of the library's conditions: name, label, facts, the config keys they set."""
    lines = ["| condition | label | facts | config keys it sets |", "| --- | --- | --- | --- |"]
    for r in condition_rows(lib):
        keys = ", ".join(f"`{k}: {_short(v)}`" for k, v in r["keys"].items()) or "(the task's own)"
        label = r["label"].replace("|", "\\|")
        facts = r["facts"].replace("|", "\\|")
        lines.append(f"| `{r['name']}` | {label} | {facts} | {keys} |")
    return "\n".join(lines)


def _short(v: Any) -> str:
    return f"{v:.6g}" if isinstance(v, float) else str(v).replace("|", "\\|")


def suite_table(rep: BenchmarkReport) -> str:
    conds = rep.library.conditions
    labels = [c.get("label", c["name"]).replace("|", "\\|") for c in conds]
    head = "| controller | " + " | ".join(labels) + " |"
    lines = [head, "| --- " * (len(conds) + 1) + "|"]
    for r in rep.results:
        name = r["entry"]["name"]
        cells = [cell_text(summarise(rep.cell(name, c["name"]))) for c in conds]
        lines.append(f"| {rep.label(name)} | " + " | ".join(cells) + " |")
    return "\n".join(lines)


def margins_table(rep: BenchmarkReport) -> str:
    axes = rep.library.axes
    lines = ["| controller | " + " | ".join(f"{a['label']}" for a in axes) + " |", "| --- " * (len(axes) + 1) + "|"]
    for r in rep.results:
        name = r["entry"]["name"]
        lines.append(
            f"| {rep.label(name)} | " + " | ".join(margin_text(rep.margin(name, a["name"]), a) for a in axes) + " |"
        )
    return "\n".join(lines)


def breaks_first(rep: BenchmarkReport) -> list[str]:
    """One paragraph per controller, every clause a measured number."""
    lib = rep.library
    out = []
    for r in rep.results:
        name = r["entry"]["name"]
        sums = {c["name"]: summarise(rep.cell(name, c["name"])) for c in lib.conditions}
        bad = [c for c in lib.conditions if sums[c["name"]]["k"] < lib.passing]
        bad.sort(key=lambda c: (sums[c["name"]]["k"], -(sums[c["name"]]["median"] or float("inf"))))
        nominal = sums.get("nominal")
        text = f"- **{rep.label(name)}** tracks (≥ {lib.passing} of {lib.n_seeds} seeds) in {len(lib.conditions) - len(bad)} of {len(lib.conditions)} conditions"
        if nominal is not None and nominal["median"] is not None:
            text += f"; nominal median tail error {_g(nominal['median'])} rad"
        text += "."
        if bad:
            items = []
            for c in bad:
                s = sums[c["name"]]
                what = f"{s['k']}/{s['n']} track"
                if s["median"] is not None:
                    what += f", median e {_g(s['median'])}"
                if s["diverged"]:
                    what += f", {s['diverged']} diverged (first at {_g(s['first_divergence'], 4)} s)"
                items.append(f"{c.get('label', c['name'])} ({what})")
            text += " Not under: " + "; ".join(items) + "."
        ms = [f"{a['label']} {margin_text(rep.margin(name, a['name']), a).split('<br>')[0]}" for a in lib.axes]
        text += " Margins: " + ", ".join(ms) + "."
        out.append(text)
    return out


def _csv(columns: list[str], rows: Sequence[Mapping[str, Any]]) -> bytes:
    buf = io.StringIO()
    w = csv.DictWriter(buf, columns, extrasaction="ignore", lineterminator="\n")
    w.writeheader()
    for row in rows:
        w.writerow({k: ("" if row.get(k) is None else row.get(k)) for k in columns})
    return buf.getvalue().encode("utf-8")


def write_tables(rep: BenchmarkReport) -> None:
    suite, margins, runs = [], [], []
    for r in rep.results:
        label = r["entry"].get("label", r["entry"]["name"])
        suite += [dict(s, label=label, cached=r["cached"]) for s in r["suite"]]
        margins += [dict(m, label=label) for m in r["margins"]]
        runs += r["margin_runs"]
    atomic_write_bytes(rep.folder / "results.csv", _csv(SUITE_COLUMNS, suite))
    atomic_write_bytes(rep.folder / "margins.csv", _csv(MARGIN_COLUMNS, margins))
    atomic_write_bytes(rep.folder / "margin_runs.csv", _csv(MARGIN_RUN_COLUMNS, runs))


def report_text(rep: BenchmarkReport, figures: list[str], command: str = "fuzzy-mujoco benchmark") -> str:
    lib = rep.library
    cached = [r["entry"]["name"] for r in rep.results if r["cached"]]
    seeds = lib.raw["seeds"]
    parts = [
        "# Benchmark report",
        "",
        f"Made by `{command}` on {datetime.now(UTC):%Y-%m-%d}, fuzzy-mujoco {_version()}, condition library "
        f"`{Path(lib.source).name}` (sha256 {lib.digest[:12]}). {len(rep.results)} controllers"
        + (f" ({len(cached)} reused from the cache: {', '.join(cached)})" if cached else "")
        + f"; {rep.runs} runs made by this call in {rep.wall_time:.0f} s wall. Tables: `results.csv` (one row per run of the "
        "suite), `margins.csv`, `margin_runs.csv`.",
        "",
        "## Conditions",
        "",
        f"Each condition is a set of physical facts applied the same way to every controller "
        f"(`fuzzy_mujoco/configs/benchmark/conditions.yaml`, `fuzzy_mujoco/study/conditions.py`). Task `arm` unless "
        f"a fact says otherwise: {lib.raw['task']['duration']:g} s, tracking = every output's tail RMS error ≤ "
        f"{lib.raw['task']['tracking_tolerance']:g} rad. Encoder velocity: the first-order low-pass of the "
        f"difference quotient with a {lib.cutoff_hz:g} Hz cutoff in continuous time, exactly discretised for the "
        f"controller's period. Timing facts run the physics at {lib.fine_step * 1e3:g} ms and keep each "
        "controller's own period (1 ms, or 0.2 ms for controller 3) unless the fact sets one.",
        "",
        conditions_table(lib),
        "",
        f"Seeds: {lib.n_seeds} per cell (`seeds.seed` {seeds['seed']}); each draws q1(0), q2(0) uniformly within "
        f"±{seeds['x0_spread']:g} rad of the task's x(0), the square disturbance's phase uniformly in [0, 1) of its "
        "period, and the noise streams; every controller and condition sees the same seeds.",
        "",
        "## Suite",
        "",
        f"Each cell: how many of the {lib.n_seeds} seeds track (bold: not all), the median worst-output tail RMS "
        "error (rad) over the completed seeds with its min–max, and divergences with the earliest time.",
        "",
        suite_table(rep),
        "",
        "## Robustness margins",
        "",
        f"The largest value (encoder bits: the fewest) at which at least {lib.passing} of {lib.n_seeds} seeds track, "
        "by bisection to within 5 % (or one 0.2 ms step for delay and period; one bit), each axis alone on the "
        "nominal arm task; the value below is the last that held, with the first that failed. ≥/≤: held at "
        "the end of the searched range; < / >: failed at its easy end. Bisection assumes one crossing per axis.",
        "",
        margins_table(rep),
        "",
        *[f"![{f}]({f})" for f in figures],
        "",
        "## What breaks each controller first",
        "",
        "Measured numbers only, from the tables above.",
        "",
        *breaks_first(rep),
        "",
    ]
    return "\n".join(parts)


def _version() -> str:
    from fuzzy_mujoco import __version__

    return __version__
