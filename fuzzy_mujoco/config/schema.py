"""The config schema: every key with its default, type, allowed values, unit and a one-line doc.

This module is the one place a config key is declared. The validator
(:mod:`fuzzy_mujoco.config.validator`), the resolved ``config.yaml`` (its keys, order and defaults) and
the key table of docs/config.md (``python -m fuzzy_mujoco.config.schema_table --markdown``) all read from it.

The base keys (plant, sim, reference, disturbance, metrics, output) are the :data:`BASE_KEYS` below.
A plugin declares its own keys through the same mechanism: a controller's ``DEFAULTS`` and
``CONSTRAINTS`` (below ``controller.``), a plant's ``PARAM_DEFAULTS`` and ``PARAM_CONSTRAINTS`` (below
``plant.params.``) become :class:`Key` entries by :func:`plugin_keys`, with the one-line docs and units of
the class attributes ``DOCS`` / ``UNITS`` (``PARAM_DOCS`` / ``PARAM_UNITS`` for a plant), dotted keys
relative to the plugin's prefix. The built-ins that do not carry ``DOCS`` yet take theirs from
:data:`fuzzy_mujoco.config.plugin_keys.BUILTIN_DOCS`.

Kinds (inferred from the default when not given): ``number`` (a finite float), ``integer``, ``bool``,
``string``, ``vec`` (*per output*: a number or one number per output, marked by :class:`Vec`), ``mapping``
(free-form, checked by its consumer), ``any`` (checked by its consumer), ``map_of`` (NAME → a partial copy
of a sibling section, marked by :class:`MapOf`), ``state`` (one number per state entry), ``per_state``
(a number broadcast to every state entry, or one per entry), ``stride`` (``auto`` or an integer >= 1),
``timeseries`` (``full``, ``every:K`` or ``off``), ``url`` (a rerun URL), ``list`` (a typed list:
:class:`List`, or a plugin's list default). Rules: ``"positive"``, ``"nonnegative"``,
``"int>=N"`` or a tuple of allowed values.
"""

from __future__ import annotations

from collections.abc import Iterable, Mapping
from typing import Any

from fuzzy_mujoco.config.plugin_keys import ARM_UNITS, BUILTIN_DOCS, BUILTIN_TEMPLATES  # noqa: F401  (re-exported)
from fuzzy_mujoco.keys import Key, List, MapOf, Vec, infer_kind  # noqa: F401  (the markers' home; re-exported)
from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.sim.disturbances import KINDS as _DIST_KINDS
from fuzzy_mujoco.sim.sensors import VELOCITY_MODES
from fuzzy_mujoco.sim.trajectories import REFERENCE_TYPES

DISTURBANCE_KINDS = ("none",) + tuple(_DIST_KINDS)
REFERENCE_KINDS = tuple(REFERENCE_TYPES)


RERUN_MODES = ("off", "save", "spawn", "connect")
INTEGRATORS = ("Euler", "implicitfast", "implicit", "RK4")
ENGINES = ("auto", "compiled", "interpreted")
ENGINE_ALIASES = {"reference": "interpreted"}  # deprecated name → name
FALLBACK_TIMESTEP = 1e-3  # s: sim.timestep when the controller recommends none for the plant
MAX_STEPS = 10_000_000  # physics steps of one run: every step is recorded (about 200 bytes), so about 2 GB
RERUN_AUTO_PERIOD = 1e-3  # s: output.rerun_every auto streams at most at 1 kHz of simulated time


BASE_KEYS: tuple[Key, ...] = (
    Key("plant.type", "arm", "the plant: `arm` (eq. 76), `academic` (eq. 78) or a registered plugin"),
    Key("plant.control_direction", 1, "`-1` flips the sign of G(x) (both actuators' gear for the arm)", rule=(1, -1)),
    Key(
        "plant.x0",
        None,
        "x(0), one number per state entry (arm: [q1, q̇1, q2, q̇2]); default: the plant's",
        unit="rad, rad/s (arm)",
        kind="state",
    ),
    Key(
        "plant.payload.mass",
        0.0,
        "(arm) a point mass in a body fixed at link 2's `end_point` site, written into "
        "the model before compiling; 0: none (an `events` entry can pick one up later)",
        unit="kg",
        rule="nonnegative",
    ),
    Key(
        "plant.payload.offset",
        [0.0, 0.0, 0.0],
        "(arm) where the payload's mass sits from `end_point`, in link-2 axes: [x, y] or [x, y, z]",
        unit="m",
        kind="any",
    ),
    Key(
        "sim.duration",
        paper.DURATION,
        "simulated time (Figs. 2-7; the paper prints no horizon)",
        unit="s",
        rule="positive",
    ),
    Key(
        "sim.timestep",
        None,
        "physics step (the controller runs once per step unless `controller.period`); null: "
        "the controller's "
        "recommended step for the plant (else 0.001); above its stable step a warning names the safe one",
        unit="s",
        kind="number",
        rule="positive",
        nullable=True,
    ),
    Key("sim.integrator", "Euler", "MuJoCo's integrator (u is held over the step for all of them)", rule=INTEGRATORS),
    Key(
        "sim.engine",
        "auto",
        "`auto` (compiled when supported), `compiled` or `interpreted` (the same chain run "
        "by CPython); `reference` is the deprecated name of `interpreted`",
        rule=ENGINES,
        aliases=ENGINE_ALIASES,
    ),
    Key(
        "sim.divergence_bound",
        1.0e6,
        "a state entry beyond this ends the run as `diverged`",
        unit=ARM_UNITS,
        rule="positive",
    ),
    Key(
        "sim.torque_limit",
        None,
        "null, or \\|u_i\\| ≤ limit_i *per output*: the applied torque is clipped (last, "
        "after `actuator.delay` and `actuator.time_constant`), the command kept as `u_cmd`",
        unit="N·m (arm)",
        kind="vec",
        rule="positive",
        nullable=True,
    ),
    Key(
        "sim.seed",
        None,
        "the base of every random stream of the run whose own seed is null (sensor noise, white "
        "disturbances; sweeps set it per run); null: 0, so a run stays reproducible",
        kind="integer",
        rule="int>=0",
        nullable=True,
    ),
    Key(
        "reference.type",
        "sinusoid",
        "the desired trajectory: `sinusoid` y_di = A sin(ωt + φ) + c, `multisine` "
        "(`terms`), `step` (`steps`, smoothed) or `file` (a CSV)",
        rule=REFERENCE_KINDS,
    ),
    Key("reference.amplitude", Vec(paper.YD_AMPLITUDE), "A_i, *per output*", unit=ARM_UNITS),
    Key("reference.frequency", Vec(paper.YD_FREQUENCY), "ω_i, *per output*", unit="rad/s"),
    Key("reference.phase", Vec(0.0), "φ_i, *per output*", unit="rad"),
    Key("reference.offset", Vec(0.0), "c_i, *per output* (`sinusoid`, `multisine`)", unit=ARM_UNITS),
    Key(
        "reference.terms",
        None,
        "`multisine`: a list of 1-64 `{amplitude, frequency, phase}` (each *per output*); "
        "y_d = Σ_k A_k sin(ω_k t + φ_k) + offset",
        kind="any",
        nullable=True,
    ),
    Key("reference.initial", Vec(0.0), "`step`: y_d before the first step, *per output*", unit=ARM_UNITS),
    Key(
        "reference.steps",
        None,
        "`step`: a list of 1-10000 `{t, value}` (s; the level reached, *per output*), t "
        "increasing; each step is smoothed by the filter (a/(s+a))^n",
        kind="any",
        nullable=True,
    ),
    Key(
        "reference.filter_order",
        3,
        "`step`: n of the critically damped filter; n ≥ 3 keeps ÿ_d continuous",
        rule="int>=3",
    ),
    Key("reference.bandwidth", 10.0, "`step`: a of the filter", unit="rad/s", rule="positive"),
    Key(
        "reference.file",
        None,
        "`file`: a CSV `t, yd1, yd2` (or with `yd1_dot, yd2_dot, yd1_ddot, yd2_ddot`), "
        "relative to the config's folder, covering [0, sim.duration]",
        kind="string",
        nullable=True,
    ),
    Key(
        "reference.smoothing",
        0.0,
        "`file`: α of the cubic smoothing spline (0 interpolates)",
        unit="s³",
        rule="nonnegative",
    ),
    Key(
        "disturbance.type",
        "square",
        "`square` (starts at +A), `sinusoid`, `impulse`, `step`, `white` or `none`; "
        "`disturbance` may also be a list of such terms, summed",
        rule=DISTURBANCE_KINDS,
    ),
    Key(
        "disturbance.amplitude",
        Vec(paper.DISTURBANCE_AMPLITUDE),
        "*per output*; added to each joint torque (arm) or acceleration (academic)",
        unit="N·m (arm)",
    ),
    Key("disturbance.period", Vec(paper.DISTURBANCE_PERIOD), "*per output*", unit="s", rule="positive"),
    Key(
        "disturbance.phase",
        Vec(0.0),
        "*per output*; `square`: advances the wave by this fraction of a period, `sinusoid`: in rad",
        unit="periods, rad",
    ),
    Key("disturbance.time", 0.0, "`impulse`: start, `step`: switch-on time", unit="s"),
    Key("disturbance.width", 1.0e-3, "`impulse`: duration (the impulse is amplitude·width)", unit="s", rule="positive"),
    Key(
        "disturbance.std",
        Vec(1.0),
        "`white`: standard deviation per physics step, *per output* (PSD std²·h)",
        unit="N·m (arm)",
        rule="nonnegative",
    ),
    Key(
        "disturbance.seed",
        None,
        "`white`: seed of its stream; null: `sim.seed`",
        kind="integer",
        rule="int>=0",
        nullable=True,
    ),
    Key(
        "sensor.noise.std",
        0.0,
        "additive Gaussian noise on the state the controller sees: one number or one per "
        "state entry (arm: [q1, q̇1, q2, q̇2])",
        unit="rad, rad/s (arm)",
        kind="per_state",
        rule="nonnegative",
    ),
    Key(
        "sensor.noise.seed",
        None,
        "seed of the sensor noise; null: `sim.seed` (set per run by a sweep)",
        kind="integer",
        rule="int>=0",
        nullable=True,
    ),
    Key(
        "sensor.quantization",
        None,
        "encoder resolution *per output* (0: that output exact), after the noise: q_s = res·round(q/res); null: none",
        unit="rad per count (arm)",
        kind="vec",
        rule="nonnegative",
        nullable=True,
    ),
    Key(
        "sensor.velocity",
        "measured",
        "`measured`: q̇ plus its own noise; `difference`: the filtered difference of "
        "the sensed angle over the controller period",
        rule=VELOCITY_MODES,
    ),
    Key(
        "sensor.velocity_cutoff",
        None,
        "`difference`: cutoff of its first-order low-pass; null: the raw difference",
        unit="Hz",
        kind="number",
        rule="positive",
        nullable=True,
    ),
    Key("controller.type", "direct", "a registered controller (`fuzzy-mujoco controllers`); its keys follow"),
    Key(
        "controller.period",
        None,
        "controller update period, a multiple of `sim.timestep`: u is held in between "
        "(zero-order hold), the adaptive state advances once per update; null: every step",
        unit="s",
        kind="number",
        rule="positive",
        nullable=True,
    ),
    Key(
        "actuator.delay",
        0.0,
        "command delay, a multiple of `sim.timestep`, at most `sim.duration`: a FIFO that applies zeros until the first command arrives",
        unit="s",
        rule="nonnegative",
    ),
    Key(
        "actuator.time_constant",
        0.0,
        "first-order motor lag τ (exact discretisation); 0: none",
        unit="s",
        rule="nonnegative",
    ),
    Key(
        "events",
        [],
        "`[{t: s, set: {key: value}}, ...]`: change `plant.payload.*` or `plant.params.{damping, "
        "frictionloss, armature, m1, me, I1, Ie}` at the first step at or after t, without recompiling (arm)",
        kind="any",
    ),
    Key(
        "metrics.tracking_tolerance",
        0.05,
        "a completed run whose tail RMS error exceeds this is `not tracking`",
        unit=ARM_UNITS,
        rule="positive",
    ),
    Key("output.rerun", "off", "as `--rerun`", rule=RERUN_MODES),
    Key(
        "output.rerun_url",
        None,
        "with `connect`: the viewer's URL; null: rerun's local default. A host other "
        "than loopback is accepted only from the command line",
        kind="url",
        nullable=True,
    ),
    Key(
        "output.rerun_every",
        "auto",
        "stream every k-th step to rerun; `auto`: at most 1 kHz of simulated time "
        "(the `.npz` follows `output.timeseries`)",
        kind="stride",
        nullable=True,
    ),
    Key("output.progress", "auto", "progress bar: `auto` (on a terminal), `on`, `off`", rule=("auto", "on", "off")),
    Key(
        "output.timeseries",
        "full",
        "what `timeseries.npz` keeps: `full` (every step), `every:K` (every K-th step) "
        "or `off` (no series); the metrics see every step either way. Sweeps: metrics only unless set",
        kind="timeseries",
    ),
    Key("output.compress", False, "deflate `timeseries.npz` (zlib level 1; `numpy.load` reads it either way)"),
)


def controller_keys(ctrl_cls: Any) -> list[Key]:
    """The keys below ``controller.`` of a controller class (:func:`fuzzy_mujoco.config.plugin_keys.controller_keys`)."""
    from fuzzy_mujoco.config.plugin_keys import controller_keys as keys_of

    return keys_of(ctrl_cls)


def plant_keys(plant_cls: Any) -> list[Key]:
    """The keys below ``plant.params.`` of a plant class; a plant without parameters has one free-form key."""
    from fuzzy_mujoco.config.plugin_keys import plugin_keys

    if not plant_cls.PARAM_DEFAULTS:
        return [Key("plant.params", {}, "the plant's physical parameters (this plant has none)", kind="mapping")]
    return plugin_keys(
        "plant.params",
        plant_cls.PARAM_DEFAULTS,
        plant_cls.PARAM_CONSTRAINTS,
        getattr(plant_cls, "PARAM_DOCS", None),
        getattr(plant_cls, "PARAM_UNITS", None),
    )


def config_keys(plant_cls: Any, ctrl_cls: Any) -> list[Key]:
    """Every key of a config with this plant and controller, in the order of the resolved config."""
    base = list(BASE_KEYS)
    ct = next(i for i, k in enumerate(base) if k.path == "controller.type") + 1
    x0 = [Key("plant.x0", [float(v) for v in plant_cls.X0_DEFAULT], base[2].doc, base[2].unit, kind="state")]
    own = list(getattr(plant_cls, "KEYS", ()))  # plant-level keys of a plant (plant.model of mjcf)
    return base[:2] + x0 + own + plant_keys(plant_cls) + base[3:ct] + controller_keys(ctrl_cls) + base[ct:]


def key_tree(keys: Iterable[Key]) -> dict[str, Any]:
    """Nested sections of :class:`Key` leaves, in declaration order."""
    tree: dict[str, Any] = {}
    for key in keys:
        node = tree
        *sections, leaf = key.path.split(".")
        for s in sections:
            node = node.setdefault(s, {})
        node[leaf] = key
    return tree


def lookup(tree: Mapping[str, Any], path: str) -> Any:
    """The section or Key at a dotted path of a :func:`key_tree`, or None."""
    node: Any = tree
    for part in path.split("."):
        if not isinstance(node, dict) or part not in node:
            return None
        node = node[part]
    return node
