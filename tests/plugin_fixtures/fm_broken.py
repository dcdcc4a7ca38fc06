"""Broken controller plugins, one defect each, for tests/test_plugin_faults.py (installed on a temporary path).

Each class is a controller an outsider could write; the tests check that its fault is reported as its own.
"""

from collections import namedtuple

import numpy as np

from fuzzy_mujoco.controllers import Controller, ControllerStages, List, Vec, stage

P = namedtuple("P", "kp e mode t_fault")
S = namedtuple("S", "count")


@stage
def faulty_torque(cp, cs, t, sig, u, diag):
    """u = kp e; mode 1 raises from t_fault on, mode 2 writes u[p] (out of bounds) from t_fault on."""
    for i in range(u.shape[0]):
        u[i] = cp.kp * sig[cp.e + i]
    diag[0] = cs.count[0]
    if cp.mode == 1 and t >= cp.t_fault:
        raise ValueError("gain schedule exhausted")
    if cp.mode == 2 and t >= cp.t_fault:
        u[u.shape[0]] = 1.0


@stage
def count_advance(cp, cs, sig, dt):
    cs.count[0] += 1.0


class Faulty(Controller):
    """A P law that, by ``controller.mode``, raises or writes out of bounds from ``controller.t_fault`` on."""

    DEFAULTS = {"lambda": Vec(2.0), "kp": 50.0, "mode": 0, "t_fault": 0.5}
    CONSTRAINTS = {"mode": (0, 1, 2)}

    def build(self):
        c = self.cfg
        params = P(float(c["kp"]), self.info.at.e, int(c["mode"]), float(c["t_fault"]))
        return ControllerStages(faulty_torque, count_advance, params, S(np.zeros(1)), (("count", ()),))


@stage
def five_arg_torque(cp, cs, sig, u, diag):
    u[0] = 0.0


class BadSignature(Faulty):
    """torque without t."""

    def build(self):
        st = super().build()
        return st._replace(torque=five_arg_torque)


def plain_torque(cp, cs, t, sig, u, diag):
    for i in range(u.shape[0]):
        u[i] = cp.kp * sig[cp.e + i]
    diag[0] = cs.count[0]


class NoStage(Faulty):
    """torque is a plain function: no @stage."""

    def build(self):
        return super().build()._replace(torque=plain_torque)


@stage
def u_oob_torque(cp, cs, t, sig, u, diag):
    for i in range(3):  # p = 2 on the arm: u[2] is out of bounds
        u[i] = 0.0


class WritesU2(Faulty):
    def build(self):
        return super().build()._replace(torque=u_oob_torque)


@stage
def diag_oob_torque(cp, cs, t, sig, u, diag):
    for i in range(u.shape[0]):
        u[i] = 0.0
    for j in range(4):  # one diagnostic declared, four written
        diag[j] = 1.0


class WritesFourDiagnostics(Faulty):
    def build(self):
        return super().build()._replace(torque=diag_oob_torque)


@stage
def mutating_torque(cp, cs, t, sig, u, diag):
    cs.count[0] += 1.0
    for i in range(u.shape[0]):
        u[i] = 0.0
    diag[0] = 0.0


class MutatesState(Faulty):
    def build(self):
        return super().build()._replace(torque=mutating_torque)


class BuildNone(Controller):
    """Plain Python by returning None from build(), as documented; advance gets the observation."""

    DEFAULTS = {"kd": 5.0}  # no lambda: the schema declares it

    def __init__(self, cfg, info):
        super().__init__(cfg, info)
        self.seen = []

    def build(self):
        return None

    def torque(self, obs):
        return self.cfg["kd"] * obs.e_dot + obs.yd_ddot

    def advance(self, dt, obs):
        self.seen.append((obs.t, float(obs.yd_ddot[0]), float(obs.v[0])))

    def diagnostics(self):
        return {"steps": float(len(self.seen))}


class BuildNoneNoTorque(Controller):
    def build(self):
        return None


class BuildReturnsDict(Faulty):
    def build(self):
        return {"torque": faulty_torque}


class Misspelled(Faulty):
    CONSTRAINTS = {"kp": "posittive"}


class Undeclared(Faulty):
    CONSTRAINTS = {"kq": "positive"}


class ListKeys(Faulty):
    DEFAULTS = {**Faulty.DEFAULTS, "vec4": [0.0, 0.0, 0.0, 0.0], "offset": None, "names": List(str, 2, ["a", "b"])}


class InitRaises(Faulty):
    def __init__(self, cfg, info):
        super().__init__(cfg, info)
        raise KeyError("gains_file")


def _python_gain(t):
    return 50.0  # plain Python: fine interpreted, unknown to numba


@stage
def needs_python_torque(cp, cs, t, sig, u, diag):
    for i in range(u.shape[0]):
        u[i] = _python_gain(t) * sig[cp.e + i]
    diag[0] = cs.count[0]


class NeedsPython(Faulty):
    """A stage that runs in CPython but does not compile (it calls a plain Python function)."""

    def build(self):
        return super().build()._replace(torque=needs_python_torque)
