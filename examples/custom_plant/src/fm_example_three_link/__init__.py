"""A horizontal 3-link planar arm as a fuzzy-mujoco plant: the whole plugin in one file.

x = [q1, q̇1, q2, q̇2, q3, q̇3] (rad, rad/s), u = joint torques (N·m). The arm moves in the horizontal
plane (hinges about z, parallel to gravity), like the paper's two-link arm, so gravity does no work.
"""

from __future__ import annotations

from collections import namedtuple

import mujoco
import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import stage
from fuzzy_mujoco.plants import Plant

XML = """
<mujoco model="three_link">
  <compiler angle="radian" inertiafromgeom="false"/>
  <option gravity="0 0 -9.81"/>
  <default><joint type="hinge" axis="0 0 1"/><geom type="capsule" size="0.03" contype="0" conaffinity="0"/></default>
  <worldbody>
    <body name="link1">
      <joint name="j1"/>
      <inertial pos="{l1h} 0 0" mass="{m1}" diaginertia="0.03 0.03 0.03"/>
      <geom fromto="0 0 0 {l1} 0 0"/>
      <body name="link2" pos="{l1} 0 0">
        <joint name="j2"/>
        <inertial pos="{l2h} 0 0" mass="{m2}" diaginertia="0.017 0.017 0.017"/>
        <geom fromto="0 0 0 {l2} 0 0"/>
        <body name="link3" pos="{l2} 0 0">
          <joint name="j3"/>
          <inertial pos="{l3h} 0 0" mass="{m3}" diaginertia="0.007 0.007 0.007"/>
          <geom fromto="0 0 0 {l3} 0 0"/>
          <site name="end_point" pos="{l3} 0 0"/>
        </body>
      </body>
    </body>
  </worldbody>
  <actuator><motor joint="j1"/><motor joint="j2"/><motor joint="j3"/></actuator>
</mujoco>
"""
INTEGRATORS = {"Euler": 0, "RK4": 1, "implicit": 2, "implicitfast": 3}

ForceParams = namedtuple("ForceParams", "c")


@stage
def three_link_forces(pp, x, u, d, ctrl, qfrc):
    """The motors get c·u; the disturbance adds to the joint torques."""
    for i in range(3):
        ctrl[i] = pp.c * u[i]
        qfrc[i] = d[i]


class ThreeLinkArm(Plant):
    """A horizontal 3-link planar arm (``plant.type: example_three_link``)."""

    name = "example_three_link"
    P = 3
    DEGREES = (2, 2, 2)
    STATE_NAMES = ("q1", "qd1", "q2", "qd2", "q3", "qd3")
    STATE_LAYOUT = (("qpos", 0), ("qvel", 0), ("qpos", 1), ("qvel", 1), ("qpos", 2), ("qvel", 2))
    OUTPUT_NAMES = ("q1", "q2", "q3")
    OUTPUT_UNITS = "rad"
    INPUT_UNITS = "N·m"
    LABELS = ("link 1", "link 2", "link 3")
    EXPERIMENT = "3-link planar arm (example plugin)"
    CAMERA = ((0.0, -2.0, 3.0), (0.5, 0.0, 0.0))
    END_SITE = "end_point"
    TIMESTEPS = {"direct": (1e-3, None), "computed_torque": (1e-3, None), "smc": (1e-3, None)}
    KNOWN_MODEL = "mj_inverse"  # u are the joint torques of all its dofs: computed_torque and smc apply
    PARAM_DEFAULTS = {"m1": 1.0, "m2": 0.8, "m3": 0.5, "l1": 0.6, "l2": 0.5, "l3": 0.4}
    PARAM_CONSTRAINTS = dict.fromkeys(PARAM_DEFAULTS, "positive")
    PARAM_DOCS = {k: f"{'mass' if k[0] == 'm' else 'length'} of link {k[1]}" for k in PARAM_DEFAULTS}
    PARAM_UNITS = {k: "kg" if k[0] == "m" else "m" for k in PARAM_DEFAULTS}
    X0_DEFAULT = (0.2, 0.0, 0.2, 0.0, 0.2, 0.0)

    def __init__(self, params, control_direction, timestep, integrator):
        if control_direction not in (1, -1):
            raise ConfigError("expected 1 or -1", key="plant.control_direction")
        sec = self.param_section(params)  # plant.params, typed and read-only: sec.l1, ...
        self.params = sec.to_dict()
        self.control_direction = int(control_direction)
        half = {f"l{i}h": sec[f"l{i}"] / 2 for i in (1, 2, 3)}
        self.model = mujoco.MjModel.from_xml_string(XML.format(**sec, **half))
        self.model.opt.timestep = timestep
        self.model.opt.integrator = INTEGRATORS[integrator]
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)

    def forces(self):
        return three_link_forces, ForceParams(float(self.control_direction))

    def gain_matrix(self, x):
        """G(x) = c·M(q)⁻¹ (diagnostics only)."""
        d = self._scratch
        d.qpos[:] = np.asarray(x, float)[0::2]
        mujoco.mj_forward(self.model, d)
        M = np.zeros((3, 3))
        mujoco.mj_fullM(self.model, d, M)
        return self.control_direction * np.linalg.inv(M)
