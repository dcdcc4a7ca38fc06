"""The realism stages wired into the one chain (issue 11): each key changes a real run exactly as it says.

Each test runs the real loop (``fuzzy_mujoco.sim.engine.run``) from a config and compares its recorded
series with a hand computation from the same series: the ZOH count of the adaptive state, the delay
shift, the lag recursion, the event's step, the sensed error, the disturbance sum, the reference's
closed form, and the seeds. Short runs, interpreted unless the compiled path is the point.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import ClassVar

import mujoco
import numpy as np
import pytest

from fuzzy_mujoco.config.loader import load_config
from fuzzy_mujoco.controllers import Controller, ControllerStages
from fuzzy_mujoco.controllers.fuzzy_terms import Vec
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import stage
from fuzzy_mujoco.sim import chain as C
from fuzzy_mujoco.sim.assemble import assemble
from fuzzy_mujoco.sim.engine import run
from fuzzy_mujoco.sim.experiment import Experiment

PIParams = namedtuple("PIParams", "kp ki e_off")
PIState = namedtuple("PIState", "integral")


@stage
def _pi_torque(cp, cs, t, sig, u, diag):
    for i in range(u.shape[0]):
        u[i] = cp.kp[i] * sig[cp.e_off + i] + cp.ki[i] * cs.integral[i]
        diag[i] = cs.integral[i]


@stage
def _pi_advance(cp, cs, sig, dt):
    for i in range(cs.integral.shape[0]):
        cs.integral[i] += dt * sig[cp.e_off + i]


class _PI(Controller):
    """u = kp e + ki ∫e; the integral is the diagnostic, so the recorded series shows each advance."""

    name = "wiring_test_pi"
    DEFAULTS: ClassVar[dict] = {"lambda": Vec(2.0), "kp": Vec(50.0), "ki": Vec(20.0)}
    CONSTRAINTS: ClassVar[dict] = {}
    RECOMMENDED_TIMESTEP: ClassVar[dict] = {"arm": 1e-3, "academic": 1e-3}

    def build(self):
        cfg, info = self.cfg, self.info
        self.state = PIState(np.zeros(info.p))
        return ControllerStages(_pi_torque, _pi_advance,
                                PIParams(np.asarray(cfg["kp"], float), np.asarray(cfg["ki"], float),
                                         info.signal_index("e", 0)),
                                self.state, (("integral", (info.p,)),))


@pytest.fixture
def pi(monkeypatch):
    from fuzzy_mujoco.controllers import controller

    monkeypatch.setitem(controller._REGISTRY, _PI.name, _PI)
    return _PI


def _run(overrides, engine="interpreted", experiment=None):
    cfg = load_config(overrides=["sim.duration=0.3", *overrides])
    res = run(cfg, engine=engine, experiment=experiment)
    assert res.status == "completed", res.message
    return res


def test_defaults_build_the_identity_stages_and_one_signal_vector():
    exp = Experiment.from_config(load_config(overrides=["sim.duration=0.01"]))
    asm = assemble(exp, compiled=False, chunk=10)
    names = [getattr(f, "__name__", "") for f in asm.chain]
    assert names[:3] == ["no_events", "sinusoid_reference", "ideal_sensor"]
    assert names[5:7] == ["clip_actuator", "disturbance"]
    assert asm.params.loop.every == 1 and asm.params.loop.sample == 0
    assert asm.scratch.sig is asm.scratch.sigt  # no second track per step: the paper's runs cost what they did
    assert [n for n, _ in asm.diagnostics] == [n for n, _ in exp.controller.build().diagnostics]


def test_controller_period_holds_u_and_advances_the_state_once_per_update(pi):
    K, h = 5, 1e-3
    res = _run([f"controller.type={pi.name}", f"controller.period={K * h}"])
    s = res.series
    n = len(s["t"])
    integral, u, e = s["integral"], s["u"], s["e"]
    starts = np.arange(0, n, K)
    # by hand: ∫ after update j = Σ_{i<j} (K h) e(t_{iK}), e sampled at each update's first step
    expected = np.vstack([np.zeros((1, 2)), np.cumsum(K * h * e[starts], axis=0)])[: len(starts)]
    np.testing.assert_array_equal(integral[starts], expected)
    for j in starts:  # held over the period (u and the state the controller reported)
        assert np.all(u[j: j + K] == u[j]) and np.all(integral[j: j + K] == integral[j])
    assert np.any(u[starts[1:]] != u[starts[:-1]])


def test_actuator_delay_shifts_the_applied_torque_by_exactly_the_delay():
    D = 7
    s = _run([f"actuator.delay={D * 1e-3}", "controller.type=pd"]).series
    np.testing.assert_array_equal(s["u"][:D], 0.0)  # the FIFO starts empty: zeros until the first command
    np.testing.assert_array_equal(s["u"][D:], s["u_cmd"][:-D])


def test_motor_lag_is_the_exact_first_order_recursion():
    tau, h = 0.02, 1e-3
    s = _run([f"actuator.time_constant={tau}", "controller.type=pd"]).series
    alpha = -math.expm1(-h / tau)
    ua, uc = s["u"], s["u_cmd"]
    np.testing.assert_array_equal(ua[0], 0.0)
    np.testing.assert_allclose(ua[1:], ua[:-1] + alpha * (uc[:-1] - ua[:-1]), rtol=0, atol=1e-12)


def test_an_event_changes_the_model_at_its_step_and_only_from_then_on():
    t_ev, h = 0.15, 1e-3
    k = round(t_ev / h)
    noop = _run(["controller.type=pd", f"events=[{{t: {t_ev}, set: {{plant.payload.mass: 0.0}}}}]"])
    cfg = load_config(overrides=["sim.duration=0.3", "controller.type=pd",
                                 f"events=[{{t: {t_ev}, set: {{plant.payload.mass: 1.5}}}}]"])
    exp = Experiment.from_config(cfg)
    pick = run(cfg, engine="interpreted", experiment=exp)
    a, b = noop.series["x"], pick.series["x"]
    np.testing.assert_array_equal(a[: k + 1], b[: k + 1])  # row k is the state before step k
    assert np.all(np.abs(a[k + 1] - b[k + 1]).max() > 0)
    body = mujoco.mj_name2id(exp.plant.model, mujoco.mjtObj.mjOBJ_BODY, "payload")
    assert exp.plant.model.body_mass[body] == 1.5
    nominal = _run(["controller.type=pd"]).series["x"]
    np.testing.assert_array_equal(nominal, a)  # a massless payload body changes nothing


def test_payload_and_joint_terms_reach_the_model_and_friction_is_enabled():
    from fuzzy_mujoco.plants.arm import ArmParams, rigid_params
    from fuzzy_mujoco.plants.unmodelled import payload_mass_matrix

    cfg = load_config(overrides=["plant.payload.mass=0.8", "plant.payload.offset=[0.1, 0.05]",
                                 "plant.params.frictionloss=[0.3, 0.2]", "plant.params.damping=0.1",
                                 "plant.params.armature=[0.01, 0.02]"])
    m = Experiment.from_config(cfg).plant.model
    assert not m.opt.disableflags & mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS
    np.testing.assert_array_equal(m.dof_frictionloss, [0.3, 0.2])
    np.testing.assert_array_equal(m.dof_damping, [0.1, 0.1])
    d = mujoco.MjData(m)
    d.qpos[:] = [0.3, 0.7]
    mujoco.mj_forward(m, d)
    M = np.zeros((2, 2))
    mujoco.mj_fullM(m, d, M)
    p = ArmParams(**rigid_params(cfg["plant"]["params"]))
    r = (1.0 + 0.1, 0.05)  # the end_point site, (1, 0, 0) in link-2 axes from the elbow, plus the offset
    np.testing.assert_allclose(M, payload_mass_matrix(d.qpos, p, 0.8, r, (0.01, 0.02)), rtol=1e-12, atol=1e-12)


def test_the_controller_sees_the_sensed_state_and_the_metrics_the_true_one():
    res = 3.8349519697141e-4
    s = _run(["sensor.quantization=3.8349519697141e-4", "controller.type=pd"]).series
    q = s["x"][:, [0, 2]]
    np.testing.assert_array_equal(s["e"], s["yd"] - q)  # the true error is recorded and scored
    np.testing.assert_array_equal(s["e_sensed"], s["yd"] - res * np.floor(q / res + 0.5))
    assert np.any(s["e_sensed"] != s["e"])


def test_a_list_of_disturbances_is_summed_term_by_term():
    terms = ("[{type: square}, {type: step, amplitude: [2, -1], time: 0.1},"
             " {type: impulse, amplitude: 5, time: 0.2, width: 0.01}]")
    s = _run([f"disturbance={terms}"]).series
    t = s["t"]
    sq = np.where((t / (2 * np.pi)) % 1.0 < 0.5, 1.0, -1.0)
    step = np.where(t >= 0.1, 1.0, 0.0)[:, None] * np.array([2.0, -1.0])
    imp = np.where((t >= 0.2) & (t < 0.21), 5.0, 0.0)
    np.testing.assert_allclose(s["d"], sq[:, None] + step + imp[:, None], rtol=0, atol=1e-15)
    assert np.count_nonzero(imp) == 10


def test_multisine_reference_is_its_closed_form():
    s = _run(["reference.type=multisine",
              "reference.terms=[{amplitude: 1, frequency: 1}, {amplitude: 0.2, frequency: 3, phase: 0.5}]"]).series
    t = s["t"]
    np.testing.assert_allclose(s["yd"], (np.sin(t) + 0.2 * np.sin(3 * t + 0.5))[:, None] * [1, 1], atol=1e-15)


NOISY = ["sensor.noise.std=[1e-3, 1e-2, 1e-3, 1e-2]", "disturbance=[{type: white, std: 0.5}]", "controller.type=pd"]


def test_random_streams_follow_the_seed():
    a = _run(NOISY + ["sim.seed=3"]).series
    b = _run(NOISY + ["sim.seed=3"]).series
    c = _run(NOISY + ["sim.seed=4"]).series
    for k in ("x", "d", "e_sensed"):
        np.testing.assert_array_equal(a[k], b[k])
        assert np.any(a[k] != c[k]), k
    # an explicit stream seed is fixed whatever sim.seed is (common random numbers across a sweep)
    f1 = _run(NOISY + ["sim.seed=3", "sensor.noise.seed=9", "disturbance=[{type: white, std: 0.5, seed: 9}]"])
    f2 = _run(NOISY + ["sim.seed=4", "sensor.noise.seed=9", "disturbance=[{type: white, std: 0.5, seed: 9}]"])
    np.testing.assert_array_equal(f1.series["x"], f2.series["x"])


def test_a_sweep_gives_each_run_its_own_noise(tmp_path):
    from fuzzy_mujoco.config.loader import resolve_config
    from fuzzy_mujoco.study.expand import run_seed

    seeds = [run_seed(0, i) for i in range(2)]
    assert seeds[0] != seeds[1]
    base = {"sim": {"duration": 0.1}, "controller": {"type": "pd"}, "sensor": {"noise": {"std": 1e-3}}}
    series = [run(resolve_config({**base, "sim": {"duration": 0.1, "seed": s}}), engine="interpreted").series
              for s in seeds]
    assert np.any(series[0]["e_sensed"] != series[1]["e_sensed"])


ALL_ON = ["sim.timestep=0.0005", "controller.period=0.001", "sensor.noise.std=[1e-3, 1e-2, 1e-3, 1e-2]",
          "sensor.quantization=3.8e-4", "sensor.velocity=difference", "sensor.velocity_cutoff=100",
          "actuator.delay=0.002", "actuator.time_constant=0.005", "sim.torque_limit=50",
          "plant.params.damping=0.1", "plant.params.frictionloss=0.2", "plant.params.armature=0.01",
          "plant.payload.mass=0.5", "events=[{t: 0.1, set: {plant.payload.mass: 1.5, plant.params.damping: 0.3}}]",
          "reference.type=step", "reference.steps=[{t: 0.05, value: [0.5, -0.5]}]",
          "disturbance=[{type: square}, {type: white, std: 0.1}, {type: impulse, amplitude: 5, time: 0.05}]",
          "sim.seed=11"]


def test_compiled_equals_interpreted_with_every_stage_on():
    a = _run(ALL_ON + ["sim.duration=0.2"], engine="compiled")
    b = _run(ALL_ON + ["sim.duration=0.2"], engine="interpreted")
    assert a.extra["engine"] == "compiled" and b.extra["engine"] == "interpreted"
    assert set(a.series) == set(b.series) >= {"e_sensed", "u_cmd", "theta_norm"}
    for k in a.series:
        np.testing.assert_array_equal(a.series[k], b.series[k], err_msg=k)


@pytest.mark.parametrize("override, key", [
    ("events=[{t: 0.1, set: {plant.params.l1: 2}}]", "events[0].set.plant.params.l1"),
    ("controller.period=0.0015", "controller.period"),
    ("actuator.delay=0.0005", "actuator.delay"),
    ("disturbance=[{type: square}, {type: whit}]", "disturbance[1].type"),
    ("sensor.noise.std=[1, 2]", "sensor.noise.std"),
    ("reference.type=step", "reference.steps"),
])
def test_bad_realism_keys_are_one_line_errors_naming_the_key(override, key):
    with pytest.raises(ConfigError) as err:
        load_config(overrides=[override])
    assert err.value.key == key and "\n" not in str(err.value)


def test_payload_and_events_need_the_arm():
    with pytest.raises(ConfigError, match="arm only") as err:
        load_config(overrides=["plant.type=academic", "controller.type=pd", "plant.payload.mass=1"])
    assert err.value.key == "plant.payload.mass"


def test_the_todays_disturbance_mapping_keeps_todays_stage():
    asm = assemble(Experiment.from_config(load_config(overrides=["disturbance.type=sinusoid"])),
                   compiled=False, chunk=10)
    assert asm.chain.disturbance.__name__ == "disturbance"
    assert C.Chain._fields[0] == "events"


def test_a_paper_controller_under_a_period_updates_theta_once_per_period():
    K = 4
    s = _run([f"controller.period={K * 1e-3}", "sim.duration=0.1"]).series  # controller 1 (direct)
    th, u = s["theta_norm"], s["u"]
    for j in range(0, len(th), K):
        assert np.all(th[j: j + K] == th[j]) and np.all(u[j: j + K] == u[j])
    assert np.all(th[K::K] != th[:-K:K])  # and it does move at every update


def test_a_white_term_is_the_same_stream_as_a_mapping_or_as_a_one_term_list():
    one = _run(["disturbance.type=white", "disturbance.std=0.5", "controller.type=pd", "sim.seed=5"]).series["d"]
    lst = _run(["disturbance=[{type: white, std: 0.5}]", "controller.type=pd", "sim.seed=5"]).series["d"]
    np.testing.assert_array_equal(one, lst)
    assert abs(one.std() - 0.5) < 0.1 and abs(one.mean()) < 0.1  # 600 draws of N(0, 0.5²)
    assert np.all(one[:, 0] != one[:, 1])  # one stream per channel


def test_a_reference_file_is_read_from_the_config_files_folder(tmp_path, monkeypatch):
    t = np.linspace(0.0, 0.5, 51)
    rows = "\n".join(", ".join(repr(float(v)) for v in (a, np.sin(a), np.cos(a), np.cos(a), -np.sin(a),
                                                       -np.sin(a), -np.cos(a))) for a in t)
    (tmp_path / "yd.csv").write_text("t, yd1, yd2, yd1_dot, yd2_dot, yd1_ddot, yd2_ddot\n" + rows + "\n")
    (tmp_path / "run.yaml").write_text("reference: {type: file, file: yd.csv}\nsim: {duration: 0.3}\n"
                                       "controller: {type: pd}\n")
    monkeypatch.chdir("/")  # not the config's folder
    cfg = load_config(tmp_path / "run.yaml")
    assert cfg["reference"]["file"] == str((tmp_path / "yd.csv").resolve())
    s = run(cfg, engine="interpreted").series
    # the quintic Hermite interpolant of (y, ẏ, ÿ) sampled every 10 ms: error O(h⁶)
    np.testing.assert_allclose(s["yd"], np.c_[np.sin(s["t"]), np.cos(s["t"])], rtol=0, atol=1e-10)


def test_a_sweep_worker_never_reuses_a_model_that_events_changed():
    from fuzzy_mujoco.study.worker import Runner, plant_structure

    runner = Runner(context=None)
    ev = load_config(overrides=["sim.duration=0.1", "events=[{t: 0.05, set: {plant.payload.mass: 1.0}}]"])
    first = runner.experiment(ev).plant
    assert runner.experiment(ev).plant is not first  # the first run's events may have changed that model
    plain = load_config(overrides=["sim.duration=0.1"])
    assert runner.experiment(plain).plant is runner.experiment(plain).plant  # reuse still works without them
    heavy = load_config(overrides=["sim.duration=0.1", "plant.payload.mass=1.0"])
    assert plant_structure(heavy) != plant_structure(plain)
