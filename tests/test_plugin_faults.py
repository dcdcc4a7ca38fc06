"""A plugin's faults are the plugin's: one line naming it, its entry point, package and stage; exit 2;
no memory corruption; the rows before a mid-run fault kept.

One fixture package (tests/plugin_fixtures/fm_broken.py) holds a broken controller per defect of issue 17,
installed on a temporary path as the distribution ``fm-broken`` with one entry point each.
"""

from __future__ import annotations

import os
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

import fuzzy_mujoco as fm
from fuzzy_mujoco.api import catalog
from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import controller as registry
from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError, PluginError
from fuzzy_mujoco.sim.engine import run
from tests.support.cli import child_env
from tests.support.cli import cli as fm_cli

FIXTURE = Path(__file__).resolve().parent / "plugin_fixtures" / "fm_broken.py"
ENTRY_POINTS = {
    "faulty": "Faulty",
    "bad_signature": "BadSignature",
    "no_stage": "NoStage",
    "writes_u2": "WritesU2",
    "writes_four_diags": "WritesFourDiagnostics",
    "mutates_state": "MutatesState",
    "build_none": "BuildNone",
    "build_none_no_torque": "BuildNoneNoTorque",
    "build_dict": "BuildReturnsDict",
    "misspelled": "Misspelled",
    "undeclared": "Undeclared",
    "list_keys": "ListKeys",
    "init_raises": "InitRaises",
    "needs_python": "NeedsPython",
}


@pytest.fixture(scope="module")
def broken(tmp_path_factory):
    """The fixture package on sys.path with its dist-info (one entry point per broken controller)."""
    root = tmp_path_factory.mktemp("broken")
    shutil.copy(FIXTURE, root / "fm_broken.py")
    dist = root / "fm_broken-0.1.dist-info"
    dist.mkdir()
    (dist / "METADATA").write_text("Metadata-Version: 2.1\nName: fm-broken\nVersion: 0.1\n")
    lines = [f"{name} = fm_broken:{cls}" for name, cls in ENTRY_POINTS.items()]
    lines.append("missing_module = fm_no_such_module:Controller")
    plants = "[fuzzy_mujoco.plants]\nmissing_plant = fm_no_such_plant:Plant\n"
    (dist / "entry_points.txt").write_text("[fuzzy_mujoco.controllers]\n" + "\n".join(lines) + "\n" + plants)
    sys.path.insert(0, str(root))
    yield root
    sys.path.remove(str(root))
    sys.modules.pop("fm_broken", None)
    for name in [*ENTRY_POINTS, "missing_module"]:
        registry._REGISTRY.pop(name, None)


def cfg(name, *sets, duration=0.2):
    return load_config(overrides=[f"controller.type={name}", f"sim.duration={duration}", *sets])


def cli(root, *args):
    env = child_env(root)
    return fm_cli(*args, env=env, timeout=300)


def one_line_exit_2(proc, *words):
    err = proc.stderr.strip()
    assert proc.returncode == 2, proc.stderr
    assert len(err.splitlines()) == 1 and "internal error" not in err and "Traceback" not in err, err
    for w in words:
        assert w in err, err
    return err


def test_plugin_error_is_a_fuzzy_mujoco_error_exported_as_fm():
    assert fm.PluginError is PluginError and issubclass(PluginError, FuzzyMujocoError)


def test_entry_point_naming_a_missing_module(broken):
    with pytest.raises(PluginError) as info:
        registry.get_controller_class("missing_module")
    text = str(info.value)
    assert "'missing_module'" in text and "fm_no_such_module:Controller" in text and "package fm-broken" in text
    assert "stage import" in text and "ModuleNotFoundError" in text and "\n" not in text
    lines = catalog.plugin_status("controller")
    marked = {s.name: s.problem for s in lines}
    assert "ModuleNotFoundError" in marked["missing_module"] and marked["faulty"] == ""
    assert "undeclared" in marked and "kq" in marked["undeclared"]


def test_wrong_stage_signature_is_one_line_exit_2(broken, tmp_path):
    with pytest.raises(PluginError, match=r"stage torque: .*five_arg_torque\(cp, cs, sig, u, diag\).*expected "
                                          r"torque\(params, state, t, sig, u, diag\)"):
        run(cfg("bad_signature"))
    proc = cli(broken, "run", "--set", "controller.type=bad_signature", "--out", str(tmp_path / "r"))
    one_line_exit_2(proc, "'bad_signature'", "fm_broken:BadSignature", "fm-broken", "stage torque")
    assert not (tmp_path / "r").exists()  # a failed start leaves nothing behind


def test_exception_mid_run_fails_at_its_time_and_keeps_the_rows(broken, tmp_path):
    c = cfg("faulty", "controller.mode=1", "controller.t_fault=0.1", duration=0.3)
    for engine in ("interpreted", "compiled"):
        res = run(c, engine=engine)
        assert res.status == "failed" and res.extra["engine"] == engine
        assert "ValueError" in res.message and "gain schedule exhausted" in res.message
        assert "'faulty'" in res.message and "t = 0.1 s" in res.message
        n = len(res.series["t"])
        assert n == 100 and res.series["t"][-1] == pytest.approx(0.099)  # every row before the fault
        np.testing.assert_allclose(res.series["u"], 50.0 * res.series["e"], rtol=1e-12)
        assert res.series["count"][-1] == 99.0
    proc = cli(broken, "run", "--set", "controller.type=faulty", "--set", "controller.mode=1",
               "--set", "controller.t_fault=0.1", "--set", "sim.duration=0.3", "--out", str(tmp_path / "r"))
    assert proc.returncode == 2 and "internal error" not in proc.stderr, proc.stderr
    metrics = (tmp_path / "r" / "metrics.json").read_text()
    assert '"status": "failed"' in metrics and "gain schedule exhausted" in metrics


def test_out_of_bounds_u_is_refused_before_it_runs_compiled(broken, tmp_path):
    with pytest.raises(PluginError, match=r"'writes_u2'.*stage torque: raised IndexError.*expected .*u\[0\.\.1\]"):
        run(cfg("writes_u2"), engine="compiled")
    with pytest.raises(fm.PluginError, match="'writes_u2'"):  # the API: the same error, nothing written
        fm.run(None, {"controller.type": "writes_u2", "sim.engine": "compiled"}, out=tmp_path / "r")
    assert not (tmp_path / "r").exists()


def test_the_verdict_is_cached_by_source(broken, monkeypatch, tmp_path):
    from fuzzy_mujoco.sim import plugin_check

    trials = []
    real = plugin_check._trial
    monkeypatch.setattr(plugin_check, "_trial", lambda *a: trials.append(1) or real(*a))
    monkeypatch.setattr(plugin_check, "_VERDICTS", {})
    monkeypatch.setattr(plugin_check, "_verdict_dir", lambda: tmp_path / "verdicts")
    c = cfg("faulty", duration=0.01)
    run(c, engine="interpreted")
    run(c, engine="interpreted")  # the same source and sizes: no second trial
    assert trials == [1] and list(plugin_check._verdict_dir().glob("*.ok"))
    plugin_check._VERDICTS.clear()
    run(c, engine="interpreted")  # a new process would read the marker on disk: still no trial
    assert trials == [1]


def test_too_many_diagnostics_is_refused_not_sigabrt(broken):
    proc = cli(broken, "run", "--set", "controller.type=writes_four_diags", "--set", "sim.engine=compiled",
               "--set", "sim.duration=0.1", "--out", os.devnull + "_none")
    one_line_exit_2(proc, "'writes_four_diags'", "stage torque", "IndexError", "diag[0..0]")


def test_a_late_out_of_bounds_write_is_caught_by_the_compiled_bounds_check(broken):
    # the trial sees t = 0 only; from t = 0.05 s on the compiled torque writes u[2]: numba's boundscheck stops it
    res = run(cfg("faulty", "controller.mode=2", "controller.t_fault=0.05", duration=0.1), engine="compiled")
    assert res.status == "failed" and "IndexError" in res.message and "t = 0.05 s" in res.message
    assert len(res.series["t"]) == 50


def test_torque_that_changes_the_adaptive_state_is_refused(broken):
    with pytest.raises(PluginError, match="stage torque: changed the adaptive state"):
        run(cfg("mutates_state"), engine="compiled")


def test_stage_without_at_stage(broken, tmp_path):
    proc = cli(broken, "run", "--set", "controller.type=no_stage", "--set", "sim.engine=compiled",
               "--out", str(tmp_path / "r"))
    one_line_exit_2(proc, "'no_stage'", "stage torque", "not an @stage")
    notes = []
    res = run(cfg("no_stage"), notice=notes.append)  # auto: falls back to the interpreted chain, with a notice
    assert res.status == "completed" and res.extra["engine"] == "interpreted"
    assert any("not an @stage" in n and "interpreted" in n for n in notes)


def test_a_stage_numba_cannot_compile(broken):
    with pytest.raises(PluginError, match=r"'needs_python'.*stage torque: does not compile: TypingError: .*_python_gain"):
        run(cfg("needs_python"), engine="compiled")
    notes = []
    res = run(cfg("needs_python", duration=0.05), notice=notes.append)  # auto: interpreted, with a notice
    assert res.status == "completed" and res.extra["engine"] == "interpreted"
    assert len(notes) == 1 and "does not compile" in notes[0] and "running the interpreted chain" in notes[0]
    np.testing.assert_allclose(res.series["u"], 50.0 * res.series["e"], rtol=1e-12)


def test_plant_entry_points_that_do_not_load_are_marked(broken):
    marked = {s.name: s.problem for s in catalog.plugin_status("plant")}
    assert "ModuleNotFoundError" in marked["missing_plant"] and marked["arm"] == ""


def test_build_none_is_plain_python_and_advance_gets_the_observation(broken):
    c = cfg("build_none", duration=0.05)
    assert c["controller"]["lambda"] == [1.0, 1.0]  # not declared by the plugin: the schema declares it
    from fuzzy_mujoco.sim.experiment import Experiment

    exp = Experiment.from_config(c)
    notes = []
    res = run(c, experiment=exp, notice=notes.append)
    assert res.status == "completed" and res.extra["engine"] == "interpreted"
    assert any("plain Python" in n for n in notes)
    s = res.series
    np.testing.assert_allclose(s["u"][:, 0], 5.0 * s["e_dot"][:, 0] + [a for _, a, _ in exp.controller.seen], rtol=1e-12)
    # v = ÿ_d + λė (eq. 27, r = 2): the observation advance got is the one torque saw
    t = np.array([t for t, _, _ in exp.controller.seen])
    v = np.array([b for _, _, b in exp.controller.seen])
    yd_ddot = np.array([a for _, a, _ in exp.controller.seen])
    np.testing.assert_allclose(t, s["t"], rtol=0, atol=1e-12)
    np.testing.assert_allclose(v, yd_ddot + 1.0 * s["e_dot"][:, 0], rtol=1e-12, atol=1e-12)
    r = c["reference"]  # ÿ_d of y_d = A sin(ωt + φ) + c, in closed form
    a, w, ph = (np.asarray(r[k], float)[0] for k in ("amplitude", "frequency", "phase"))
    np.testing.assert_allclose(yd_ddot, -a * w**2 * np.sin(w * t + ph), rtol=1e-12, atol=1e-12)
    assert s["steps"][-1] == len(s["t"]) - 1
    with pytest.raises(ConfigError, match="build\\(\\) returned None"):
        run(c, engine="compiled")


def test_build_none_without_torque_and_build_returning_a_dict(broken):
    with pytest.raises(PluginError, match="'build_none_no_torque'.*does not override torque"):
        run(cfg("build_none_no_torque"))
    with pytest.raises(PluginError, match=r"'build_dict'.*stage build: returned \{.*expected ControllerStages"):
        run(cfg("build_dict"))


def test_init_that_raises(broken, tmp_path):
    proc = cli(broken, "run", "--set", "controller.type=init_raises", "--out", str(tmp_path / "r"))
    one_line_exit_2(proc, "'init_raises'", "stage __init__", "KeyError", "gains_file")


def test_constraints_checked_at_registration(broken):
    with pytest.raises(PluginError, match=r"'misspelled'.*stage register: .*unknown constraint 'posittive'"):
        cfg("misspelled")
    with pytest.raises(PluginError, match=r"'undeclared'.*CONSTRAINTS names 'kq', which DEFAULTS does not declare"):
        cfg("undeclared")


def test_list_and_none_defaults_are_validated(broken):
    c = cfg("list_keys")
    assert c["controller"]["vec4"] == [0.0] * 4 and c["controller"]["offset"] is None
    assert cfg("list_keys", "controller.vec4=[1, 2, 3, 4]")["controller"]["vec4"] == [1.0, 2.0, 3.0, 4.0]
    assert cfg("list_keys", "controller.offset=0.5")["controller"]["offset"] == 0.5
    for bad, what in (("vec4=abc", "a list of 4 numbers"), ("vec4=[1, 2]", "got 2 entries"),
                      ("vec4=[1, x, 3, 4]", "the entry 'x'"), ("offset=abc", "null, a finite number"),
                      ("names=[a, 3]", "the entry 3")):
        with pytest.raises(ConfigError, match=f"controller.{bad.split('=')[0]}: expected .*{what}"):
            cfg("list_keys", f"controller.{bad}")


def test_check_command(broken):
    ok = cli(broken, "check", "faulty", "--duration", "0.05", "--engine", "interpreted")
    assert ok.returncode == 0 and "stages: checked" in ok.stdout, ok.stderr
    one_line_exit_2(cli(broken, "check", "writes_u2"), "'writes_u2'", "IndexError")
    listing = cli(broken, "controllers")
    assert listing.returncode == 0
    line = next(ln for ln in listing.stdout.splitlines() if ln.startswith("missing_module"))
    assert "does not load" in line and "ModuleNotFoundError" in line
