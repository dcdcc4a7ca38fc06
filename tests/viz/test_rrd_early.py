"""``fuzzy-mujoco run --rerun save`` starts the writer child before it imports the simulation, hands it to
the run's sink, and kills it when the run fails to start (it has written nothing)."""

from __future__ import annotations

from fuzzy_mujoco import api
from fuzzy_mujoco.cli.main import main
from fuzzy_mujoco.viz import rrd_writer


def _record(monkeypatch) -> tuple[list[str], list]:
    events: list[str] = []
    procs: list = []
    spawn, probe = rrd_writer._spawn, api.configs.load_plan

    def spawning(env=None):
        events.append("spawn")
        procs.append(spawn(env))
        return procs[-1]

    def probing(*a, **kw):
        events.append("load config")
        return probe(*a, **kw)

    monkeypatch.setattr(rrd_writer, "_spawn", spawning)
    monkeypatch.setattr(api.configs, "load_plan", probing)
    return events, procs


def test_the_writer_child_starts_before_the_config_is_read_and_writes_the_run(tmp_path, monkeypatch):
    events, procs = _record(monkeypatch)
    out = tmp_path / "r"
    argv = ["run", "--quiet", "--rerun", "save", "--out", str(out), "--set", "sim.duration=0.05"]
    assert main(argv) == 0
    assert events[0] == "spawn" and events.count("spawn") == 1  # the sink took the early child
    assert procs[0].returncode == 0 and (out / "run.rrd").stat().st_size > 0
    assert rrd_writer._EARLY == []


def test_a_run_that_fails_to_start_kills_the_early_child_and_leaves_nothing(tmp_path, monkeypatch):
    events, procs = _record(monkeypatch)
    out = tmp_path / "bad"
    assert main(["run", "--quiet", "--rerun", "save", "--out", str(out), "--set", "sim.duration=-1"]) == 2
    assert events[0] == "spawn" and len(procs) == 1
    assert procs[0].poll() is not None  # ended (killed while it imported rerun)
    assert rrd_writer._EARLY == [] and not out.exists()


def test_other_modes_start_no_writer_child(tmp_path, monkeypatch):
    events, _ = _record(monkeypatch)
    assert main(["run", "--quiet", "--rerun", "off", "--out", str(tmp_path / "o"), "--set", "sim.duration=0.05"]) == 0
    assert "spawn" not in events
