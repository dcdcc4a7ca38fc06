"""A plugin's config keys: its ``DEFAULTS`` / ``CONSTRAINTS`` as schema :class:`Key` entries, checked at registration.

A controller's ``DEFAULTS`` (below ``controller.``) and a plant's ``PARAM_DEFAULTS`` (below ``plant.params.``)
declare every key, its default and so its type: a number, ``Vec(x)`` (*per output*), ``List(float, n)``
(a typed list; a plain list default means a list of that many entries of its type), a string, true/false,
``None`` (null or a number, or a list of numbers), or a nested dict (a section). ``CONSTRAINTS`` maps a
declared dotted key to ``"positive"``, ``"nonnegative"``, ``"int>=N"`` or a tuple of allowed values.
:func:`plugin_key_problems` finds what is wrong with them when the plugin registers, so a misspelled rule
or a rule on an undeclared key is an error naming the plugin, never a silently unchecked key.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import replace
from typing import Any

from fuzzy_mujoco.keys import (  # noqa: F401  (the registration checks live with the markers; re-exported)
    TRACKER_LAMBDA,
    Key,
    List,
    MapOf,
    Vec,
    _flatten,
    _list_items,
    plugin_key_problems,
    rule_problem,
)

ARM_UNITS = "rad (arm), plant units (academic)"

# One-line docs and units of the built-in plugins' keys, until their classes carry DOCS / UNITS.
# Relative to the plugin's prefix: controller keys below ``controller.``, plant keys below ``plant.params.``.
BUILTIN_DOCS: dict[str, dict[str, tuple[str, str]]] = {
    "controller": {
        "lambda": ("λ_i of eq. 5, *per output*", "1/s"),
        "k1": ("k1i of eq. 39, *per output*", ""),
        "k0": ("k0i of eq. 39, *per output*", ""),
        "kp": (
            "proportional gain, *per output*; for `computed_torque` the acceleration gain K_p (1/s²) of "
            "ë + K_d ė + K_p e = 0",
            "N·m/rad (arm)",
        ),
        "kd": (
            "derivative gain, *per output*; for `computed_torque` the acceleration gain K_d (1/s) of "
            "ë + K_d ė + K_p e = 0",
            "N·m·s/rad (arm)",
        ),
        "bound": (
            (
                "the known bound on the uncertainty Δ_i = (M − M̂)q̈_r + (C − Ĉ)q̇_r − d + τ_friction (model "
                "error, disturbance, friction); S reaches its boundary layer when bound_i ≥ sup\\|Δ_i\\| "
                "(academic plant, exact eq. 79 model: Δ = −d), *per output*"
            ),
            "N·m (arm)",
        ),
        "eta": ("reaching margin η_i; the switching gain is K_i = bound_i + eta_i, *per output*", "N·m (arm)"),
        "phi": (
            "boundary-layer width Φ_i on S (sat(S/Φ)); ultimately \\|e_i\\| ≤ Φ_i/λ_i, *per output*",
            "rad/s (arm)",
        ),
        **{
            f"nominal.{name}": (
                f"the arm model M̂, Ĉ (eq. 76) of `smc` and `computed_torque` (model: nominal): {doc}",
                unit,
            )
            for name, (doc, unit) in (
                ("m1", ("mass of link 1", "kg")),
                ("me", ("mass of link 2 with its load", "kg")),
                ("l1", ("length of link 1", "m")),
                ("lc1", ("shoulder to link 1's centre of mass", "m")),
                ("lce", ("elbow to link 2's centre of mass", "m")),
                ("I1", ("inertia of link 1 about its centre of mass", "kg·m²")),
                ("Ie", ("inertia of link 2 about its centre of mass", "kg·m²")),
                ("delta_e_deg", ("angle of link 2's centre of mass from the link axis", "deg")),
            )
        },
        "robust.type": ("`sign` (the paper's), or Remark 9(a)'s `tanh`, `sat`, `arctan`, `ratio` (S/(ε+\\|S\\|))", ""),
        "robust.k": ("slope k_ri of the smooth replacements", ""),
        "robust.eps": ("ε_ri of the smooth replacements", ""),
        "k0_adaptive.enabled": ("Remark 9(b): k0 adapts, k̇0i = γ2i \\|S_i\\|", ""),
        "k0_adaptive.gamma2": ("γ2i of Remark 9(b), *per output*", ""),
        "adaptation.gamma0": ("γ0i of eq. 42 (integral gain), *per output*", ""),
        "adaptation.gamma1": ("γ1i of eq. 42 (proportional gain), *per output*", ""),
        "adaptation.sigma": ("σ_i of eq. 42 (e-modification), *per output*", ""),
        "adaptation.theta0": ("initial value of every entry of the integral part of θ (Remark 3)", ""),
        "fuzzy.inputs": (
            (
                "one list of input names per output: state names, `e1`, `ed1`, `S1`, `v1`, `yd1`, and "
                "for the indirect schemes `u2..up`; null: the controller's default (Section 5.1)"
            ),
            "",
        ),
        "fuzzy.universe.lo": ("lower end of every input's universe", ARM_UNITS),
        "fuzzy.universe.hi": ("upper end of every input's universe", ARM_UNITS),
        "fuzzy.universe.n_sets": ("fuzzy sets per input (flat shoulders at both ends)", ""),
        "fuzzy.universe.kind": ("membership functions: `triangular` or `gaussian`", ""),
        "fuzzy.universes": (
            ("per input NAME, overrides of any key of `universe` (control inputs default to [-25, 25])"),
            "",
        ),
        "D": ("the diagonal of D, each ±1 (eq. 63, Lemma 2)", ""),
        "zbar": (
            (
                "default fuzzy inputs when `fuzzy.inputs` is null: `paper`: z̄_i = [x, u_{i+1..p}] (Section "
                "5.1(b)); `x`: the state (Remark 5); `x_E`: the state and e_i, ė_i"
            ),
            "",
        ),
        "nussbaum.choice": ("Table 1's sign choice, 1-4", ""),
        "nussbaum.function": ("`N1`..`N4` or the sine variants `N1s`..`N4s` (N3 = cos(πζ/2)e^{ζ²}, eq. 68)", ""),
        "nussbaum.zeta0": ("ζ(0) (chosen; the paper prints none)", ""),
    },
    "plant.params": {
        "m1": ("mass of link 1 (Section 5.1)", "kg"),
        "me": ("mass of link 2 with its load", "kg"),
        "l1": ("length of link 1, shoulder to elbow", "m"),
        "lc1": ("shoulder to the centre of mass of link 1", "m"),
        "lce": ("elbow to the centre of mass of link 2", "m"),
        "I1": ("moment of inertia of link 1 about its centre of mass", "kg·m²"),
        "Ie": ("moment of inertia of link 2 about its centre of mass", "kg·m²"),
        "delta_e_deg": ("angle of link 2's centre of mass from the link axis", "deg"),
        "damping": ("viscous joint damping *per joint* (MJCF `damping`; not in eq. 76)", "N·m·s/rad"),
        "frictionloss": ("dry joint friction *per joint* (MuJoCo's friction-loss constraint; not in eq. 76)", "N·m"),
        "armature": ("rotor inertia added to M_ii, *per joint* (MJCF `armature`; not in eq. 76)", "kg·m²"),
    },
}

# Shared sections whose free-form ``{}`` default means NAME → partial copy of a sibling section.
BUILTIN_TEMPLATES = {"controller.fuzzy.universes": "controller.fuzzy.universe"}


# Built-in plugin keys whose None default is checked by their consumer, not as a nullable number.
BUILTIN_KINDS = {"controller.fuzzy.inputs": "any"}


def _plugin_key(path: str, rel: str, default: Any, rule: Any, doc: str, unit: str) -> Key:
    template = default.template if isinstance(default, MapOf) else BUILTIN_TEMPLATES.get(path, "")
    if isinstance(default, MapOf):
        template = path.rsplit(".", 1)[0] + "." + template
    if template:
        return Key(path, default, doc, unit=unit, rule=rule, kind="map_of", template=template)
    if isinstance(default, List):
        items = (default.item, default.n)
        return Key(path, default.value, doc, unit, "list", rule, nullable=default.value is None, items=items)
    if isinstance(default, list):
        return Key(path, list(default), doc, unit, "list", rule, items=_list_items(default) or (float, None))
    if default is None:
        kind = BUILTIN_KINDS.get(path, "optional")
        return Key(path, None, doc, unit, kind, rule, nullable=True)
    return Key(path, default, doc, unit=unit, rule=rule)


def plugin_keys(
    prefix: str,
    defaults: Mapping[str, Any],
    constraints: Mapping[str, Any],
    docs: Mapping[str, str] | None = None,
    units: Mapping[str, str] | None = None,
) -> list[Key]:
    """The :class:`Key` entries of a plugin's defaults below ``prefix`` (``controller`` or ``plant.params``)."""
    docs, units = dict(docs or {}), dict(units or {})
    fallback = BUILTIN_DOCS.get(prefix, {})
    keys = []
    for rel, default in _flatten(defaults):
        doc, unit = fallback.get(rel, ("", ""))
        keys.append(_plugin_key(f"{prefix}.{rel}", rel, default, constraints.get(rel), docs.get(rel, doc), unit))
        if rel in units:
            keys[-1] = replace(keys[-1], unit=units[rel])
    return keys


def controller_keys(ctrl_cls: Any) -> list[Key]:
    """The keys below ``controller.`` of a controller class (beside ``controller.type``).

    A controller that does not declare ``lambda`` gets it from the schema: the chain computes S (eq. 7)
    and v (eq. 27) for every controller, so λ is always a key, never a hidden requirement.
    """
    constraints = getattr(ctrl_cls, "CONSTRAINTS", {})
    keys = plugin_keys(
        "controller", ctrl_cls.DEFAULTS, constraints, getattr(ctrl_cls, "DOCS", None), getattr(ctrl_cls, "UNITS", None)
    )
    if TRACKER_LAMBDA not in ctrl_cls.DEFAULTS:
        doc = "λ_i of S = ė + λe (eq. 7) and v = ÿ_d + λė (eq. 27), which the chain computes for every controller"
        keys.insert(0, Key("controller.lambda", Vec(1.0), doc, "1/s", rule=constraints.get(TRACKER_LAMBDA, "positive")))
    return keys
