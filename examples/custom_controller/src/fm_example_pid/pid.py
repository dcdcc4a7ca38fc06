"""A PID law on the tracking error, as a fuzzy-mujoco controller plugin that runs compiled.

    u_i = kp_i e_i + kd_i ė_i + ki_i ∫ e_i dt

The whole plugin is this file plus the entry point in ``pyproject.toml``. It has the three parts every
controller has (see ``fuzzy_mujoco.controllers.controller``):

1. the schema: ``name``, ``DEFAULTS``, ``CONSTRAINTS`` (validated by the config loader, with the same
   one-line errors as the built-ins);
2. the stages, numba-compatible functions over named tuples: ``torque`` computes u from the signals at
   the start of a step (``sig[cp.at.e + i]`` is e_i: ``info.at`` names where each signal starts),
   ``advance`` updates the state once per controller update;
3. ``build()``, which hands the stages, their parameters and state, and the diagnostics to the chain.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from fuzzy_mujoco.controllers import Controller, ControllerStages, Vec, stage

PIDParams = namedtuple("PIDParams", "kp kd ki at")  # at: where each signal starts in sig (PlantInfo.at)
PIDState = namedtuple("PIDState", "integral")


@stage
def pid_torque(cp, cs, t, sig, u, diag):
    """u_i = kp_i e_i + kd_i ė_i + ki_i ∫e_i; the diagnostics are ∫e_i."""
    for i in range(u.shape[0]):
        e = sig[cp.at.e + i]
        u[i] = cp.kp[i] * e + cp.kd[i] * sig[cp.at.e_dot + i] + cp.ki[i] * cs.integral[i]
        diag[i] = cs.integral[i]


@stage
def pid_advance(cp, cs, sig, dt):
    """∫e_i += dt·e_i (explicit Euler, once per controller update)."""
    for i in range(cs.integral.shape[0]):
        cs.integral[i] += dt * sig[cp.at.e + i]


class PIDController(Controller):
    """u = Kp e + Kd ė + Ki ∫e (N·m for the arm)."""

    name = "example_pid"
    DEFAULTS = {"kp": Vec(100.0), "kd": Vec(20.0), "ki": Vec(10.0)}  # Vec: one number per output
    CONSTRAINTS = {"kp": "nonnegative", "kd": "nonnegative", "ki": "nonnegative"}

    def build(self) -> ControllerStages:
        info, sec = self.info, self.section  # controller.*, typed: a Vec key is a float array (p,)
        params = PIDParams(np.array(sec.kp), np.array(sec.kd), np.array(sec.ki), info.at)
        self.state = PIDState(np.zeros(info.p))
        return ControllerStages(pid_torque, pid_advance, params, self.state, (("integral", (info.p,)),))
