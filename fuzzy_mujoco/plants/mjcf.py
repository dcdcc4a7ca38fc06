"""Any MuJoCo arm as a plant (``plant.type: mjcf``): a user's MJCF, its joints the outputs.

``plant.model: FILE.xml`` (relative to the config's folder) and ``plant.joints: [NAME, ...]`` (default:
every hinge and slide joint, in model order) make a plant of p = len(joints) outputs, each of relative
degree 2: x = [q_1, q̇_1, ..., q_p, q̇_p] read from each joint's ``qpos``/``qvel`` entry, y_i = q_i.

- Inputs: u_i is the generalised force on joint i (N·m for a hinge, N for a slide). A joint the model
  already drives with a torque motor (``<motor>``: fixed gain, no bias, joint transmission) keeps it, its
  ctrlrange as the model says (ctrl = u_i / gear, so the force is u_i whatever the gear); a joint without an actuator gets one, added through ``MjSpec``
  (``fm_motor_<joint>``, gear 1, unlimited). A joint driven by any other actuator (a position servo, ...)
  is refused: it would fight the controller. ``plant.control_direction: -1`` negates every command.
- Gravity, contacts, limits, damping and every other physical term are the model's own: nothing is
  switched off. Joints left out of ``plant.joints`` move freely under them (their actuators get ctrl 0).
- d_i (the ``disturbance``) adds to joint i's ``qfrc_applied``.
- G(x) (``gain_matrix``, for the sign report only) is c·M(q)⁻¹ restricted to the chosen joints' rows and
  columns, with the other joints at ``qpos0``; contact and constraint forces are not in it.

File rules (the config is data): the path must name a regular ``.xml`` file of at most
:data:`MAX_MODEL_BYTES`; every file it names (``<include file>``, meshes, textures, ``meshdir``, ...) must
resolve inside the model's own folder (no absolute path, no ``..``, no symlink out). Errors are one line
naming ``plant.model`` or ``plant.joints``.
"""

from __future__ import annotations

import re
from collections import namedtuple
from pathlib import Path
from typing import Any, ClassVar, Mapping

import mujoco
import numpy as np

from fuzzy_mujoco.errors import AssetError, ConfigError, one_line, short_repr
from fuzzy_mujoco.jit import stage
from fuzzy_mujoco.keys import Key
from fuzzy_mujoco.plants.arm import _INTEGRATORS, _check_control_direction, check_sim
from fuzzy_mujoco.plants.plant import Plant, register_plant

MAX_MODEL_BYTES = 4 * 1024 * 1024
"""Largest MJCF file accepted (a robot arm's MJCF is a few tens of kB; meshes are separate files)."""
MAX_JOINTS = 32
"""Most outputs of one mjcf plant (the rule base of the ``full`` fuzzy form is infeasible far below)."""
_FILE_ATTR = re.compile(r"""\b(file|meshdir|texturedir|assetdir|filename)\s*=\s*["']([^"']*)["']""")
_JOINT_KINDS = {int(mujoco.mjtJoint.mjJNT_HINGE): ("rad", "N·m"), int(mujoco.mjtJoint.mjJNT_SLIDE): ("m", "N")}

MJCF_KEYS = (
    Key("plant.model", None, "the MJCF file of the arm, relative to the config's folder", kind="any"),
    Key(
        "plant.joints",
        None,
        "the joints that are the outputs, in order; null: every hinge and slide joint",
        kind="any",
    ),
)


def _bad(message: str, key: str = "plant.model") -> ConfigError:
    return ConfigError(one_line(message), key=key)


def model_path(value: Any, base_dir: str | Path | None) -> Path:
    """The absolute path of ``plant.model``, checked by the file rules of the module docstring."""
    if not isinstance(value, str) or not value or len(value) > 4096:
        raise _bad(f"expected the path of an MJCF file (.xml), got {short_repr(value)}")
    path = Path(value)
    if not path.is_absolute():
        path = Path(base_dir or ".") / path
    path = path.resolve()
    if path.suffix.lower() != ".xml":
        raise _bad(f"expected an .xml file, got {short_repr(value)}")
    if not path.is_file():
        raise _bad(f"{path}: not a readable file")
    size = path.stat().st_size
    if size > MAX_MODEL_BYTES:
        raise _bad(f"{path}: expected at most {MAX_MODEL_BYTES} bytes, got {size}")
    return path


def check_references(path: Path, text: str, depth: int = 0) -> None:
    """Every file an MJCF names stays inside its folder (recursively through ``<include>``)."""
    folder = path.parent
    for attr, ref in _FILE_ATTR.findall(text):
        target = (folder / ref).resolve()
        if Path(ref).is_absolute() or ".." in Path(ref).parts or not target.is_relative_to(folder):
            raise _bad(f"{path}: {attr}={ref!r} points outside the model's folder {folder}")
        if attr == "file" and target.suffix.lower() == ".xml" and target.is_file() and depth < 8:
            if target.stat().st_size > MAX_MODEL_BYTES:
                raise _bad(f"{target}: expected at most {MAX_MODEL_BYTES} bytes")
            check_references(target, target.read_text(encoding="utf-8", errors="replace"), depth + 1)


def load_spec(path: Path) -> mujoco.MjSpec:
    """The MjSpec of a checked model file (AssetError, one line, if MuJoCo cannot parse it)."""
    check_references(path, path.read_text(encoding="utf-8", errors="replace"))
    try:
        return mujoco.MjSpec.from_file(str(path))
    except Exception as exc:  # mujoco raises ValueError with a multi-line message
        raise AssetError(one_line(f"{path}: cannot parse: {' '.join(str(exc).split())}")[:500]) from None


def _compile(spec: mujoco.MjSpec, path: Path) -> mujoco.MjModel:
    try:
        return spec.compile()
    except Exception as exc:
        raise AssetError(one_line(f"{path}: does not compile: {' '.join(str(exc).split())}")[:500]) from None


def _joint_name(model: mujoco.MjModel, j: int) -> str:
    return model.joint(j).name or f"joint{j}"


def select_joints(model: mujoco.MjModel, joints: Any) -> list[int]:
    """Joint ids of ``plant.joints`` (null: every hinge and slide joint), checked."""
    movable = [j for j in range(model.njnt) if int(model.jnt_type[j]) in _JOINT_KINDS]
    if joints is None:
        if not movable:
            raise _bad("the model has no hinge or slide joint", key="plant.joints")
        ids = movable
    else:
        if not isinstance(joints, list) or not joints or not all(isinstance(n, str) for n in joints):
            raise _bad(f"expected a list of joint names, got {short_repr(joints)}", key="plant.joints")
        names = {_joint_name(model, j): j for j in range(model.njnt)}
        ids = []
        for n in joints:
            if n not in names:
                known = ", ".join(_joint_name(model, j) for j in movable)
                raise _bad(
                    f"no joint {short_repr(n)} in the model; its hinge and slide joints: {known}"[:400], "plant.joints"
                )
            if names[n] not in movable:
                raise _bad(f"joint {n!r} is not a hinge or slide joint", key="plant.joints")
            if names[n] in ids:
                raise _bad(f"joint {n!r} is listed twice", key="plant.joints")
            ids.append(names[n])
    if len(ids) > MAX_JOINTS:
        raise _bad(f"expected at most {MAX_JOINTS} joints, got {len(ids)}", key="plant.joints")
    return ids


def _is_motor(model: mujoco.MjModel, a: int) -> bool:
    return (
        int(model.actuator_gaintype[a]) == int(mujoco.mjtGain.mjGAIN_FIXED)
        and int(model.actuator_biastype[a]) == int(mujoco.mjtBias.mjBIAS_NONE)
        and int(model.actuator_dyntype[a]) == int(mujoco.mjtDyn.mjDYN_NONE)
    )


def actuators_for(model: mujoco.MjModel, ids: list[int]) -> list[int | None]:
    """Per chosen joint: the id of the torque motor that drives it, None if no actuator does."""
    out: list[int | None] = []
    for j in ids:
        acts = [
            a
            for a in range(model.nu)
            if int(model.actuator_trntype[a]) == int(mujoco.mjtTrn.mjTRN_JOINT) and int(model.actuator_trnid[a, 0]) == j
        ]
        motors = [a for a in acts if _is_motor(model, a)]
        if len(acts) > 1 or (acts and not motors):
            what = ", ".join(model.actuator(a).name or f"actuator{a}" for a in acts)
            raise _bad(
                f"joint {_joint_name(model, j)!r} is driven by {what}, not by one torque motor (fixed gain, no "
                "bias, no dynamics); remove it from the model or leave the joint out",
                key="plant.joints",
            )
        out.append(motors[0] if motors else None)
    return out


MjcfForceParams = namedtuple("MjcfForceParams", "act dof scale")
MjcfForceParams.__doc__ = """Parameters of :func:`mjcf_forces`: the actuator (ctrl index) and the dof
(qfrc index) of each output (int64, p) and ``scale`` = c / gear_i (p,), so that joint i's force is c·u_i."""


@stage
def mjcf_forces(pp, x, u, d, ctrl, qfrc):
    """ctrl of output i's motor = c·u_i / gear_i (joint force c·u_i); d_i adds to its ``qfrc_applied``."""
    for i in range(pp.act.shape[0]):
        ctrl[pp.act[i]] = pp.scale[i] * u[i]
        qfrc[pp.dof[i]] = d[i]


_SHAPES: dict[tuple[Any, ...], type[MjcfPlant]] = {}


@register_plant
class MjcfPlant(Plant):
    """A user's MJCF arm, one output per chosen joint (``plant.type: mjcf``; see the module docstring)."""

    name = "mjcf"
    KEYS: ClassVar[tuple[Key, ...]] = MJCF_KEYS
    P = 1
    DEGREES = (2,)
    STATE_NAMES = ("q", "qd")
    STATE_LAYOUT = (("qpos", 0), ("qvel", 0))
    X0_DEFAULT = (0.0, 0.0)
    OUTPUT_UNITS: ClassVar[str | tuple[str, ...]] = "rad or m"  # per joint once shaped: hinge or slide
    INPUT_UNITS: ClassVar[str | tuple[str, ...]] = "N·m or N"
    EXPERIMENT = "MJCF arm"
    END_SITE = None
    KNOWN_MODEL: ClassVar[str | None] = "mj_inverse"
    MODEL_PATH: ClassVar[Path | None] = None
    JOINT_IDS: ClassVar[tuple[int, ...]] = ()

    @classmethod
    def for_config(cls, plant_cfg: Mapping[str, Any], base_dir: str | Path | None = None) -> type[Plant]:
        """The class of this model and joint list (cached by path, size, mtime and joints)."""
        path = model_path(plant_cfg.get("model"), base_dir)
        joints = plant_cfg.get("joints")
        st = path.stat()
        key = (str(path), st.st_size, st.st_mtime_ns, tuple(joints) if isinstance(joints, list) else joints)
        if key not in _SHAPES:
            _SHAPES[key] = cls._shape(path, joints)
        return _SHAPES[key]

    @classmethod
    def _shape(cls, path: Path, joints: Any) -> type[MjcfPlant]:
        model = _compile(load_spec(path), path)
        ids = select_joints(model, joints)
        actuators_for(model, ids)  # refuse a joint driven by a non-torque actuator now, at load time
        names = [_joint_name(model, j) for j in ids]
        kinds = [_JOINT_KINDS[int(model.jnt_type[j])] for j in ids]
        layout = []
        for j in ids:
            layout += [("qpos", int(model.jnt_qposadr[j])), ("qvel", int(model.jnt_dofadr[j]))]
        x0 = []
        for j in ids:
            x0 += [float(model.qpos0[model.jnt_qposadr[j]]), 0.0]
        dofs = [int(model.jnt_dofadr[j]) for j in ids]
        # computed torque and smc write every dof through mj_inverse: only when the outputs are all of them
        every_dof = model.nv == len(ids) == model.nq and dofs == list(range(len(ids)))
        site = "end_point" if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_SITE, "end_point") >= 0 else None
        c, ext = np.asarray(model.stat.center, float), float(model.stat.extent)
        attrs = {
            "P": len(ids),
            "DEGREES": (2,) * len(ids),
            "STATE_NAMES": tuple(s for n in names for s in (f"q_{n}", f"qd_{n}")),
            "STATE_LAYOUT": tuple(layout),
            "X0_DEFAULT": tuple(x0),
            "OUTPUT_NAMES": tuple(names),
            "LABELS": tuple(f"joint {n}" for n in names),
            "OUTPUT_UNITS": tuple(k[0] for k in kinds),
            "INPUT_UNITS": tuple(k[1] for k in kinds),
            "EXPERIMENT": f"MJCF {path.name}",
            "CAMERA": (tuple(c + np.array([0.0, -2.0 * ext, 1.2 * ext])), tuple(c)),
            "END_SITE": site,
            "KNOWN_MODEL": "mj_inverse" if every_dof else None,
            "MODEL_PATH": path,
            "JOINT_IDS": tuple(ids),
        }
        return type(f"MjcfPlant_{path.stem}_{len(ids)}", (cls,), attrs)

    @classmethod
    def resolve(cls, plant_cfg: dict[str, Any]) -> None:
        """The resolved config records the absolute model path and the joint names."""
        if cls.MODEL_PATH is not None:
            plant_cfg["model"] = str(cls.MODEL_PATH)
            plant_cfg["joints"] = list(cls.OUTPUT_NAMES)

    @classmethod
    def validate_params(cls, params: Mapping[str, Any]) -> None:
        """ConfigError if any parameter is given: the model file is the physics."""
        if params:
            first = next(iter(params))
            raise ConfigError(
                "an mjcf plant takes its physics from the model file; remove plant.params", key=f"plant.params.{first}"
            )

    def __init__(self, params: Mapping[str, Any], control_direction: int, timestep: float, integrator: str):
        cls = type(self)
        if cls.MODEL_PATH is None:
            raise ConfigError("plant.type mjcf needs plant.model", key="plant.model")
        self.validate_params(params)
        check_sim(timestep, integrator)
        self.params: dict[str, Any] = {}
        self.control_direction = _check_control_direction(control_direction)
        path = cls.MODEL_PATH
        spec = load_spec(path)
        spec.option.timestep = float(timestep)
        spec.option.integrator = _INTEGRATORS[integrator]
        base = _compile(spec, path)
        found = actuators_for(base, list(cls.JOINT_IDS))
        act, added = [], 0
        for j, a in zip(cls.JOINT_IDS, found):
            if a is None:  # a torque motor, added after the model's own: unit gear, no ctrl limit
                m = spec.add_actuator()
                m.name = f"fm_motor_{_joint_name(base, j)}"
                m.target = _joint_name(base, j)
                m.trntype = mujoco.mjtTrn.mjTRN_JOINT
                m.gear = [1.0, 0.0, 0.0, 0.0, 0.0, 0.0]
                act.append(base.nu + added)
                added += 1
            else:
                act.append(a)
        self.model = _compile(spec, path) if any(a is None for a in found) else base
        self.data = mujoco.MjData(self.model)
        self._scratch = mujoco.MjData(self.model)
        self._act = np.array(act, np.int64)
        self._dof = np.array([int(self.model.jnt_dofadr[j]) for j in cls.JOINT_IDS], np.int64)
        self._gear = np.array([float(self.model.actuator_gear[a, 0]) for a in act])

    def forces(self):
        return mjcf_forces, MjcfForceParams(self._act, self._dof, self.control_direction / self._gear)

    def gain_matrix(self, x: np.ndarray) -> np.ndarray:
        """c · M(q)⁻¹[dofs, dofs] at x (the other joints at ``qpos0``), (p, p)."""
        m, d = self.model, self._scratch
        d.qpos[:] = m.qpos0
        d.qvel[:] = 0.0
        for (src, j), v in zip(self.STATE_LAYOUT, np.asarray(x, float)):
            (d.qpos if src == "qpos" else d.qvel)[j] = v
        mujoco.mj_forward(m, d)
        B = np.zeros((len(self._dof), m.nv))
        B[np.arange(len(self._dof)), self._dof] = 1.0
        out = np.zeros_like(B)
        mujoco.mj_solveM(m, d, out, B)  # rows: M⁻¹ b_j
        G = out[:, self._dof].T
        return self.control_direction * G
