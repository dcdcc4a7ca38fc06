"""The plant plugin interface and the registry: thin shells over a compiled MuJoCo model.

A plant class declares, once, as data, everything the rest of the package asks it (viz, CLI, config
loader, baselines, controllers):

- its shape: ``P`` inputs/outputs, relative ``DEGREES``, ``STATE_NAMES`` and ``STATE_LAYOUT`` (which
  ``qpos``/``qvel`` entry each x_j reads, e.g. ``(("qpos", 0), ("qvel", 0), ...)``), ``OUTPUT_NAMES``;
- what it means: ``OUTPUT_UNITS`` and ``INPUT_UNITS`` (a string or one per output), ``LABELS`` (what a
  figure calls output i, e.g. ``link 1``), ``EXPERIMENT`` (a figure's title), ``CAMERA`` (the 3D view's
  (eye, target), m), ``END_SITE`` (the MJCF site whose path the 3D view draws; None: none);
- ``TIMESTEPS``: per controller name, (recommended step, largest step that held) in s, either None;
- ``KNOWN_MODEL``: the model the model-based baselines may use: ``eq76`` (the arm), ``eq79`` (the
  academic plant), ``mj_inverse`` (u_i is joint i's force and the outputs are all the model's dofs, so
  ``mj_inverse`` of ``model`` is the inverse dynamics), None: none (computed_torque and smc refuse it);
- ``UNMODELLED``: whether ``plant.payload`` and ``events`` apply (:mod:`fuzzy_mujoco.plants.unmodelled`);
- its physical parameters (``PARAM_DEFAULTS``, ``PARAM_CONSTRAINTS``) and ``X0_DEFAULT``;
- its MJCF, compiled in ``__init__(params, control_direction, timestep, integrator)`` into ``model``
  and ``data``, with ``params`` and ``control_direction`` kept as attributes (``param_section(params)``
  gives ``plant.params`` typed and read-only, e.g. ``sec.l1``);
- ``forces()``: the compiled stage ``forces(params, x, u, d, ctrl, qfrc)`` that writes the generalised
  forces of the step (MuJoCo's ``ctrl`` and ``qfrc_applied``) from the state x at its start, the applied
  input u and the disturbance d, with its named-tuple params;
- ``gain_matrix(x)``: the true G(x) of ÿ = F(x) + G(x)u, (P, P), for the sign report only (controllers
  never see it). It is called once at x0 when the plant is built, so a bug in it stops the run at start.

A plant whose shape depends on its config (``plant.type: mjcf``) overrides the classmethod
``for_config(plant_cfg, base_dir)`` to return a class of the right shape. The chain
(:mod:`fuzzy_mujoco.sim.chain`) alone calls ``mj_step``. Plants register with :func:`register_plant`, or
through the entry-point group ``fuzzy_mujoco.plants``; either way :func:`check_plant_class` checks the
declared attributes first (docs/plants.md).
"""

from __future__ import annotations

from pathlib import Path
from typing import Any, ClassVar, Mapping, cast

import mujoco
import numpy as np

from fuzzy_mujoco.errors import FuzzyMujocoError, one_line
from fuzzy_mujoco.jit import interpreted
from fuzzy_mujoco.keys import Section
from fuzzy_mujoco.registry import Registry, key_paths

ENTRY_POINT_GROUP = "fuzzy_mujoco.plants"

REQUIRED = (
    "name (str)",
    "P (int >= 1)",
    "DEGREES (P ints >= 1)",
    "STATE_NAMES (sum(DEGREES) strings)",
    "STATE_LAYOUT (one ('qpos'|'qvel', index) per state)",
    "X0_DEFAULT (one number per state)",
    "forces()",
    "gain_matrix(x)",
    "and, once built, model, data, params, control_direction",
)
"""What :func:`check_plant_class` and :func:`check_plant` require, as their messages list it."""


class PlantError(FuzzyMujocoError):
    """A plant class or a built plant breaks the plant interface (the message names the plant)."""


class Plant:
    """Base class of plants. ``x`` follows eq. 1: [y_1, ẏ_1, ..., y_p, ẏ_p] for r_i = 2."""

    name: ClassVar[str] = ""
    P: ClassVar[int] = 2
    DEGREES: ClassVar[tuple[int, ...]] = (2, 2)
    STATE_NAMES: ClassVar[tuple[str, ...]] = ()
    STATE_LAYOUT: ClassVar[tuple[tuple[str, int], ...]] = (("qpos", 0), ("qvel", 0), ("qpos", 1), ("qvel", 1))
    OUTPUT_NAMES: ClassVar[tuple[str, ...]] = ()
    OUTPUT_UNITS: ClassVar[str | tuple[str, ...]] = "a.u."
    INPUT_UNITS: ClassVar[str | tuple[str, ...]] = "a.u."
    LABELS: ClassVar[tuple[str, ...]] = ()
    EXPERIMENT: ClassVar[str] = ""
    CAMERA: ClassVar[tuple[tuple[float, float, float], tuple[float, float, float]] | None] = None
    END_SITE: ClassVar[str | None] = "end_point"
    TIMESTEPS: ClassVar[dict[str, tuple[float | None, float | None]]] = {}
    KNOWN_MODEL: ClassVar[str | None] = None
    UNMODELLED: ClassVar[bool] = False
    PARAM_DEFAULTS: ClassVar[dict[str, Any]] = {}
    PARAM_CONSTRAINTS: ClassVar[dict[str, Any]] = {}
    X0_DEFAULT: ClassVar[tuple[float, ...]] = ()

    model: mujoco.MjModel
    data: mujoco.MjData
    params: Any
    control_direction: int

    @classmethod
    def for_config(cls, plant_cfg: Mapping[str, Any], base_dir: str | Path | None = None) -> type[Plant]:
        """The class of this plant for a ``plant`` section (a plant of fixed shape: ``cls`` itself)."""
        return cls

    @classmethod
    def resolve(cls, plant_cfg: dict[str, Any]) -> None:
        """Make the resolved ``plant`` section explicit (e.g. an absolute model path); default: nothing."""

    @classmethod
    def param_section(cls, params: Mapping[str, Any]) -> Section:
        """``plant.params`` typed and read-only, by ``PARAM_DEFAULTS`` (:class:`~fuzzy_mujoco.keys.Section`:
        a ``Vec`` key is a float array, one per output); what ``__init__`` reads its parameters from."""
        return Section(params, cls.PARAM_DEFAULTS)

    @classmethod
    def validate_params(cls, params: Mapping[str, Any]) -> None:
        """Raise ConfigError for physically meaningless parameters."""

    @classmethod
    def label(cls, i: int) -> str:
        """What a figure calls output i (0-based): ``LABELS[i]``, else ``output i+1``."""
        return cls.LABELS[i] if i < len(cls.LABELS) else f"output {i + 1}"

    @classmethod
    def units(cls) -> tuple[list[str], list[str]]:
        """(output units, input units), one per output."""
        return _per_output(cls.OUTPUT_UNITS, cls.P), _per_output(cls.INPUT_UNITS, cls.P)

    def forces(self) -> tuple[Any, Any]:  # pragma: no cover - interface
        """(stage, params) of the generalised forces (see the module docstring)."""
        raise NotImplementedError

    def gain_matrix(self, x: np.ndarray) -> np.ndarray:  # pragma: no cover - interface
        """The true G(x) (for diagnostics only; controllers never see it)."""
        raise NotImplementedError

    def layout(self) -> tuple[np.ndarray, np.ndarray]:
        """(source, index) arrays of ``STATE_LAYOUT``: source 0 reads ``qpos``, 1 ``qvel``."""
        src = np.array([0 if s == "qpos" else 1 for s, _ in self.STATE_LAYOUT], np.int64)
        idx = np.array([j for _, j in self.STATE_LAYOUT], np.int64)
        return src, idx

    def reset(self, x0: np.ndarray) -> None:
        """Set x = x0 (through ``STATE_LAYOUT``) with every applied force cleared."""
        x0 = np.asarray(x0, float).reshape(len(self.STATE_LAYOUT))
        d = self.data
        mujoco.mj_resetData(self.model, d)
        for (src, j), v in zip(self.STATE_LAYOUT, x0):
            (d.qpos if src == "qpos" else d.qvel)[j] = v
        mujoco.mj_forward(self.model, d)

    def state(self) -> np.ndarray:
        """A copy of x read from ``qpos``/``qvel``."""
        d = self.data
        return np.array([(d.qpos if s == "qpos" else d.qvel)[j] for s, j in self.STATE_LAYOUT], float)

    def apply(self, u: np.ndarray, d: np.ndarray) -> None:
        """Write the forces of the next step from the current state (the chain's stage, interpreted)."""
        fn, params = self.forces()
        u = np.asarray(u, float).reshape(self.P)
        d = np.asarray(d, float).reshape(self.P)
        interpreted(fn)(params, self.state(), u, d, self.data.ctrl, self.data.qfrc_applied)


def _per_output(value: Any, p: int) -> list[str]:
    if isinstance(value, str):
        return [value] * p
    return [str(v) for v in value][:p] + ["a.u."] * (p - len(value))


def _fail(cls: Any, what: str) -> PlantError:
    who = getattr(cls, "name", "") or getattr(cls, "__qualname__", repr(cls))
    where = getattr(cls, "__module__", "?")
    return PlantError(one_line(f"plant {who!r} ({where}): {what}; a plant declares {', '.join(REQUIRED)}")[:900])


def check_plant_class(cls: Any) -> None:
    """PlantError naming the plant and listing :data:`REQUIRED` if ``cls`` breaks the declared shape."""
    if not (isinstance(cls, type) and issubclass(cls, Plant)):
        raise _fail(cls, "is not a fuzzy_mujoco.plants.plant.Plant subclass")
    if not isinstance(cls.name, str) or not cls.name:
        raise _fail(cls, "has no name")
    p, deg = cls.P, cls.DEGREES
    if isinstance(p, bool) or not isinstance(p, int) or p < 1:
        raise _fail(cls, f"P is {p!r}, expected an int >= 1")
    if not isinstance(deg, tuple) or len(deg) != p or not all(isinstance(r, int) and r >= 1 for r in deg):
        raise _fail(cls, f"DEGREES is {deg!r}, expected {p} ints >= 1")
    n = sum(deg)
    for attr in ("STATE_NAMES", "STATE_LAYOUT", "X0_DEFAULT"):
        value = getattr(cls, attr, None)
        if not isinstance(value, (tuple, list)) or len(value) != n:
            raise _fail(cls, f"{attr} is {value!r:.80}, expected {n} entries (sum of DEGREES)")
    if not all(
        isinstance(e, tuple) and len(e) == 2 and e[0] in ("qpos", "qvel") and isinstance(e[1], int)
        for e in cls.STATE_LAYOUT
    ):
        raise _fail(cls, "STATE_LAYOUT entries must be ('qpos' or 'qvel', int)")
    for method in ("forces", "gain_matrix"):
        if getattr(cls, method) is getattr(Plant, method):
            raise _fail(cls, f"does not define {method}()")


def check_plant(plant: Plant) -> None:
    """After ``__init__`` and ``reset``: the built plant's attributes, its end site and G(x0) (P, P) finite."""
    cls = type(plant)
    for attr in ("model", "data", "params", "control_direction"):
        if not hasattr(plant, attr):
            raise _fail(cls, f"has no attribute {attr!r} after __init__")
    if not isinstance(plant.model, mujoco.MjModel) or not isinstance(plant.data, mujoco.MjData):
        raise _fail(cls, "model and data must be a mujoco.MjModel and its mujoco.MjData")
    site = cls.END_SITE
    if site is not None and mujoco.mj_name2id(plant.model, mujoco.mjtObj.mjOBJ_SITE, site) < 0:
        raise _fail(cls, f"END_SITE {site!r} is not a site of its model (set END_SITE = None for none)")
    x = plant.state()
    try:
        G = np.asarray(plant.gain_matrix(x), float)
    except Exception as exc:  # someone else's code: name it, one line
        raise _fail(cls, f"gain_matrix(x0) raised {type(exc).__name__}: {exc}") from None
    if G.shape != (cls.P, cls.P) or not np.all(np.isfinite(G)):
        raise _fail(
            cls,
            f"gain_matrix(x0) returned shape {G.shape} {'finite' if np.all(np.isfinite(G)) else 'non-finite'}, expected ({cls.P}, {cls.P}) finite",
        )


def _check_class(cls: type[Plant]) -> None:
    if not getattr(cls, "name", ""):
        raise ValueError(f"{cls.__qualname__} has no name")
    check_plant_class(cls)


def _load(ep: Any) -> type[Plant]:
    """The plant class an entry point names, checked; a :class:`PlantError` naming it and its package."""
    try:
        cls = ep.load()
    except Exception as exc:  # someone else's package: name it, one line
        dist = getattr(ep.dist, "name", "?")
        raise PlantError(
            one_line(
                f"plant entry point {ep.name!r} = {ep.value!r} (package {dist}) does not load: "
                f"{type(exc).__name__}: {exc}"
            )[:500]
        ) from None
    check_plant_class(cls)
    return cls


def _keys(cls: type[Plant]) -> list[str]:
    own = [str(k.path) for k in getattr(cls, "KEYS", ()) if hasattr(k, "path")]
    return own + key_paths(cls.PARAM_DEFAULTS or {}, "plant.params")


PLANTS: Registry[Plant] = Registry(
    "plant", "fuzzy_mujoco.plants.builtin_plants", check=_check_class, load=_load, keys=_keys
)
"""The plants' registry (:mod:`fuzzy_mujoco.registry`): ``plant.type`` → class."""
_PLANTS = PLANTS.classes


def register_plant(cls: type[Plant]) -> type[Plant]:
    """Class decorator: make ``cls`` available as ``plant.type: <cls.name>`` (checked first)."""
    return PLANTS.register(cls)


def available_plants() -> list[str]:
    """Names of built-in and installed third-party plants."""
    return PLANTS.names()


def get_plant_class(name: Any) -> type[Plant]:
    """The plant class registered as ``name``; ConfigError listing the valid names otherwise."""
    return PLANTS.get(name)


def known_plant(name: Any) -> type[Plant] | None:
    """The class of ``name`` for what it declares (labels, units, camera), None if it cannot be loaded
    (a plugin not installed here, e.g. when reading someone else's run folder)."""
    try:
        return get_plant_class(name)
    except Exception:  # someone else's package or a missing one: the caller falls back to generic words
        return None


def plant_class(plant_cfg: Mapping[str, Any], base_dir: str | Path | None = None) -> type[Plant]:
    """The class that simulates a ``plant`` section: its type's class, shaped by ``for_config``."""
    cls = get_plant_class(plant_cfg.get("type", "arm"))
    shaped = cls.for_config(plant_cfg, base_dir)
    if shaped is not cls:
        check_plant_class(shaped)
    return shaped


def timestep_advice(plant_cls: Any, ctrl_cls: Any) -> tuple[float | None, float | None]:
    """(recommended, largest stable) step in s of a controller on a plant.

    A controller's own ``RECOMMENDED_TIMESTEP`` / ``MAX_STABLE_TIMESTEP`` entry for the plant's name wins
    (a plugin controller may know a plant); otherwise the plant's ``TIMESTEPS`` entry for the controller.
    """
    name = getattr(plant_cls, "name", "")
    own = getattr(plant_cls, "TIMESTEPS", {}).get(getattr(ctrl_cls, "name", ""), (None, None))
    rec = getattr(ctrl_cls, "RECOMMENDED_TIMESTEP", {}).get(name, own[0])
    stable = getattr(ctrl_cls, "MAX_STABLE_TIMESTEP", {}).get(name, own[1])
    return rec, stable


_SPECS: dict[tuple[str, int, int], mujoco.MjSpec] = {}
SPECS_KEPT = 8  # parsed MJCF files kept per process (each a few kB)


def asset_spec(path: str | Path) -> mujoco.MjSpec:
    """A fresh :class:`mujoco.MjSpec` of the MJCF file at ``path``: a copy of the file parsed once per process.

    A sweep builds a model per run when a physical parameter varies; parsing the XML was half of it. The
    copy is independent (what a caller writes into it never reaches the kept parse). A parse is kept only
    if a copy of it compiles to the very model of a fresh parse, array by array (:func:`_copies_faithfully`:
    MuJoCo 4.0's ``MjSpec.copy`` drops an actuator whose joint does not exist, for one); otherwise each
    call parses the file again, as before. The file is parsed again when its size or modification time
    changes. AssetError (one line) if it does not parse.
    """
    from fuzzy_mujoco.errors import AssetError

    text = str(path)
    try:
        st = Path(text).stat()
        tag = (text, st.st_mtime_ns, st.st_size)
    except OSError:
        tag = (text, -1, -1)
    spec = _SPECS.get(tag)
    if spec is not None:
        return spec.copy()
    try:
        spec = mujoco.MjSpec.from_file(text)
    except Exception as exc:  # mujoco raises ValueError with a multi-line message
        raise AssetError(f"{text}: cannot parse: {' '.join(str(exc).split())}") from None
    if _copies_faithfully(spec, text):
        if len(_SPECS) >= SPECS_KEPT:
            _SPECS.clear()
        _SPECS[tag] = spec
        return spec.copy()
    return spec


def model_arrays(model: mujoco.MjModel) -> dict[str, bytes]:
    """Every array and number of a compiled model, its options and its statistics, as bytes (to compare)."""
    out = {}
    for owner, prefix in ((model, ""), (model.opt, "opt."), (model.stat, "stat.")):
        for name in dir(owner):
            if name.startswith("_"):
                continue
            try:
                value = getattr(owner, name)
            except Exception:  # noqa: BLE001, S112  # nosec B112  # a field this model does not have
                continue
            if isinstance(value, (np.ndarray, int, float)):
                out[prefix + name] = np.asarray(value).tobytes()
    return out


def _copies_faithfully(spec: mujoco.MjSpec, path: str) -> bool:
    """Whether a copy of ``spec`` compiles to the model of a fresh parse of ``path`` (False if either fails)."""
    try:
        return model_arrays(spec.copy().compile()) == model_arrays(mujoco.MjSpec.from_file(path).compile())
    except Exception:  # noqa: BLE001 - a file that does not compile: not kept, its own error comes later
        return False


def build_plant(plan: Any) -> Plant:
    """Build and reset the plant of a run's :class:`~fuzzy_mujoco.sim.run_plan.RunPlan`, checked
    (:func:`check_plant`); its model's step is the plan's ``sim.timestep`` (the step's one source)."""
    pc, sim = plan.plant, plan.sim
    cls = plant_class(pc)
    # the registry holds concrete plants, whose __init__ takes (params, control_direction, timestep, integrator)
    plant = cast(Any, cls)(pc["params"], pc["control_direction"], sim.timestep, sim.integrator)
    plant.model.opt.timestep = sim.timestep  # a plugin's MJCF may carry its own: the plan's is the one the loop steps
    plant.reset(np.asarray(pc["x0"], float))
    check_plant(plant)
    return plant
