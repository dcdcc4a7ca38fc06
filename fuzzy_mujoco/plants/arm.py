"""The plant: the horizontal two-link arm of Boulkroune et al. (2009), Section 5.1 (``plant.type: arm``).

Closed forms of eq. (76)-(77), the MuJoCo model that simulates them, and the plant plugin. The closed forms are what the
tests hold MuJoCo to; the controllers never see them (the paper's controllers are model-free).

State convention: ``x = [q1, qd1, q2, qd2]`` (rad, rad/s), torques ``u = [u1, u2]`` (N m).
"""

from __future__ import annotations

import math
import numbers
from collections import namedtuple
from dataclasses import dataclass, fields
from typing import Any, ClassVar, Mapping

import mujoco
import numpy as np

from fuzzy_mujoco.errors import AssetError, ConfigError
from fuzzy_mujoco.io.resources import asset_path
from fuzzy_mujoco.jit import interpreted, stage
from fuzzy_mujoco.keys import Vec
from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.paper.arm_eq76 import C_eq76, M_eq76, a_eq76, g_eq76, h_eq76
from fuzzy_mujoco.plants.arm_scratch import arm_elements, scratch_spec
from fuzzy_mujoco.plants.data_pool import new_data
from fuzzy_mujoco.plants.plant import Plant, asset_spec, register_plant

ASSET_NAME = "two_link_arm.xml"

_INTEGRATORS: dict[str, mujoco.mjtIntegrator] = {
    "Euler": mujoco.mjtIntegrator.mjINT_EULER,
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}


MIN_PHYSICAL = 1e-9
"""Smallest mass (kg), length (m) or inertia (kg·m²) accepted for the arm."""


@dataclass(frozen=True)
class ArmParams:
    """Physical parameters of the arm of eq. (76); defaults are the values of Section 5.1.

    Attributes
    ----------
    m1 : float
        Mass of link 1 (kg).
    me : float
        Mass of link 2 with its load (kg).
    l1 : float
        Length of link 1, shoulder to elbow (m).
    lc1 : float
        Distance from the shoulder to the centre of mass of link 1 (m).
    lce : float
        Distance from the elbow to the centre of mass of link 2 (m).
    I1 : float
        Moment of inertia of link 1 about its centre of mass, z axis (kg m^2).
    Ie : float
        Moment of inertia of link 2 about its centre of mass, z axis (kg m^2).
    delta_e_deg : float
        Angle of link 2's centre of mass from the link axis (deg); the centre of mass lies at
        ``-delta_e`` in the link-2 frame (see ``assets/README.md``).
    """

    # Section 5.1: m1 = 1, me = 2, l1 = 1, lc1 = 0.5, lce = 0.6, I1 = 0.12, Ie = 0.25, delta_e = 30 deg.
    m1: float = 1.0
    me: float = 2.0
    l1: float = 1.0
    lc1: float = 0.5
    lce: float = 0.6
    I1: float = 0.12
    Ie: float = 0.25
    delta_e_deg: float = 30.0

    @property
    def delta_e(self) -> float:
        """``delta_e`` in radians."""
        return math.radians(self.delta_e_deg)

    def validate(self) -> ArmParams:
        """Check every field; return ``self`` so calls can be chained.

        Raises
        ------
        ConfigError
            With key ``plant.params.<name>`` if a mass, length or inertia is not a finite positive
            number, or if ``delta_e_deg`` is not finite.
        """
        for f in fields(self):
            value = getattr(self, f.name)
            key = f"plant.params.{f.name}"
            if type(value) is not float and (isinstance(value, bool) or not isinstance(value, numbers.Real)):
                raise ConfigError(f"expected a number, got {value!r}", key=key)
            v = float(value)
            if not math.isfinite(v):
                raise ConfigError(f"expected a finite number, got {value!r}", key=key)
            # MuJoCo refuses a moving body lighter than its mjMINVAL (1e-15); 1e-9 keeps clear of it
            if f.name != "delta_e_deg" and v < MIN_PHYSICAL:
                raise ConfigError(
                    f"expected a positive number of at least {MIN_PHYSICAL:g}, got {value!r}; masses, lengths "
                    "and inertias must be > 0",
                    key=key,
                )
        return self


def arm_coefficients(p: ArmParams) -> tuple[float, float, float, float]:
    """Coefficients a1..a4 of eq. (76) (:func:`fuzzy_mujoco.paper.arm_eq76.a_eq76`).

    ``a1 = I1 + m1 lc1^2 + Ie + me lce^2 + me l1^2``, ``a2 = Ie + me lce^2``,
    ``a3 = me l1 lce cos(delta_e)``, ``a4 = me l1 lce sin(delta_e)`` (all kg m^2).
    """
    a = interpreted(a_eq76)(p.m1, p.me, p.l1, p.lc1, p.lce, p.I1, p.Ie, p.delta_e)
    return float(a[0]), float(a[1]), float(a[2]), float(a[3])


def arm_mass_matrix(q: np.ndarray, p: ArmParams) -> np.ndarray:
    """Inertia matrix M(q) of eq. (76), shape (2, 2), kg m^2 (:func:`fuzzy_mujoco.paper.arm_eq76.M_eq76`).

    Parameters
    ----------
    q : array of shape (2,)
        Joint angles ``[q1, q2]`` (rad); only ``q2`` enters.
    p : ArmParams
        Plant parameters.
    """
    m11, m12, m22 = interpreted(M_eq76)(arm_coefficients(p), float(q[1]))
    return np.array([[m11, m12], [m12, m22]], float)


def arm_h(q2: float, p: ArmParams) -> float:
    """``h = a3 sin(q2) - a4 cos(q2)`` of eq. (76) (kg m^2); ``q2`` in rad."""
    return float(interpreted(h_eq76)(arm_coefficients(p), float(q2)))


def arm_coriolis_matrix(q: np.ndarray, qd: np.ndarray, p: ArmParams) -> np.ndarray:
    """Coriolis/centrifugal matrix C(q, qd) of eq. (76), shape (2, 2), kg m^2 / s.

    ``C = [[-h qd2, -h (qd1 + qd2)], [h qd1, 0]]`` with ``h = arm_h(q2)``; ``q`` in rad,
    ``qd`` in rad/s, both of shape (2,).
    """
    c = interpreted(C_eq76)(arm_coefficients(p), float(q[1]), float(qd[0]), float(qd[1]))
    return np.array(c, float).reshape(2, 2)


def arm_bias(q: np.ndarray, qd: np.ndarray, p: ArmParams) -> np.ndarray:
    """Bias torque ``C(q, qd) qd + g(q)`` of eq. (76), shape (2,), N m (g = 0: horizontal arm)."""
    g = np.array(interpreted(g_eq76)(arm_coefficients(p), float(q[1])), float)
    return arm_coriolis_matrix(q, qd, p) @ np.asarray(qd, dtype=float) + g


def arm_F_G(x: np.ndarray, p: ArmParams) -> tuple[np.ndarray, np.ndarray]:
    """Drift ``F(x)`` and control gain ``G(x)`` of eq. (77), ``qdd = F(x) + G(x) u``.

    Parameters
    ----------
    x : array of shape (4,)
        State ``[q1, qd1, q2, qd2]`` (rad, rad/s).
    p : ArmParams
        Plant parameters.

    Returns
    -------
    F : array of shape (2,)
        ``-M^-1 C(q, qd) qd`` (rad/s^2).
    G : array of shape (2, 2)
        ``M^-1`` (rad/s^2 per N m); symmetric positive definite (Assumption 1a).
    """
    x = np.asarray(x, dtype=float)
    q, qd = x[[0, 2]], x[[1, 3]]
    a, q2 = arm_coefficients(p), float(q[1])  # the coefficients once: what arm_mass_matrix and arm_bias compute
    m11, m12, m22 = interpreted(M_eq76)(a, q2)
    G = np.linalg.inv(np.array([[m11, m12], [m12, m22]], float))
    G = 0.5 * (G + G.T)  # exact symmetry; inv of a symmetric 2x2 is symmetric up to rounding
    C = np.array(interpreted(C_eq76)(a, q2, float(qd[0]), float(qd[1])), float).reshape(2, 2)
    F = -G @ (C @ np.asarray(qd, dtype=float) + np.array(interpreted(g_eq76)(a, q2), float))
    return F, G


def _check_control_direction(control_direction: int) -> int:
    if isinstance(control_direction, bool) or control_direction not in (1, -1):
        raise ConfigError(
            f"expected 1 or -1, got {control_direction!r}; it is the sign of the control gain",
            key="plant.control_direction",
        )
    return int(control_direction)


def build_arm_spec(p: ArmParams = ArmParams(), control_direction: int = 1, *, scratch: bool = False) -> mujoco.MjSpec:
    """Load ``assets/two_link_arm.xml`` and write the parameters ``p`` into it.

    Overwrites both bodies' mass, centre of mass (``ipos``) and inertia, the elbow position
    ``(l1, 0, 0)`` and link 1's visual capsule, so any parameter set is simulated without editing the
    XML. The link-2 centre of mass goes to ``(lce cos delta_e, -lce sin delta_e, 0)`` in the link-2
    frame, which reproduces eq. (76). The x and y inertias are set equal to the z value (they do not
    enter planar motion and this satisfies the triangle inequality).

    Parameters
    ----------
    p : ArmParams
        Plant parameters (validated here).
    control_direction : {1, -1}
        Gear of both motors: the sign of the control gain, ``qdd = F + control_direction * G u``.
    scratch : bool
        False (the default): a spec of the caller's own. True: this thread's scratch spec, one copy of the
        asset kept per thread and rewritten by every call (:func:`build_arm_model` writes its options and
        compiles it at once): every field this function or :func:`build_arm_model` writes is written on
        every call and nothing else is, so its compile is a fresh copy's (``tests/plants/test_arm_scratch.py``).

    Raises
    ------
    ConfigError
        For invalid parameters or a control direction other than 1 or -1.
    AssetError
        If the asset is missing, cannot be parsed or lacks a named element.
    """
    p.validate()
    direction = _check_control_direction(control_direction)
    kept = scratch_spec(ASSET_NAME, asset_path, asset_spec) if scratch else None
    if kept is None:
        path = asset_path(ASSET_NAME)
        spec = asset_spec(path)  # parsed once per process, copied (AssetError if it does not parse)
        elements = arm_elements(spec, path)
    else:
        spec, elements = kept
    link1, link2, geom1, motors = elements
    link1.mass = p.m1
    link1.ipos = [p.lc1, 0.0, 0.0]
    link1.inertia = [p.I1, p.I1, p.I1]
    link2.pos = [p.l1, 0.0, 0.0]
    link2.mass = p.me
    link2.ipos = [p.lce * math.cos(p.delta_e), -p.lce * math.sin(p.delta_e), 0.0]
    link2.inertia = [p.Ie, p.Ie, p.Ie]
    geom1.fromto = [0.0, 0.0, 0.0, p.l1, 0.0, 0.0]
    for motor in motors:
        motor.gear = [float(direction), 0.0, 0.0, 0.0, 0.0, 0.0]
    return spec


def check_sim(timestep: Any, integrator: Any) -> None:
    """ConfigError (keys ``sim.timestep``, ``sim.integrator``) unless both are usable by MuJoCo."""
    if integrator not in _INTEGRATORS:
        raise ConfigError(
            f"unknown integrator {integrator!r}; use one of {', '.join(_INTEGRATORS)}",
            key="sim.integrator",
        )
    if (
        isinstance(timestep, bool)
        or not isinstance(timestep, (int, float))
        or not (math.isfinite(timestep) and timestep > 0)
    ):
        raise ConfigError(f"expected a finite positive step in seconds, got {timestep!r}", key="sim.timestep")


def build_arm_model(
    p: ArmParams = ArmParams(),
    control_direction: int = 1,
    timestep: float = 1e-3,
    integrator: str = "Euler",
) -> mujoco.MjModel:
    """Compile the arm of :func:`build_arm_spec` with the given timestep (s) and integrator.

    Parameters
    ----------
    p, control_direction
        See :func:`build_arm_spec`.
    timestep : float
        Physics step (s), finite and positive.
    integrator : {"Euler", "implicitfast", "implicit", "RK4"}
        MuJoCo integrator.

    Raises
    ------
    ConfigError
        For an invalid timestep (key ``sim.timestep``) or integrator (key ``sim.integrator``), or
        the errors of :func:`build_arm_spec`.
    AssetError
        If MuJoCo fails to compile the model.
    """
    check_sim(timestep, integrator)
    spec = build_arm_spec(p, control_direction, scratch=True)  # rewritten here whole, compiled at once
    spec.option.timestep = float(timestep)
    spec.option.integrator = _INTEGRATORS[integrator]
    try:
        return spec.compile()
    except Exception as exc:
        raise AssetError(f"{ASSET_NAME}: does not compile: {' '.join(str(exc).split())}") from None


# ---- the plant plugin --------------------------------------------------------------------------------

ArmForceParams = namedtuple("ArmForceParams", "p")
UNMODELLED_PARAMS = ("damping", "frictionloss", "armature")
"""``plant.params`` keys outside eq. 76, per joint; :mod:`fuzzy_mujoco.plants.unmodelled` writes them into
the model (the nominal model has them 0)."""


def rigid_params(params: Mapping[str, Any]) -> dict[str, Any]:
    """The eq.-76 parameters of ``plant.params`` (without :data:`UNMODELLED_PARAMS`)."""
    return {k: v for k, v in params.items() if k not in UNMODELLED_PARAMS}


@stage
def arm_forces(pp, x, u, d, ctrl, qfrc):
    """u drives the two motors (``ctrl``; gear = control direction); d adds to the joint torques
    through ``qfrc_applied`` (Section 5.1), unaffected by the gear."""
    for i in range(pp.p):
        ctrl[i] = u[i]
        qfrc[i] = d[i]


@register_plant
class ArmPlant(Plant):
    """The horizontal two-link arm of eq. 76 (``plant.type: arm``)."""

    name = "arm"
    STATE_NAMES = ("q1", "qd1", "q2", "qd2")
    STATE_LAYOUT = (("qpos", 0), ("qvel", 0), ("qpos", 1), ("qvel", 1))
    OUTPUT_NAMES = ("q1", "q2")
    OUTPUT_UNITS = ("rad", "rad")
    INPUT_UNITS = ("N·m", "N·m")
    LABELS = ("link 1", "link 2")
    EXPERIMENT = "Example 1 (two-link arm)"
    CAMERA = ((0.0, -2.4, 4.6), (0.0, 0.2, 0.0))  # the arm reaches 2 m around the shoulder
    END_SITE = "end_point"
    # (recommended, largest step that held over 60 s with the Section 5 disturbance), s: docs/timesteps.md
    KNOWN_MODEL = "eq76"  # what computed_torque and smc may use
    UNMODELLED = True  # plant.payload, damping/friction/armature and events: plants/unmodelled.py
    TIMESTEPS: ClassVar[dict[str, tuple[float | None, float | None]]] = {
        "direct": (1e-3, 5e-3),
        "indirect": (1e-3, 5e-3),
        "nussbaum": (2e-4, 3e-4),
        "pd": (1e-3, 1e-2),
        "smc": (1e-3, 2e-2),  # held at 2e-2, chatters above 5e-3
        "computed_torque": (1e-3, 5e-2),  # the largest step tried: all held
    }
    PARAM_DEFAULTS: ClassVar[dict[str, Any]] = {
        **{f.name: float(f.default) for f in fields(ArmParams)},  # type: ignore[arg-type]
        **{k: Vec(0.0) for k in UNMODELLED_PARAMS},
    }
    PARAM_CONSTRAINTS: ClassVar[dict[str, Any]] = dict.fromkeys(UNMODELLED_PARAMS, "nonnegative")
    X0_DEFAULT = paper.EX1_X0
    UNUSED_MJ_STAGES: ClassVar[tuple[str, ...]] = ("contact", "constraint")  # no colliding geom, no limit

    def __init__(self, params: Mapping[str, Any], control_direction: int, timestep: float, integrator: str):
        self.section = self.param_section(params)  # damping, frictionloss, armature: float arrays (2,)
        self.params = ArmParams(**rigid_params(self.section))
        self.control_direction = control_direction
        self.model = build_arm_model(self.params, control_direction, timestep, integrator)
        self.data = new_data(self.model)  # a sweep worker's recycled MjData when one fits

    @classmethod
    def validate_params(cls, params):
        ArmParams(**rigid_params(params)).validate()

    def forces(self):
        return arm_forces, ArmForceParams(self.P)

    def gain_matrix(self, x):
        """``control_direction`` · G(x) of :func:`arm_F_G`, the very same array, without its drift F."""
        G = np.linalg.inv(arm_mass_matrix(np.asarray(x, float)[[0, 2]], self.params))
        return self.control_direction * (0.5 * (G + G.T))

    def gain_matrices(self, xs):
        """G(x) at every row of xs (n, 4) at once, (n, 2, 2): eq. 77's M(q)^-1 as in :func:`arm_F_G`
        (one call of eq. 76's :func:`~fuzzy_mujoco.paper.arm_eq76.M_eq76` over every q2)."""
        return self._gains(self.gain_inverse(xs)[0])

    def gain_inverse(self, xs):
        """(M, control_direction, gains): G = control_direction·M(q)^-1 at every row of xs, M (n, 2, 2) of
        eq. 76; ``gains(M[rows])`` is ``gain_matrices(xs)[rows]`` bit for bit (the sign report's shortcut,
        :func:`fuzzy_mujoco.io.sign_report.inverse_minors`)."""
        q2 = np.asarray(xs, float)[:, 2]
        M = np.empty((len(q2), 2, 2))
        M[:, 0, 0], M[:, 0, 1], M[:, 1, 1] = interpreted(M_eq76)(arm_coefficients(self.params), q2)
        M[:, 1, 0] = M[:, 0, 1]
        return M, self.control_direction, self._gains

    def _gains(self, M):
        G = np.linalg.inv(M)
        return self.control_direction * (0.5 * (G + np.swapaxes(G, 1, 2)))
