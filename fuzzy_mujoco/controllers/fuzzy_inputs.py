"""Which signals each fuzzy system reads: ``controller.fuzzy.inputs`` resolved, checked and turned into bases.

Each output i owns one fuzzy system θ_iᵀψ_i(z_i) (eq. 34 / 62). Its inputs z_i are named signals: a state
name (``q1``, ``qd1``, ... for the arm; ``x1``..``xr`` for any plant), ``e1``, ``ed1`` (ė1), ``S1``,
``v1``, ``yd1`` and, for the indirect schemes, ``u2``..``up`` (eq. 61).

``controller.fuzzy.inputs`` is one of

- ``null`` or ``full``: the controller's default, the paper's (every state, and for controllers 2-3 the
  later inputs u_{i+1..p}: Section 5.1). With n_sets sets per input the rule base of output i has
  n_sets^(2p) rules or more: 3^12 = 531,441 for 6 joints, so this form does not scale with joints;
- ``joint``: each output's fuzzy system reads only its own output's states (q_i and q̇_i for a joint of
  relative degree 2): n_sets^r_i rules per output, whatever p. This is a decentralised controller: the
  paper's analysis (Theorems 1-3) assumes θ_iᵀψ_i(z_i) can approximate the ideal control α_i(z), which
  depends on the whole state, so the joint form leaves it; the coupling between joints becomes part of
  what the robust terms and the adaptation must absorb;
- a list of p lists of names: any inputs.
"""

from __future__ import annotations

import re
from typing import Any, Mapping, Sequence

from fuzzy_mujoco.controllers.controller import PlantInfo
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.keys import Section
from fuzzy_mujoco.paper.fuzzy_basis import FuzzyBasis, InputUniverse
from fuzzy_mujoco.paper.section5 import U_UNIVERSE

_OBS_SIGNALS = {"e": "e", "ed": "e_dot", "S": "S", "v": "v", "yd": "yd"}
_NAME = re.compile(r"^(e|ed|S|v|yd|u|x)([1-9][0-9]*)$")
FUZZY_FORMS = ("full", "joint")
"""The named values of ``controller.fuzzy.inputs`` (besides null and explicit lists)."""


def joint_inputs(info: PlantInfo) -> list[list[str]]:
    """The ``joint`` form: output i's fuzzy system reads its own states x_(i,1..r_i) (e.g. q_i, q̇_i)."""
    out, k = [], 0
    for r in info.degrees:
        out.append(list(info.state_names[k : k + r]))
        k += r
    return out


def signal_getter(name: str, info: PlantInfo, allow_u: Sequence[int] = ()) -> tuple[str, int]:
    """Where the fuzzy input ``name`` comes from: (``"x"``/obs field/``"u"``, index).

    Raises
    ------
    ConfigError
        For a name that is not a signal of this plant (or a u_j not allowed here).
    """
    if name in info.state_names:
        return "x", info.state_names.index(name)
    m = _NAME.match(name)
    if m:
        kind, idx = m.group(1), int(m.group(2)) - 1
        if kind == "x" and idx < len(info.state_names):
            return "x", idx
        if kind in _OBS_SIGNALS and idx < info.p:
            return _OBS_SIGNALS[kind], idx
        if kind == "u" and idx in allow_u:
            return "u", idx
    allowed = list(info.state_names) + [f"{k}{i + 1}" for k in _OBS_SIGNALS for i in range(info.p)]
    allowed += [f"u{j + 1}" for j in allow_u]
    raise ConfigError(
        f"unknown fuzzy input {name!r}; expected one of {', '.join(allowed)}", key="controller.fuzzy.inputs"
    )


def resolve_fuzzy(
    fz: Mapping[str, Any], default_inputs: list[list[str]], info: PlantInfo, allow_u: bool = False
) -> dict[str, Any]:
    """The ``fuzzy`` section (``fz``, e.g. a controller's ``Section(cfg, DEFAULTS).fuzzy``) with
    ``inputs`` and the universe of every used input made explicit and checked, as plain values.

    ``allow_u``: z_i may contain u_{i+1}..u_p (the sequential synthesis of eq. 61). ``default_inputs``
    are the ``full`` form's (the module docstring).
    """
    inputs: Any = fz.get("inputs")
    if inputs is None or inputs == "full":
        inputs = default_inputs
    elif inputs == "joint":
        inputs = joint_inputs(info)
    elif isinstance(inputs, str):
        raise ConfigError(
            f"expected full, joint or a list of input lists, got {inputs!r}", key="controller.fuzzy.inputs"
        )
    if not isinstance(inputs, (list, tuple)) or not all(isinstance(z, (list, tuple)) and z for z in inputs):
        raise ConfigError("expected a list of non-empty lists of input names", key="controller.fuzzy.inputs")
    if len(inputs) != len(default_inputs):
        raise ConfigError(
            f"expected one input list per output ({len(default_inputs)}), got {len(inputs)}",
            key="controller.fuzzy.inputs",
        )
    universe, given = _plain(fz.get("universe", {})), fz.get("universes") or {}
    universes = {}
    for z in inputs:
        for name in z:
            if not isinstance(name, str):
                raise ConfigError(f"input names must be strings, got {name!r}", key="controller.fuzzy.inputs")
            base = dict(universe)
            if name.startswith("u") and name[1:].isdigit():
                base.update(lo=U_UNIVERSE[0], hi=U_UNIVERSE[1])  # Section 5.1(b): u2 on [-25, 25]
            over = given.get(name, {})
            if not isinstance(over, Mapping):
                raise ConfigError(
                    "expected a mapping with lo, hi, n_sets, kind", key=f"controller.fuzzy.universes.{name}"
                )
            unknown = set(over) - set(base)
            if unknown:
                raise ConfigError(
                    f"unknown key {sorted(unknown)[0]!r}; expected lo, hi, n_sets, kind",
                    key=f"controller.fuzzy.universes.{name}",
                )
            base.update(_plain(over))
            universes[name] = base
    for name in given:
        if name not in universes:
            raise ConfigError(
                "universe given for an input no fuzzy system uses", key=f"controller.fuzzy.universes.{name}"
            )
    for i, z in enumerate(inputs):
        for name in z:
            signal_getter(name, info, allow_u=range(i + 1, info.p) if allow_u else ())
    for name in universes:
        build_basis([name], universes)  # validates lo < hi, n_sets, kind
    return {"inputs": [list(z) for z in inputs], "universe": universe, "universes": universes}


def _plain(section: Any) -> dict[str, Any]:
    return section.to_dict() if isinstance(section, Section) else dict(section)


_BASES: dict[tuple[Any, ...], FuzzyBasis] = {}  # read-only bases by their inputs (a sweep's runs share them)


def build_basis(names: Sequence[str], universes: Mapping[str, Mapping[str, Any]]) -> FuzzyBasis:
    """The FuzzyBasis of one fuzzy system from its input names and their universes (built once per distinct
    universes in a process: a basis is never changed after it is built, its users copy what they keep)."""
    try:
        tag = tuple((n, float(universes[n]["lo"]), float(universes[n]["hi"]), int(universes[n]["n_sets"]),
                     str(universes[n]["kind"])) for n in names)  # fmt: skip
    except (KeyError, TypeError, ValueError):
        return _build_basis(names, universes)
    if tag not in _BASES:
        if len(_BASES) >= 256:
            _BASES.clear()
        _BASES[tag] = _build_basis(names, universes)
    return _BASES[tag]


def _build_basis(names: Sequence[str], universes: Mapping[str, Mapping[str, Any]]) -> FuzzyBasis:
    us = []
    for name in names:
        u = universes[name]
        iu = InputUniverse(lo=float(u["lo"]), hi=float(u["hi"]), n_sets=int(u["n_sets"]), kind=str(u["kind"]))
        iu.validate(f"controller.fuzzy.universes.{name}")
        us.append(iu)
    return FuzzyBasis(us)
