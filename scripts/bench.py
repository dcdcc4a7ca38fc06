"""Cost per physics step of the closed loop against the cost of the physics alone (see README, "Engines, speed and profiling").

Measured in one process, per physics step, median of ``--repeats`` runs after a warm-up:

1. the floor: a bare Python loop of ``mujoco.mj_step`` on the same compiled model (and the same loop
   compiled, calling MuJoCo's C ``mj_step`` from numba);
2. the full closed loop (the compiled signal chain) of each controller on both plants, in-memory
   recording, rerun off;
3. the same with rerun saving to a file (``RerunSink("save")``);
4. controller 3 on the arm as the rule base grows (3, 5, 7 triangular sets per input: 243 + 81,
   3125 + 625, 16807 + 2401 rules);
5. the example third-party plugin (``examples/custom_controller``, a PID law), installed with pip into a
   temporary directory when it is not importable, compiled like the built-ins;
6. the baselines (issue 11): ``pd``, ``computed_torque`` (on both plants; it calls ``mj_inverse``, about
   one more ``mj_step``, so expect about 2× the floor) and ``smc``.
7. the realism stages (issue 11), one row per stage switched on over controller 1 on the arm
   (:data:`STAGES`), and all of them at once, each also as a ratio to the nominal row measured in the
   same process (``ratio_to_nominal``). ``--stages`` measures only these rows and the nominal one.

Each repeat measures the floor and the case back to back and ``ratio_to_floor`` is the median of the
per-repeat ratios, which cancels most of the drift of a shared machine. The closed-loop figure is the
chain's own loop time (``RunResult.wall_time``: the chunks and the recorder's copies); ``run_us`` adds
building the experiment's arrays and the metrics (once per run). The interpreted path (the same chain run
by CPython) is timed once on a short run for scale. The first run (numba compiling the chain into an
empty cache) and a cached run of ``python -m fuzzy_mujoco run --quiet`` on the defaults are timed in
fresh subprocesses.

Usage::

    python scripts/bench.py [--steps 50000] [--repeats 7] [--json [bench.json]]   (--json alone: stdout)
    python scripts/bench.py --stages [--steps 50000] [--repeats 7]             (the realism rows only)
    python scripts/bench.py --memory [--long 6000] [--e2e-duration 300] [--no-sweep]   (issue 10's figures)
    python scripts/bench.py --controller NAME [--plant arm]   (one controller; bounds checks on vs off)
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

# One BLAS thread: building a controller with a large rule base calls numpy reductions that wake OpenBLAS's
# worker threads, which then spin for ~0.1 s and, on a 2-core machine, slow the next measurement by up to 60%.
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import mujoco  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "scripts"))

from fuzzy_mujoco.config.loader import load_config  # noqa: E402
from fuzzy_mujoco.sim import engine  # noqa: E402
from fuzzy_mujoco.sim.assemble import mj_step_address  # noqa: E402
from fuzzy_mujoco.sim.experiment import Experiment  # noqa: E402

DT = 1e-4  # s: the 0.1 ms step (controller 3 on the arm diverges at 1 ms)
CONTROLLERS = ("direct", "indirect", "nussbaum")
BASELINES = (("arm", "pd"), ("arm", "computed_torque"), ("academic", "computed_torque"), ("arm", "smc"),
             ("academic", "smc"))
PLANTS = ("arm", "academic")


STAGES: dict[str, list[str]] = {
    "sensor noise": ["sensor.noise.std=1e-3"],
    "sensor 14-bit+difference": ["sensor.quantization=3.8349519697141e-4", "sensor.velocity=difference",
                                 "sensor.velocity_cutoff=100"],
    "controller.period 1 ms": ["controller.period=1e-3"],
    "actuator.delay 2 ms": ["actuator.delay=2e-3"],
    "actuator.time_constant": ["actuator.time_constant=5e-3"],
    "frictionloss 0.5": ["plant.params.frictionloss=0.5"],
    "damping+armature": ["plant.params.damping=0.1", "plant.params.armature=0.01"],
    "payload 1 kg": ["plant.payload.mass=1.0"],
    "event (payload)": ["events=[{t: 1.0, set: {plant.payload.mass: 1.0}}]"],
    "reference multisine": ["reference.type=multisine",
                            "reference.terms=[{amplitude: 1, frequency: 1}, {amplitude: 0.2, frequency: 3}]"],
    "reference step": ["reference.type=step", "reference.steps=[{t: 1.0, value: 0.5}]"],
    "disturbance list+white": ["disturbance=[{type: square}, {type: white, std: 0.1}]"],
}
"""Realism rows: overrides over controller 1 on the arm (the realism keys, issue 11)."""


def _cfg(plant: str, controller: str, steps: int, n_sets: int | None = 3, extra: tuple[str, ...] = ()):
    sets = [f"controller.fuzzy.universe.n_sets={n_sets}"] if n_sets else []
    return load_config(None, [f"plant.type={plant}", f"controller.type={controller}", f"sim.timestep={DT}",
                              f"sim.duration={steps * DT}", *sets, *extra])


def stage_cases(steps: int, reps: int) -> dict[str, dict]:
    """The nominal arm/direct row, one row per realism stage on, and all stages on (ratios in one process)."""
    cases = {"arm/direct (nominal)": measure(_cfg("arm", "direct", steps), steps, reps)}
    rows = dict(STAGES)
    rows["all stages on"] = [o for k, v in STAGES.items() if k != "reference step" for o in v]
    for name, extra in rows.items():
        cases[f"arm/direct+{name}"] = measure(_cfg("arm", "direct", steps, extra=tuple(extra)), steps, reps)
    base = cases["arm/direct (nominal)"]["ratio_to_floor"]
    for c in cases.values():  # through the floor ratios, which cancel the machine's drift between the cases
        c["ratio_to_nominal"] = c["ratio_to_floor"] / base
    return cases


def _example_plugin(tmp: str) -> None:
    """Make the example plugin importable (pip install --target tmp when it is not installed)."""
    import importlib

    try:
        import fm_example_pid  # noqa: F401
        return
    except ImportError:
        pass
    subprocess.run([sys.executable, "-m", "pip", "install", "-q", "--no-deps", "--target", tmp,
                    str(ROOT / "examples" / "custom_controller")], check=True)
    sys.path.insert(0, tmp)
    importlib.invalidate_caches()


def _fresh(cfg) -> tuple[mujoco.MjModel, mujoco.MjData]:
    """The model and data of a new experiment: the same compiled model, reset to the run's x0."""
    plant = Experiment.from_config(cfg).plant
    return plant.model, plant.data


def _python_floor(cfg, steps: int, cpu: bool = False) -> float:
    model, data = _fresh(cfg)
    step = mujoco.mj_step
    clock = time.thread_time if cpu else time.perf_counter
    t = clock()
    for _ in range(steps):
        step(model, data)
    return (clock() - t) / steps * 1e6


def _compiled_floor(cfg, steps: int) -> float:
    from fuzzy_mujoco.sim.chain import mj_step_loop

    model, data = _fresh(cfg)
    fn = mj_step_address()
    t = time.perf_counter()
    mj_step_loop(fn, model._address, data._address, steps)
    return (time.perf_counter() - t) / steps * 1e6


def _closed_loop(cfg, rerun_dir: str | None) -> tuple[float, float, str, float]:
    """(loop µs/step, whole-run µs/step, status, loop CPU µs/step) of one compiled run (prebuilt experiment)."""
    exp = Experiment.from_config(cfg)
    sinks = ()
    if rerun_dir is not None:
        from fuzzy_mujoco.viz.rerun_log import RerunSink

        fd, path = tempfile.mkstemp(suffix=".rrd", dir=rerun_dir)
        os.close(fd)
        sinks = (RerunSink("save", path=path),)
    t = time.perf_counter()
    res = engine.run(cfg, experiment=exp, sinks=sinks, engine="compiled")
    for s in sinks:
        s.close()  # the flush to disk belongs to the cost of saving
    whole = time.perf_counter() - t
    n = max(1, res.metrics["n_steps"])
    return res.wall_time / n * 1e6, whole / n * 1e6, res.status, res.extra["timing"]["kernel_cpu_s"] / n * 1e6


def measure(cfg, steps: int, repeats: int, rerun_dir: str | None = None) -> dict:
    _closed_loop(cfg, rerun_dir)  # warm-up (loads the kernels, touches the buffers)
    _python_floor(cfg, min(steps, 5000))
    loop, whole, floor, ratio, cpu_ratio = [], [], [], [], []
    status = ""
    for _ in range(repeats):
        f = _python_floor(cfg, steps)
        fc = _python_floor(cfg, steps, cpu=True)
        lo, wh, status, cpu = _closed_loop(cfg, rerun_dir)
        loop.append(lo)
        whole.append(wh)
        floor.append(f)
        ratio.append(lo / f)
        cpu_ratio.append(cpu / fc)
    return {
        "us_per_step": statistics.median(loop),
        "ratio_to_floor": statistics.median(ratio),
        "cpu_ratio_to_floor": statistics.median(cpu_ratio),
        "run_us_per_step": statistics.median(whole),
        "per_run_ms": statistics.median(w - lo for w, lo in zip(whole, loop)) * steps * 1e-3,
        "floor_us_per_step": statistics.median(floor),
        "status": status,
        "rules": [int(b.n_rules) for b in getattr(Experiment.from_config(cfg).controller, "bases", [])],
    }


def interpreted_cost(cfg, steps: int = 1000) -> float:
    """µs/step of the same chain run by CPython (``sim.engine: interpreted``), on a short run."""
    cfg = dict(cfg)
    cfg["sim"] = dict(cfg["sim"], duration=steps * DT)
    res = engine.run(cfg, engine="interpreted")
    return res.wall_time / max(1, res.metrics["n_steps"]) * 1e6


def compile_times() -> dict:
    """Wall time of ``python -m fuzzy_mujoco run --quiet --out DIR`` on the defaults: first with an empty
    numba cache (it compiles the chain), then twice from the cache."""
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        env = dict(os.environ, NUMBA_CACHE_DIR=os.path.join(tmp, "cache"),
                   PYTHONPATH=os.pathsep.join([str(ROOT), os.environ.get("PYTHONPATH", "")]))
        for label in ("fresh_cache", "cached", "cached_again"):
            t = time.perf_counter()
            subprocess.run([sys.executable, "-m", "fuzzy_mujoco", "run", "--quiet", "--out",
                            os.path.join(tmp, label)], env=env, check=True, capture_output=True)
            out[label] = {"wall_s": time.perf_counter() - t}
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--steps", type=int, default=50000, help="physics steps per timed run (default 50000)")
    ap.add_argument("--repeats", type=int, default=7, help="timed runs per case, >= 5 (default 7)")
    ap.add_argument("--json", nargs="?", const="-", help="write the figures as JSON to this file (- or no value: stdout)")
    ap.add_argument("--no-compile-probe", action="store_true", help="skip the fresh-cache subprocesses")
    ap.add_argument("--memory", nargs=argparse.REMAINDER, metavar="ARGS",
                    help="instead: the flat-memory section (scripts/bench_memory.py: end-to-end ratio of a long "
                         "run, fixed cost per run in a sweep, peak RSS 20 s vs 6000 s, sweep throughput); "
                         "ARGS go to it, e.g. --memory --long 600 --no-sweep")
    ap.add_argument("--stages", action="store_true", help="only the realism stage rows (and the nominal one)")
    ap.add_argument("--controller", help="instead: this controller alone, bounds checks on and off "
                    "(scripts/bench_plugin.py)")
    ap.add_argument("--plant", default="arm", help="with --controller: the plant (default arm)")
    args = ap.parse_args(argv)
    if args.controller:
        import bench_plugin

        return bench_plugin.main(["--controller", args.controller, "--plant", args.plant, "--steps", str(args.steps),
                                  "--repeats", str(args.repeats)])
    if args.memory is not None:
        sys.path.insert(0, str(ROOT / "scripts"))
        import bench_memory

        bench_memory.main(args.memory)
        return 0
    steps, reps = args.steps, max(5, args.repeats)
    if args.stages:
        return _print_stages(stage_cases(steps, reps), steps, reps, args.json)
    cases: dict[str, dict] = {}
    floors: dict[str, dict] = {}
    for plant in PLANTS:
        cfg = _cfg(plant, "direct", steps)
        _compiled_floor(cfg, 1000)
        py = [_python_floor(cfg, steps) for _ in range(reps)]
        cc = [_compiled_floor(cfg, steps) for _ in range(reps)]
        floors[plant] = {"python_us_per_step": statistics.median(py), "compiled_us_per_step": statistics.median(cc)}
    with tempfile.TemporaryDirectory() as tmp:
        for plant in PLANTS:
            for ctrl in CONTROLLERS:
                cfg = _cfg(plant, ctrl, steps)
                r = measure(cfg, steps, reps)
                r["interpreted_us_per_step"] = interpreted_cost(cfg, 300 if ctrl == "nussbaum" else 1000)
                cases[f"{plant}/{ctrl}"] = r
                cases[f"{plant}/{ctrl}+rerun"] = measure(cfg, steps, reps, rerun_dir=tmp)
        for n in (3, 5, 7):
            cases[f"arm/nussbaum/{n}sets"] = measure(_cfg("arm", "nussbaum", steps, n), steps, reps)
        _example_plugin(tmp)
        cfg = _cfg("arm", "example_pid", steps, None)
        r = measure(cfg, steps, reps)
        r["interpreted_us_per_step"] = interpreted_cost(cfg)
        cases["arm/example_pid (plugin)"] = r
        for plant, ctrl in BASELINES:  # section 6: the baselines of issue 11
            cfg = _cfg(plant, ctrl, steps, None)
            r = measure(cfg, steps, reps)
            r["interpreted_us_per_step"] = interpreted_cost(cfg)
            cases[f"{plant}/{ctrl}"] = r
    cases.update(stage_cases(steps, reps))
    base = cases["arm/nussbaum/3sets"]["ratio_to_floor"]
    for n in (3, 5, 7):  # through the floor ratios, which cancel the machine's drift between the cases
        c = cases[f"arm/nussbaum/{n}sets"]
        c["ratio_to_3sets"] = c["ratio_to_floor"] / base
    compile_info = None if args.no_compile_probe else compile_times()

    print(f"floor (bare mj_step loop), µs/step, dt = {DT:g} s, {steps} steps, median of {reps}:")
    for plant, f in floors.items():
        print(f"  {plant:9s} python {f['python_us_per_step']:.2f}   compiled {f['compiled_us_per_step']:.2f}")
    print()
    print(f"{'case':24s} {'rules':>11s} {'µs/step':>8s} {'×floor':>7s} {'cpu×fl':>7s} {'run µs':>7s} {'+ms/run':>8s} "
          f"{'interp µs':>9s}  status")
    for name, c in cases.items():
        rules = "+".join(map(str, c["rules"]))
        ref = f"{c['interpreted_us_per_step']:9.0f}" if "interpreted_us_per_step" in c else " " * 9
        extra = f"  ({c['ratio_to_3sets']:.2f}× 3 sets)" if "ratio_to_3sets" in c else ""
        print(f"{name:24s} {rules:>11s} {c['us_per_step']:8.2f} {c['ratio_to_floor']:7.2f} {c['cpu_ratio_to_floor']:7.2f} "
              f"{c['run_us_per_step']:7.2f} {c['per_run_ms']:8.1f} {ref}  {c['status']}{extra}")
    print("µs/step: the loop (RunResult.wall_time); ×floor: wall, cpu×fl: thread CPU time of the loop over that of "
          "the floor (robust to a loaded machine); run µs: the whole engine.run call (+ sink close), whose "
          "fixed part per run is +ms/run (recorder, packing, metrics, the plant's sign report).")
    if compile_info:
        print()
        for label, v in compile_info.items():
            print(f"python -m fuzzy_mujoco run --quiet (defaults), {label:12s}: {v['wall_s']:.2f} s wall")
    if args.json:
        text = json.dumps({"dt": DT, "steps": steps, "repeats": reps, "floor": floors, "cases": cases,
                           "compile": compile_info}, indent=2)
        if args.json == "-":
            print(text)
        else:
            Path(args.json).write_text(text)
    return 0


def _print_stages(cases: dict[str, dict], steps: int, reps: int, json_to: str | None) -> int:
    print(f"realism stages over controller 1 on the arm, dt = {DT:g} s, {steps} steps, median of {reps}:")
    print(f"{'case':40s} {'µs/step':>8s} {'×floor':>7s} {'cpu×fl':>7s} {'×nominal':>9s}  status")
    for name, c in cases.items():
        print(f"{name:40s} {c['us_per_step']:8.2f} {c['ratio_to_floor']:7.2f} {c['cpu_ratio_to_floor']:7.2f} "
              f"{c['ratio_to_nominal']:9.3f}  {c['status']}")
    if json_to:
        text = json.dumps({"dt": DT, "steps": steps, "repeats": reps, "cases": cases}, indent=2)
        if json_to == "-":
            print(text)
        else:
            Path(json_to).write_text(text)
    return 0


if __name__ == "__main__":
    sys.exit(main())
