"""Unmodelled dynamics of the arm, written into the MjSpec before compiling, and mid-run events.

Eq. (76) is rigid and frictionless with a fixed load. Here a config adds, per joint i,

- viscous damping b_i (``plant.params.damping``, N·m·s/rad): τ_i = −b_i q̇_i;
- dry friction (``plant.params.frictionloss``, N·m): MuJoCo's friction-loss constraint, |τ_i| ≤ f_i;
- rotor inertia (``plant.params.armature``, kg·m²): added to M_ii;

and a point mass m_p (``plant.payload.mass``, kg) in a body ``payload`` fixed to link 2 at the
``end_point`` site, with its mass at ``plant.payload.offset`` (m, link-2 axes, from the site). A point
mass at r = (r_x, r_y) in the link-2 frame (from the elbow) changes the coefficients of eq. (76) by

    Δa1 = m_p (l1² + r_x² + r_y²),  Δa2 = m_p (r_x² + r_y²),  Δa3 = m_p l1 r_x,  Δa4 = −m_p l1 r_y,

(:func:`payload_coefficients`; the kinetic energy of the mass is ½ m_p |l1 q̇1 e⊥(q1) + (q̇1 + q̇2)
R(q1 + q2) r⊥|², whose cross term is m_p l1 q̇1 (q̇1 + q̇2)(r_x cos q2 − r_y sin q2)).

Events (``events: [{t, set: {key: value}}]``) change a parameter in the compiled MjModel at the first
step k with k h ≥ t, without recompiling: MuJoCo recomputes the composite inertia, passive forces and
friction-loss rows from ``body_mass``, ``body_inertia``, ``body_ipos``, ``dof_damping``,
``dof_frictionloss`` and ``dof_armature`` at every step. Derived constants (``body_subtreemass``,
``dof_invweight0``) are not recomputed; they do not enter the dynamics of this unconstrained arm.
A payload picked up mid-run needs its body from the start: :func:`needs_payload_body` says when, and
the body is then compiled with mass 0 (a massless body without joints changes nothing: M(q) is eq. 76
to the last bit). Friction loss set by an event needs MuJoCo's friction-loss constraint enabled
(do not set ``mjDSBL_FRICTIONLOSS`` when an event touches it).
"""

from __future__ import annotations

import math
import numbers
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import mujoco
import numpy as np

from fuzzy_mujoco.errors import AssetError, ConfigError
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.paper.arm_eq76 import M_eq76
from fuzzy_mujoco.plants.arm import (
    UNMODELLED_PARAMS,
    ArmParams,
    arm_mass_matrix,
    build_arm_spec,
    check_sim,
    rigid_params,
)
from fuzzy_mujoco.plants.data_pool import new_data, recycle_data

PAYLOAD_BODY = "payload"
SITE = "end_point"
JOINTS = ("shoulder", "elbow")
JOINT_KEYS = {"damping": "dof_damping", "frictionloss": "dof_frictionloss", "armature": "dof_armature"}


@dataclass(frozen=True)
class Unmodelled:
    """Per-joint damping, friction loss, armature (length 2) and the payload (kg, m)."""

    damping: tuple[float, ...] = (0.0, 0.0)
    frictionloss: tuple[float, ...] = (0.0, 0.0)
    armature: tuple[float, ...] = (0.0, 0.0)
    payload_mass: float = 0.0
    payload_offset: tuple[float, float, float] = (0.0, 0.0, 0.0)
    payload_body: bool = False


def _nonneg(value: Any, n: int, key: str) -> tuple[float, ...]:
    items = value if isinstance(value, (list, tuple)) else [value] * n
    if len(items) != n or any(
        isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) or v < 0 for v in items
    ):
        raise ConfigError(f"expected a number >= 0 or a list of {n} of them, got {value!r}", key=key)
    return tuple(float(v) for v in items)


def _offset(value: Any, key: str) -> tuple[float, float, float]:
    items = list(value) if isinstance(value, (list, tuple)) else None
    if (
        items is None
        or len(items) not in (2, 3)
        or any(isinstance(v, bool) or not isinstance(v, numbers.Real) or not math.isfinite(v) for v in items)
    ):
        raise ConfigError(f"expected [x, y] or [x, y, z] in metres (link-2 axes), got {value!r}", key=key)
    return (float(items[0]), float(items[1]), float(items[2]) if len(items) == 3 else 0.0)


def needs_payload_body(payload_mass: float, events: Sequence[Mapping[str, Any]] | None) -> bool:
    """True if the payload body must exist: a positive mass, or an event that sets ``plant.payload.*``."""
    touched = any(
        str(k).startswith("plant.payload.")
        for ev in (events or ())
        if isinstance(ev, Mapping) and isinstance(ev.get("set"), Mapping)
        for k in ev["set"]
    )
    return payload_mass > 0 or touched


def unmodelled_from_config(
    extra: Mapping[str, Any] | None,
    payload: Mapping[str, Any] | None,
    events: Sequence[Mapping[str, Any]] | None = None,
) -> Unmodelled:
    """Validate ``plant.params.{damping,frictionloss,armature}`` (``extra``) and ``plant.payload``."""
    extra, payload = dict(extra or {}), dict(payload or {})
    vals = {k: _nonneg(extra.get(k, 0.0), 2, f"plant.params.{k}") for k in JOINT_KEYS}
    mass = _nonneg(payload.get("mass", 0.0), 1, "plant.payload.mass")[0]
    offset = _offset(payload.get("offset", [0.0, 0.0, 0.0]), "plant.payload.offset")
    return Unmodelled(
        vals["damping"], vals["frictionloss"], vals["armature"], mass, offset, needs_payload_body(mass, events)
    )


def apply_unmodelled(spec: mujoco.MjSpec, u: Unmodelled) -> mujoco.MjSpec:
    """Write ``u`` into the arm's spec (joints ``shoulder``, ``elbow``; site ``end_point``); returns it."""
    for i, name in enumerate(JOINTS):
        joint = spec.joint(name)
        joint.damping = [u.damping[i], 0.0, 0.0]  # MuJoCo 4: [linear, unused, unused] coefficients
        joint.frictionloss = u.frictionloss[i]
        joint.armature = u.armature[i]
    if u.payload_body:
        site = spec.site(SITE)
        body = spec.body("link2").add_body(name=PAYLOAD_BODY, pos=list(site.pos))
        body.explicitinertial = True
        body.mass = u.payload_mass
        body.ipos = list(u.payload_offset)
        body.inertia = [0.0, 0.0, 0.0]  # a point mass
    return spec


def build_unmodelled_arm(
    p: ArmParams, control_direction: int, timestep: float, integrator: str, u: Unmodelled
) -> mujoco.MjModel:
    """:func:`fuzzy_mujoco.plants.arm.build_arm_model` with ``u`` written into the spec first."""
    check_sim(timestep, integrator)
    spec = apply_unmodelled(build_arm_spec(p, control_direction), u)
    spec.option.timestep = float(timestep)
    spec.option.integrator = getattr(mujoco.mjtIntegrator, f"mjINT_{integrator.upper()}")
    try:
        model = spec.compile()
    except Exception as exc:  # noqa: BLE001 - mujoco raises ValueError with a multi-line message
        raise AssetError(
            f"two_link_arm.xml with unmodelled dynamics: does not compile: {' '.join(str(exc).split())}"
        ) from None
    if u.payload_body:
        release_sameframe(model)
    return model


def is_nominal(pc: Mapping[str, Any], events: Sequence[Mapping[str, Any]] | None) -> bool:
    """True when a plant section has no joint terms and no payload, and there are no events (the rigid eq.-76 arm)."""
    params = pc.get("params") or {}
    joint = any(float(v) != 0.0 for k in UNMODELLED_PARAMS for v in np.ravel(params.get(k, 0.0)))
    return not joint and float((pc.get("payload") or {}).get("mass", 0.0)) == 0.0 and not events


def model_from_config(
    pc: Mapping[str, Any], events: Sequence[Mapping[str, Any]] | None, timestep: float, integrator: str
) -> mujoco.MjModel:
    """The arm's MjModel of a resolved ``plant`` section with ``params.{damping,frictionloss,armature}``, the
    payload, and the payload body that the ``events`` need, written into the MjSpec before compiling.

    Friction loss is MuJoCo's friction-loss constraint: the asset and the chain never set
    ``mjDSBL_FRICTIONLOSS``, and this function clears it in case a modified asset does.
    """
    params = pc["params"]
    um = unmodelled_from_config({k: params[k] for k in UNMODELLED_PARAMS if k in params}, pc.get("payload"), events)
    model = build_unmodelled_arm(
        ArmParams(**rigid_params(params)), pc["control_direction"], float(timestep), integrator, um
    )
    model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    return model


def realise(plant: Any, plan: Any) -> None:
    """Give a built arm plant the model of :func:`model_from_config` for a run's plan (fresh data, reset to
    ``plant.x0``); nothing for a nominal arm or another plant."""
    pc, events = plan.plant, plan.event_list
    if pc["type"] != "arm" or is_nominal(pc, events):
        return
    plant.model = model_from_config(pc, events, plan.sim.timestep, plan.sim.integrator)
    recycle_data(plant.data)  # the nominal model's, built a moment ago for this plant only
    plant.data = new_data(plant.model)
    plant.reset(np.asarray(pc["x0"], float))


def release_sameframe(model: mujoco.MjModel) -> None:
    """Let events move every body's centre of mass: clear MuJoCo's ``body_sameframe`` shortcut.

    The compiler marks a body whose inertial frame coincides with its body frame (``ipos`` = 0) and
    kinematics then skips ``body_ipos``; a later write to ``body_ipos`` (``plant.payload.offset`` as an
    event) would be ignored. Value 0 (mjSAMEFRAME_NONE) always composes ``body_ipos``/``body_iquat``:
    the same numbers, a few more flops.
    """
    model.body_sameframe[:] = 0


def payload_coefficients(p: ArmParams, mass: float, r: Sequence[float]) -> tuple[float, float, float, float]:
    """Δa1..Δa4 of a point mass ``mass`` (kg) at ``r`` = (x, y[, z]) in link-2 axes from the elbow (m)."""
    rx, ry = float(r[0]), float(r[1])
    r2 = rx * rx + ry * ry
    return mass * (p.l1**2 + r2), mass * r2, mass * p.l1 * rx, -mass * p.l1 * ry


def payload_mass_matrix(
    q: np.ndarray, p: ArmParams, mass: float, r: Sequence[float], armature: Sequence[float] = (0.0, 0.0)
) -> np.ndarray:
    """M(q) of eq. (76) plus the point mass's contribution and the armature on the diagonal (kg·m²)."""
    # M(q) is linear in a1..a4: the point mass adds eq. 76's M(q) of its own Δa1..Δa4
    dm11, dm12, dm22 = interpreted(M_eq76)(payload_coefficients(p, mass, r), float(q[1]))
    return arm_mass_matrix(q, p) + np.array([[dm11 + armature[0], dm12], [dm12, dm22 + armature[1]]], float)


# ---- events ----------------------------------------------------------------------------------------

EVENT_FIELDS = ("body_mass", "body_inertia", "body_ipos", "dof_damping", "dof_frictionloss", "dof_armature")


def _targets(key: str, model: mujoco.MjModel, where: str) -> tuple[str, list[int], int]:
    """(field, flat indices, values expected) of an event key; ConfigError for anything else."""

    def body(name: str) -> int:
        b = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, name)
        if b < 0:
            raise ConfigError(
                f"the model has no body {name!r}; set plant.payload.mass (0 is fine) or "
                "let events name plant.payload.* before the model is built",
                key=where,
            )
        return b

    if key == "plant.payload.mass":
        return "body_mass", [body(PAYLOAD_BODY)], 1
    if key == "plant.payload.offset":
        b = body(PAYLOAD_BODY)
        return "body_ipos", [3 * b, 3 * b + 1, 3 * b + 2], 3
    if key in ("plant.params.m1", "plant.params.me"):
        return "body_mass", [body("link1" if key.endswith("m1") else "link2")], 1
    if key in ("plant.params.I1", "plant.params.Ie"):
        b = body("link1" if key.endswith("I1") else "link2")
        return "body_inertia", [3 * b, 3 * b + 1, 3 * b + 2], 1  # one number for the three axes
    name = key.removeprefix("plant.params.")
    if key.startswith("plant.params.") and name in JOINT_KEYS:
        dofs = [int(model.jnt_dofadr[mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_JOINT, j)]) for j in JOINTS]
        return JOINT_KEYS[name], dofs, 0  # 0: one number or one per joint
    raise ConfigError(
        f"{key!r} cannot be changed mid-run; events may set plant.payload.mass, plant.payload.offset, "
        "plant.params.{damping,frictionloss,armature,m1,me,I1,Ie}",
        key=where,
    )


def _values(value: Any, n_idx: int, expected: int, field: str, where: str) -> list[float]:
    if expected == 3:
        return list(_offset(value, where))
    items = value if isinstance(value, (list, tuple)) and expected == 0 else [value] * n_idx
    if len(items) != n_idx:
        raise ConfigError(f"expected one number or a list of {n_idx}, got {value!r}", key=where)
    positive = field in ("body_mass", "body_inertia") and "payload" not in where
    out: list[float] = []
    for v in items:
        if (
            isinstance(v, bool)
            or not isinstance(v, numbers.Real)
            or not math.isfinite(v)
            or v < 0
            or (positive and v == 0)
        ):
            raise ConfigError(f"expected a finite number {'> 0' if positive else '>= 0'}, got {v!r}", key=where)
        out.append(float(v))
    return out


def event_schedule(
    events: Sequence[Mapping[str, Any]] | None, model: mujoco.MjModel, timestep: float, duration: float | None = None
) -> list[tuple[int, str, int, float]]:
    """Sorted ``(step, field, flat index, value)`` of the events; later list entries win at one step.

    An event at t applies at the start of physics step ceil(t / timestep), before that step's controller
    update: so t = 0 applies before the first step, and with ``duration`` a t whose step is not one of the
    run's round(duration / timestep) steps (t = duration, or within the last step) is refused.
    """
    if events is None:
        return []
    n_steps = None if duration is None else int(round(float(duration) / timestep))
    if not isinstance(events, (list, tuple)) or len(events) > 10_000:
        raise ConfigError("expected a list of at most 10000 {t, set} mappings", key="events")
    out: list[tuple[int, str, int, float]] = []
    for i, ev in enumerate(events):
        where = f"events[{i}]"
        if not isinstance(ev, Mapping) or set(ev) != {"t", "set"} or not isinstance(ev["set"], Mapping):
            raise ConfigError(f"expected {{t: seconds, set: {{key: value}}}}, got {ev!r}"[:200], key=where)
        t = ev["t"]
        if isinstance(t, bool) or not isinstance(t, numbers.Real) or not math.isfinite(t) or t < 0:
            raise ConfigError(f"expected a time >= 0 s, got {t!r}", key=f"{where}.t")
        step = max(0, math.ceil(float(t) / timestep - 1e-9))
        if n_steps is not None and step >= n_steps:  # it would apply at a step the run never takes
            raise ConfigError(
                f"expected a time before the end of the run, at most {(n_steps - 1) * timestep:.9g} s (an event "
                f"applies at the start of the first step at or after t; the run has {n_steps} steps of "
                f"{timestep:g} s), got {t!r}",
                key=f"{where}.t",
            )
        for key, value in ev["set"].items():
            field, idx, expected = _targets(str(key), model, f"{where}.set.{key}")
            vals = _values(value, len(idx), expected, field, f"{where}.set.{key}")
            out.extend((step, field, j, v) for j, v in zip(idx, vals))
    return sorted(out, key=lambda e: e[0])  # stable: list order within a step


def apply_event(model: mujoco.MjModel, field: str, index: int, value: float) -> None:
    """Write one scheduled change into the compiled model (flat index into the field)."""
    getattr(model, field).reshape(-1)[index] = value


def event_arrays(schedule: Sequence[tuple[int, str, int, float]]) -> tuple[np.ndarray, ...]:
    """(steps int64, field codes int64 into EVENT_FIELDS, flat indices int64, values float64)."""
    return (
        np.array([e[0] for e in schedule], np.int64),
        np.array([EVENT_FIELDS.index(e[1]) for e in schedule], np.int64),
        np.array([e[2] for e in schedule], np.int64),
        np.array([e[3] for e in schedule], float),
    )


def event_views(model: mujoco.MjModel) -> tuple[np.ndarray, ...]:
    """Flat writable views of the EVENT_FIELDS of ``model`` (they alias the C arrays); the chain's events
    stage (:func:`fuzzy_mujoco.sim.chain.apply_events`) writes the schedule through them."""
    return tuple(getattr(model, f).reshape(-1) for f in EVENT_FIELDS)
