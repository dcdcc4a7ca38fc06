"""The loader is the only reader of the config (issue 18): no raw read of the run config below ``config/``,
every stage built once per run into the :class:`~fuzzy_mujoco.sim.run_plan.RunPlan`, one source of the step."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.config.loader import load_config, load_plan
from fuzzy_mujoco.config.plan_builder import build_plan
from fuzzy_mujoco.sim.assemble import assemble
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.sim.experiment import Experiment

PKG = Path(fm.__file__).resolve().parent

RAW_READ = re.compile(r"""\bcfg\s*(\[|\.get\()|\[\s*["'](sim|timestep)["']\s*\]""")
"""``cfg[...]``, ``cfg.get(...)`` (also ``self.cfg[...]``, ``exp.cfg[...]``), and any ``["sim"]`` or
``["timestep"]`` subscript: how a module would read the run config dict instead of its plan."""

READ_BACK = ("viz/plot_text.py", "cli/run.py")
"""A finished run's config read back: the titles of its plots (``viz/plot_text.py``), the units of the CLI's
summary line (``cli/run.py``; its progress-bar probe reads the plan)."""

COMPOSERS = ("study/conditions.py", "study/benchmark_suite.py")
"""The benchmark writes the raw config trees of its runs (``tree["sim"] = ...``): the loader's input, which it
composes, not a run's config that it reads."""


def raw_reads(pkg: Path = PKG, allowed: tuple[str, ...] = ("config/",)) -> list[str]:
    """``file:line`` of every raw read of the config below ``pkg`` outside ``allowed`` (comments skipped)."""
    hits = []
    for path in sorted(pkg.rglob("*.py")):
        rel = path.relative_to(pkg).as_posix()
        if rel.startswith(allowed):
            continue
        for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1):
            code = line.split("#", 1)[0]
            if RAW_READ.search(code):
                hits.append(f"{rel}:{i}: {line.strip()}")
    return hits


def test_no_raw_read_of_the_run_config_below_config():
    assert raw_reads(allowed=("config/", *READ_BACK, *COMPOSERS)) == []


def test_the_allow_list_names_only_files_that_still_read():
    """An emptied file leaves the list (so the list only shrinks to nothing)."""
    still = {h.split(":")[0] for h in raw_reads()}
    stale = [f for f in (*READ_BACK, *COMPOSERS) if f not in still]
    assert stale == [], f"these no longer read the config: remove them from the allow-lists: {stale}"


def test_the_grep_finds_a_new_raw_read(tmp_path):
    pkg = tmp_path / "fuzzy_mujoco"
    (pkg / "sim").mkdir(parents=True)
    (pkg / "config").mkdir()
    (pkg / "sim" / "a.py").write_text('dt = cfg["sim"]["timestep"]\n# cfg["x"] in a comment\n')
    (pkg / "sim" / "b.py").write_text('def f(exp):\n    return exp.cfg.get("events")\n')
    (pkg / "sim" / "c.py").write_text('def f(sim):\n    return sim["timestep"]\n')
    (pkg / "config" / "loader.py").write_text('dt = cfg["sim"]["timestep"]\n')
    assert [h.split(": ")[0] for h in raw_reads(pkg)] == ["sim/a.py:1", "sim/b.py:2", "sim/c.py:2"]


CSV_ROWS = "\n".join(
    ", ".join(repr(float(v)) for v in (a, np.sin(a), np.cos(a), np.cos(a), -np.sin(a), -np.sin(a), -np.cos(a)))
    for a in np.linspace(0.0, 0.3, 31)
)
ALL_ON = [
    "sim.duration=0.05",
    "controller.type=pd",
    "controller.period=0.002",
    "sensor.noise.std=1e-3",
    "actuator.delay=0.002",
    "actuator.time_constant=0.005",
    "disturbance=[{type: square}, {type: white, std: 0.1}]",
    "events=[{t: 0.02, set: {plant.payload.mass: 1.0}}]",
]


def _counting(monkeypatch, module, name, counts):
    real = getattr(module, name)

    def counted(*args, **kwargs):
        counts[name] = counts.get(name, 0) + 1
        return real(*args, **kwargs)

    monkeypatch.setattr(module, name, counted)


def test_one_run_builds_every_stage_once_and_parses_its_csv_once(tmp_path, monkeypatch):
    """fm.run of a config with every realism stage on: each builder runs once (it ran three times: at load,
    in Experiment and in the assembler), the CSV of ``reference.type: file`` is read once."""
    from fuzzy_mujoco.config import plan_builder
    from fuzzy_mujoco.plants import unmodelled
    from fuzzy_mujoco.sim import actuators, disturbances, reference_build, sensors

    (tmp_path / "yd.csv").write_text("t, yd1, yd2, yd1_dot, yd2_dot, yd1_ddot, yd2_ddot\n" + CSV_ROWS + "\n")
    (tmp_path / "run.yaml").write_text("reference: {type: file, file: yd.csv}\n")
    counts: dict[str, int] = {}
    for module, name in (
        (reference_build, "reference_table"),
        (actuators, "make_actuator"),
        (sensors, "make_sensor"),
        (disturbances, "make_disturbance"),
        (unmodelled, "event_schedule"),
        (plan_builder, "make_actuator"),  # the plan builder's own names of them (imported at its top)
        (plan_builder, "make_sensor"),
        (plan_builder, "make_disturbance"),
    ):
        _counting(monkeypatch, module, name, counts)
    r = fm.run(tmp_path / "run.yaml", ALL_ON)
    assert r.status == "completed" and r.metrics["n_steps"] == 50
    assert counts == dict.fromkeys(
        ("reference_table", "make_actuator", "make_sensor", "make_disturbance", "event_schedule"), 1
    )


def test_a_run_builds_no_python_views_it_does_not_use(monkeypatch):
    """Experiment's Tracker and disturbance view (for tests and plots) are built on first use, not per run."""
    from fuzzy_mujoco.sim import experiment

    built: list[str] = []
    real_tracker = experiment.Tracker

    def spy_tracker(*a, **k):
        built.append("tracker")
        return real_tracker(*a, **k)

    monkeypatch.setattr(experiment, "Tracker", spy_tracker)
    monkeypatch.setattr(experiment, "build_disturbance", lambda plan: built.append("disturbance"))
    exp = Experiment.from_config(load_config(overrides=["sim.duration=0.01"]))
    assert run(exp.plan, experiment=exp).status == "completed" and built == []
    obs = exp.tracker.observe(0.0, exp.plant.state())
    assert built == ["tracker"] and obs.e.shape == (2,)


def test_the_step_has_one_source():
    """``sim.timestep`` → the plan → the plant's mjModel.opt.timestep and the loop's dt (the same double)."""
    plan = load_plan(overrides=["sim.timestep=0.0005", "sim.duration=0.01"])
    exp = Experiment.from_config(plan)
    asm = assemble(exp, compiled=False, chunk=4)
    assert plan.sim.timestep == exp.plant.model.opt.timestep == asm.params.loop.dt == 0.0005
    assert plan.sim.n_steps == 20


def test_a_plan_runs_twice_the_same(monkeypatch):
    """A plan is a blueprint: each run gets its own copy of the stages' state (the delay line, the random
    streams' counters, the events' cursor), so the second run of one plan equals the first bit for bit."""
    plan = build_plan(load_config(overrides=ALL_ON))
    a, b = run(plan, engine="interpreted"), run(plan, engine="interpreted")
    assert a.status == b.status == "completed"
    for key in ("x", "u", "d", "e_sensed"):
        np.testing.assert_array_equal(a.series[key], b.series[key])
    assert np.any(a.series["d"] != 0.0)


def test_load_config_is_the_plan_s_config():
    notices: list[str] = []
    plan = load_plan(overrides=["sim.duration=0.1", "output.rerun_every=3"], notices=notices)
    cfg = load_config(overrides=["sim.duration=0.1", "output.rerun_every=3"])
    assert plan.cfg == cfg and plan.output.rerun_every == 3 and plan.sim.duration == 0.1
    assert plan.controller_type == cfg["controller"]["type"] and plan.info.p == 2


def test_the_plant_s_model_steps_the_plan_s_step(monkeypatch):
    """A plant whose MJCF keeps a step of its own still steps ``sim.timestep``: the loop's dt and MuJoCo's
    ``opt.timestep`` cannot disagree."""
    from fuzzy_mujoco.plants.arm import ArmPlant

    real = ArmPlant.__init__
    monkeypatch.setattr(
        ArmPlant, "__init__", lambda self, params, d, timestep, integ: real(self, params, d, 0.002, integ)
    )
    plan = load_plan(overrides=["sim.timestep=0.001", "sim.duration=0.01"])
    exp = Experiment.from_config(plan)
    assert exp.plant.model.opt.timestep == plan.sim.timestep == 0.001
    t = run(plan, experiment=exp).series["t"]
    assert len(t) == 10 and np.diff(t) == pytest.approx(np.full(9, 0.001))  # MuJoCo's clock at the plan's step
