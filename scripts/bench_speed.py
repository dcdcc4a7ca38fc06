#!/usr/bin/env python
"""Issue 19's speed figures, each measured in one run of this script (output: docs/bench_speed.txt).

1. **Cold start**: ``fuzzy-mujoco run`` into an empty ``NUMBA_CACHE_DIR`` (the first run after install,
   compile included), then the first run of each further built-in controller (the shared stages
   cached), each a fresh process; wall and CPU (user + system of the child); ``--cold-repeats`` times,
   each into a fresh cache, and the median (one cold start moves by a second between runs).
2. **Cached run**: a cached default run (20 s of Example 1) against the bare
   ``python -c "import mujoco, numba, numpy"``, alternated, median of ``--repeats``.
3. **Full series end to end and the C floor**: in this process, per repeat and back to back, MuJoCo's
   own C loop ``mj_step(m, d, nstep=N)`` on the plant's model as MuJoCo builds it (the floor), the same
   with the stages the plant declares unused switched off, and also MuJoCo's profiling timers (as a run
   steps: :func:`fuzzy_mujoco.sim.mj_stages.timers_off`), the compiled bare ``mj_step`` loop, and whole
   ``fm.run`` calls of controller 1 over N steps writing a run folder with ``output.timeseries: full``
   and ``off``. Ratios are per repeat (drift of a shared machine cancels), then the median; CPU is this
   process's CPU time, robust to other processes' load.
4. **Rerun**: the whole ``fuzzy-mujoco run paper/ex1_controller3`` command with ``--rerun save`` against
   ``--rerun off`` (alternated, median), and the peak memory of a run with ``--rerun save`` at
   ``--long`` times the steps against one of the default length (flat memory: about equal).
5. **Sweeps** (:func:`fuzzy_mujoco.study.driver.run_sweep`, local processes, Example 1 with a payload
   drawn per run so every run builds its own model): 240 runs of 20 s on 1 and 2 workers, three times each
   (the efficiency from the median walls); 24 runs of 20 s on 1 then 2 workers, seven back-to-back pairs
   (the speed-up: the median of the pairs' ratios, since one pair of such short sweeps moves by 0.6x on
   this VM); the per-run overhead; and 1000 runs of 100 steps on 2 workers (the median of three). The
   overhead is a 1-worker sweep's CPU time per run less the stepping of its own runs (the engine's
   ``kernel_cpu_s`` of each, summed: the runs are this process's threads), the median of three 240-run
   sweeps. The figure against a separate ``fm.run``'s stepping (the median of 7) is printed beside it: it
   differs by the noise between two measurements of the stepping, 0.3-1 ms a run.

Then a summary: every figure of issue 19 against its goal, also written between the
``<!-- bench_speed:begin -->`` / ``<!-- bench_speed:end -->`` markers of ``--doc`` (docs/speed.md).

Usage::

    python scripts/bench_speed.py [--steps 200000] [--repeats 5] [--long 10] [--cold-repeats 3]
                                  [--skip cold,rerun,sweep]
                                  [--out docs/bench_speed.txt] [--doc docs/speed.md]
"""

from __future__ import annotations

import argparse
import contextlib
import os
import resource
import shutil
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
LINES: list[str] = []
SUMMARY: list[tuple[str, str, str, bool]] = []  # (figure, measured, goal, met)


def goal(figure: str, value: float, limit: float, fmt: str, at_least: bool = False) -> None:
    """Record one figure of the summary (``fmt`` formats value and limit)."""
    met = value >= limit if at_least else value <= limit
    SUMMARY.append((figure, fmt.format(value), ("≥ " if at_least else "≤ ") + fmt.format(limit), met))


def say(line: str = "") -> None:
    print(line, flush=True)
    LINES.append(line)


def load() -> str:
    return "load average {:.1f} {:.1f} {:.1f}".format(*os.getloadavg())


def child(cmd: list[str], env: dict[str, str] | None = None) -> tuple[float, float, float]:
    """(wall s, CPU s, peak RSS MB) of one child process (and its own children)."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    subprocess.run(cmd, check=True, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu, after.ru_maxrss / 1024


def fm_run(*args: str) -> list[str]:
    return [sys.executable, "-m", "fuzzy_mujoco", "run", "--quiet", *args]


def cold(tmp: Path, controllers: list[str], repeats: int = 1) -> None:
    say(f"## 1. cold start (empty NUMBA_CACHE_DIR, {repeats} repeat(s), each a fresh cache; {load()})")
    walls: dict[str, list[float]] = {c: [] for c in controllers}
    cpus: dict[str, list[float]] = {c: [] for c in controllers}
    for r in range(repeats):
        env = {**os.environ, "NUMBA_CACHE_DIR": str(tmp / f"nb-cold-{r}"), "FUZZY_MUJOCO_COMPILE_JOBS": "2"}
        for i, c in enumerate(controllers):
            wall, cpu, _ = child(fm_run("--set", f"controller.type={c}", "--out", str(tmp / f"cold{r}-{i}")), env)
            walls[c].append(wall)
            cpus[c].append(cpu)
            what = "first run after install (default: direct on arm)" if i == 0 else f"first run of controller {c}"
            say(f"  {what:50s} wall {wall:6.1f} s   CPU {cpu:6.1f} s (with its compile child; {load()})")
    for i, c in enumerate(controllers):
        what = "first run after install" if i == 0 else f"first run of controller {c}"
        wall, cpu = statistics.median(walls[c]), statistics.median(cpus[c])
        say(f"  median of {repeats}: {what:38s} wall {wall:6.1f} s   CPU {cpu:6.1f} s")
        if i == 0:
            goal("first run after install, compile included (wall)", wall, 8.0, "{:.1f} s")
        else:
            goal(f"first run of controller {c} (wall)", wall, 5.0, "{:.1f} s")
    env1 = {**os.environ, "NUMBA_CACHE_DIR": str(tmp / "nb-cold-1"), "FUZZY_MUJOCO_COMPILE_JOBS": "1"}
    wall, cpu, _ = child(fm_run("--out", str(tmp / "cold-one-process")), env1)
    say(
        f"  {'the same first run, compiled in one process':50s} wall {wall:6.1f} s   CPU {cpu:6.1f} s (FUZZY_MUJOCO_COMPILE_JOBS=1)"
    )
    say(
        f"  ({load()}; the first chain's torque stage compiles in a second process (wall < CPU on an idle 2-core machine); a further controller, with the shared stages cached, in one)"
    )


def cached(tmp: Path, repeats: int) -> None:
    say(f"## 2. cached default run against the bare import ({load()})")
    subprocess.run(fm_run("--out", str(tmp / "warm")), check=True)  # fills the cache of this checkout
    bare_cmd = [sys.executable, "-c", "import mujoco, numba, numpy"]
    walls: dict[str, list[float]] = {"bare": [], "run": []}
    cpus: dict[str, list[float]] = {"bare": [], "run": []}
    for i in range(repeats):
        for name in ("bare", "run") if i % 2 == 0 else ("run", "bare"):
            cmd = bare_cmd if name == "bare" else fm_run("--out", str(tmp / f"cached{i}"))
            w, c, _ = child(cmd)
            walls[name].append(w)
            cpus[name].append(c)
    for name in ("bare", "run"):
        say(
            f"  {name:4s} wall median {statistics.median(walls[name]):.2f} s   CPU median {statistics.median(cpus[name]):.2f} s"
        )
    rw = statistics.median(walls["run"]) / statistics.median(walls["bare"])
    rc = statistics.median(cpus["run"]) / statistics.median(cpus["bare"])
    say(f"  cached run / bare import: wall {rw:.2f}x, CPU {rc:.2f}x (goal <= 1.3x; {load()})")
    goal("cached default run / bare import (CPU)", rc, 1.3, "{:.2f}x")


def floors(tmp: Path, steps: int, repeats: int) -> None:
    import mujoco

    import fuzzy_mujoco as fm
    from fuzzy_mujoco.config.loader import load_config
    from fuzzy_mujoco.sim.assemble import mj_step_address
    from fuzzy_mujoco.sim.chain import mj_step_loop
    from fuzzy_mujoco.sim.experiment import Experiment

    say(f"## 3. per step over {steps} steps, controller 1 on the arm, whole fm.run calls ({load()})")
    sets = [f"sim.duration={steps * 1e-3}", "sim.timestep=0.001"]
    cfg = load_config(None, sets)
    fm.run(None, [*sets[:1], "sim.duration=0.5"], out=tmp / "floor-warm")  # loads the cache

    def clocks(fn):
        w, c = time.perf_counter(), time.process_time()
        fn()
        return (time.perf_counter() - w) / steps * 1e6, (time.process_time() - c) / steps * 1e6

    try:  # MuJoCo's profiling timers, which a run switches off (absent from a checkout before that)
        from fuzzy_mujoco.sim.mj_stages import timers_off
    except ImportError:
        timers_off = None

    def c_floor(flags: int | None, timers: bool = True):
        plant = Experiment.from_config(cfg).plant
        if flags is not None:
            plant.model.opt.disableflags = flags
        if timers or timers_off is None:
            return clocks(lambda: mujoco.mj_step(plant.model, plant.data, nstep=steps))
        with timers_off():
            return clocks(lambda: mujoco.mj_step(plant.model, plant.data, nstep=steps))

    def compiled_floor():
        plant = Experiment.from_config(cfg).plant
        plant.model.opt.disableflags = 0
        fn = mj_step_address()
        mj_step_loop(fn, plant.model._address, plant.data._address, 1)  # loaded (or compiled) before timing
        return clocks(lambda: mj_step_loop(fn, plant.model._address, plant.data._address, steps))

    def whole(ts: str, i: int):
        return clocks(lambda: fm.run(None, [*sets, f"output.timeseries={ts}"], out=tmp / f"{ts}{i}"))

    rows: dict[str, list[tuple[float, float]]] = {}
    for i in range(repeats):
        for name, fn in (
            ("C floor mj_step(nstep=N)", lambda: c_floor(0)),
            ("C floor, unused stages off", lambda: c_floor(None)),
            *((("C floor, stages and timers off", lambda: c_floor(None, timers=False)),) if timers_off else ()),
            ("compiled bare mj_step loop", compiled_floor),
            ("fm.run, timeseries full", lambda i=i: whole("full", i)),
            ("fm.run, timeseries off", lambda i=i: whole("off", i)),
        ):
            rows.setdefault(name, []).append(fn())
    floor, bare = rows["C floor mj_step(nstep=N)"], rows["compiled bare mj_step loop"]
    say(f"  {'':32s} wall us/step  CPU us/step  wall/Cfloor  CPU/Cfloor  CPU/bare compiled")
    for name, vals in rows.items():
        med = [statistics.median(v[j] for v in vals) for j in (0, 1)]
        r = [statistics.median(v[j] / f[j] for v, f in zip(vals, floor)) for j in (0, 1)]
        rb = statistics.median(v[1] / b[1] for v, b in zip(vals, bare))
        say(f"  {name:32s} {med[0]:12.3f} {med[1]:12.3f} {r[0]:11.2f}x {r[1]:10.2f}x {rb:12.2f}x")
    say(f"  (goals: full <= 1.15x the compiled bare step and the C floor, off <= 1.05x; {load()})")
    if "C floor, stages and timers off" in rows:  # the physics a run really pays for: what the chain costs on top
        same = rows["C floor, stages and timers off"]
        for name in ("fm.run, timeseries full", "fm.run, timeseries off"):
            r = statistics.median(v[1] / f[1] for v, f in zip(rows[name], same))
            extra = statistics.median(v[1] - f[1] for v, f in zip(rows[name], same))
            say(f"  {name} / C floor with the same stages and timers off: {r:.2f}x CPU (+{extra:.2f} us/step)")
    ratio = {n: statistics.median(v[1] / b[1] for v, b in zip(vals, bare)) for n, vals in rows.items()}
    cfloor = {n: statistics.median(v[1] / f[1] for v, f in zip(vals, floor)) for n, vals in rows.items()}
    goal("full series / bare compiled step (CPU)", ratio["fm.run, timeseries full"], 1.15, "{:.2f}x")
    goal("timeseries off / bare compiled step (CPU)", ratio["fm.run, timeseries off"], 1.05, "{:.2f}x")
    goal("whole run, full series / C floor (CPU)", cfloor["fm.run, timeseries full"], 1.15, "{:.2f}x")


def rerun(tmp: Path, repeats: int, long: int) -> None:
    say(f"## 4. rerun save on paper/ex1_controller3 (whole command; {load()})")
    times: dict[str, list[float]] = {"off": [], "save": []}
    cpus: dict[str, list[float]] = {"off": [], "save": []}
    subprocess.run(fm_run("paper/ex1_controller3", "--out", str(tmp / "rr-warm")), check=True)
    for i in range(repeats):
        for mode in ("off", "save") if i % 2 == 0 else ("save", "off"):
            w, c, _ = child(fm_run("paper/ex1_controller3", "--rerun", mode, "--out", str(tmp / f"rr-{mode}{i}")))
            times[mode].append(w)
            cpus[mode].append(c)  # the command's and its writer child's
    m_off, m_save = statistics.median(times["off"]), statistics.median(times["save"])
    c_off, c_save = statistics.median(cpus["off"]), statistics.median(cpus["save"])
    say(
        f"  off {m_off:.2f} s, save {m_save:.2f} s (medians of {repeats}): save adds {100 * (m_save / m_off - 1):+.0f} % (goal <= 20 %)"
    )
    say(f"  CPU (the command and its writer child): off {c_off:.2f} s, save {c_save:.2f} s ({c_save - c_off:+.2f} s; {load()})")
    goal("--rerun save / --rerun off, whole command (wall)", 100 * (m_save / m_off - 1), 20, "{:+.0f} %")
    rss = {}
    for n, dur in (("20 s", 20), (f"{20 * long} s", 20 * long)):
        out = tmp / f"rss{dur}"
        res = subprocess.run(
            [sys.executable, "-c", RSS_CHILD, str(out), str(dur)], check=True, capture_output=True, text=True
        )
        rss[n] = int(res.stdout.split()[-1]) / 1024
    a, b = rss.values()
    say(f"  peak RSS with --rerun save (simulating process): {' / '.join(f'{k} {v:.0f} MB' for k, v in rss.items())} "
        f"({b / a:.2f}x for {long}x the steps; flat = 1.0x; {load()})")  # fmt: skip


@contextlib.contextmanager
def _kernel_cpu():
    """The CPU seconds of the stepping (``extra["timing"]["kernel_cpu_s"]``, the engine's own figure) of
    every run this process makes while the block runs: a 1-worker sweep's runs are this process's threads."""
    from fuzzy_mujoco.sim import engine

    total = {"cpu": 0.0}
    run = engine.run

    def timed(*args, **kwargs):
        res = run(*args, **kwargs)
        total["cpu"] += float(res.extra.get("timing", {}).get("kernel_cpu_s", 0.0))
        return res

    engine.run = timed
    try:
        yield total
    finally:
        engine.run = run


REPEATS_240 = 3  # 240-run sweeps on each worker count
PAIRS_24 = 7  # back-to-back 1- and 2-worker pairs of 24 runs
REPEATS_SMALL = 3  # sweeps of 1000 runs of 100 steps


def sweeps(tmp: Path) -> None:
    """Section 5: the sweep figures (module docstring), through scripts/bench_sweep.py's helpers."""
    sys.path.insert(0, str(ROOT / "scripts"))
    import bench_sweep as bs

    import fuzzy_mujoco as fm

    say(f"## 5. sweeps of Example 1 (local processes, a payload drawn per run; {load()})")
    bs._time(bs._spec(2, 0.01), 2)  # the cache of the chain loaded, the workers' path warm
    steps: list[tuple[float, float]] = []
    for i in range(8):  # the first loads the loop here; the median of the other 7 is a 20 s run's stepping
        res = fm.run("paper/ex1_controller1", ["output.timeseries=off"], out=tmp / f"sweep-one{i}")
        steps += [(float(res.extra["timing"]["kernel_s"]), float(res.extra["timing"]["kernel_cpu_s"]))] * (i > 0)
    kernel, kernel_cpu = (statistics.median(s[k] for s in steps) for k in (0, 1))
    walls: dict[tuple[int, int], float] = {}
    over_own: list[float] = []  # CPU a run beyond the stepping of that very run, in the sweep (ms)
    over_sep: list[float] = []  # the same beyond a separate fm.run's median stepping (ms)
    # 240 runs: three times on each worker count (the overhead's median, the median walls for the efficiency)
    for w in (1, 2):
        ws = []
        for _ in range(REPEATS_240):
            with _kernel_cpu() as k:
                ws.append(bs._time(bs._spec(240, 20.0), w)[0])
            if w == 1:
                over_own.append(1e3 * (bs.CPU["last"] - k["cpu"]) / 240)
                over_sep.append(1e3 * (bs.CPU["last"] / 240 - kernel_cpu))
        walls[240, w] = statistics.median(ws)
        say(f"   240 runs of 20 s on {w} worker{'s' if w > 1 else ' '}  wall {walls[240, w]:6.2f} s   "
            f"{240 / walls[240, w]:6.1f} runs/s (median of {', '.join(f'{v:.2f}' for v in ws)} s; {load()})")  # fmt: skip
    # 24 runs (~0.8 s on 1 worker): one pair moves by 0.6x on this VM, so PAIRS_24 pairs, 1 then 2 workers
    # back to back, the speed-up of each pair, and the median
    ups, w1s, w2s = [], [], []
    for _ in range(PAIRS_24):
        w1s.append(bs._time(bs._spec(24, 20.0), 1)[0])
        w2s.append(bs._time(bs._spec(24, 20.0), 2)[0])
        ups.append(w1s[-1] / w2s[-1])
    walls[24, 1], walls[24, 2], up24 = statistics.median(w1s), statistics.median(w2s), statistics.median(ups)
    say(f"    24 runs of 20 s: 1 worker {walls[24, 1]:.2f} s, 2 workers {walls[24, 2]:.2f} s (medians); speed-up "
        f"{up24:.2f}x, the median of {PAIRS_24} back-to-back pairs: {', '.join(f'{v:.2f}' for v in ups)} ({load()})")  # fmt: skip
    smalls = [bs._time(bs._spec(1000, 0.1), 2)[0] for _ in range(REPEATS_SMALL)]
    small = statistics.median(smalls)
    say(f"  1000 runs of 100 steps on 2 workers  wall {small:6.2f} s (median of "
        f"{', '.join(f'{v:.2f}' for v in smalls)} s; {load()})")  # fmt: skip
    over, over_cpu = 1e3 * (walls[240, 1] / 240 - kernel), statistics.median(over_own)
    say(f"  one 20 s run's stepping {1e3 * kernel:.1f} ms (CPU {1e3 * kernel_cpu:.1f} ms; median of 7 fm.run calls); "
        f"a sweep's CPU a run beyond it {statistics.median(over_sep):.1f} ms, wall {over:.1f} ms (1 worker)")  # fmt: skip
    say(f"  a sweep's CPU a run beyond the stepping of its own runs (the engine's kernel_cpu_s, summed): "
        f"{over_cpu:.1f} ms (median of {', '.join(f'{v:.2f}' for v in over_own)}; 1 worker, 240 runs)")  # fmt: skip
    goal("24 runs of 20 s: 1 worker / 2 workers (wall, median of pairs)", up24, 1.7, "{:.2f}x", at_least=True)
    goal("per-run overhead in a sweep (1 worker, CPU)", over_cpu, 5.0, "{:.1f} ms")
    goal("1000 runs of 100 steps, 2 workers (wall, median)", small, 3.0, "{:.2f} s")
    eff = walls[240, 1] / (2 * walls[240, 2])
    goal("efficiency on 2 workers, 240 runs of 20 s (median walls)", eff, 0.9, "{:.2f}", at_least=True)


def summary(doc: Path | None) -> None:
    say(f"## summary: issue 19's figures ({load()})")
    rows = ["| figure | measured | goal | met |", "| --- | --- | --- | --- |"]
    rows += [f"| {f} | {m} | {g} | {'yes' if ok else 'no'} |" for f, m, g, ok in SUMMARY]
    for r in rows:
        say("  " + r)
    if doc is not None and doc.exists():
        text = doc.read_text(encoding="utf-8")
        begin, end = "<!-- bench_speed:begin -->", "<!-- bench_speed:end -->"
        if begin in text and end in text:
            head, _, rest = text.partition(begin)
            _, _, tail = rest.partition(end)
            stamp = f"`python scripts/bench_speed.py`, {time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, {load()}:"
            doc.write_text(f"{head}{begin}\n{stamp}\n\n" + "\n".join(rows) + f"\n{end}{tail}", encoding="utf-8")


RSS_CHILD = """
import resource, sys
from fuzzy_mujoco.cli.main import main
main(["run", "--quiet", "--rerun", "save", "--out", sys.argv[1], "--set", "sim.duration=" + sys.argv[2]])
print(resource.getrusage(resource.RUSAGE_SELF).ru_maxrss)
"""


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--steps", type=int, default=200_000)
    ap.add_argument("--repeats", type=int, default=5)
    ap.add_argument("--long", type=int, default=10, help="steps factor of the long rerun memory run")
    ap.add_argument("--controllers", default="direct,indirect,nussbaum,smc")
    ap.add_argument("--cold-repeats", type=int, default=3, help="cold starts, each into a fresh cache (median)")
    ap.add_argument("--skip", default="", help="comma list of cold, cached, floor, rerun, sweep")
    ap.add_argument("--out", type=Path, help="also write the figures to this file")
    ap.add_argument("--doc", type=Path, help="write the summary table into this file's bench_speed markers")
    args = ap.parse_args(argv)
    skip = set(filter(None, args.skip.split(",")))
    say(f"# scripts/bench_speed.py {' '.join(argv or sys.argv[1:])}  ({time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}, "
        f"{os.cpu_count()} cores, {load()})")  # fmt: skip
    # the package's .pyc files, as `pip install .` writes them: with PYTHONDONTWRITEBYTECODE=1 an editable
    # install would otherwise compile ~120 modules from source in every process (~0.15 s of a cached run)
    import compileall

    compileall.compile_dir(str(ROOT / "fuzzy_mujoco"), quiet=1)
    say(
        f"  (the package's bytecode compiled first, as an install does; PYTHONDONTWRITEBYTECODE={os.environ.get('PYTHONDONTWRITEBYTECODE', '')!r})"
    )
    tmp = Path(tempfile.mkdtemp(prefix="fm-bench-speed-"))
    try:
        if "cold" not in skip:
            cold(tmp, args.controllers.split(","), args.cold_repeats)
        if "cached" not in skip:
            cached(tmp, args.repeats)
        if "floor" not in skip:
            floors(tmp, args.steps, args.repeats)
        if "rerun" not in skip:
            rerun(tmp, args.repeats, args.long)
        if "sweep" not in skip:
            sweeps(tmp)
        summary(args.doc)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    if args.out:
        args.out.write_text("\n".join(LINES) + "\n", encoding="utf-8")
    return 0


if __name__ == "__main__":
    sys.exit(main())
