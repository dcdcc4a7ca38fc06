"""Shared machinery of the fuzzy controllers: named fuzzy inputs, θ_i state, the PI update.

Each output i owns one fuzzy system θ_iᵀψ_i(z_i) (eq. 34 / 62). Its inputs z_i are named
signals: a state name (``q1``, ``qd1``, ... for the arm; ``x1``..``xr`` for any plant),
``e1``, ``ed1`` (ė1), ``S1``, ``v1``, ``yd1`` and, for the indirect schemes, ``u2``..``up``
(eq. 61). The PI state of eq. 42 is the integral I_i; θ_i is derived (Remark 3).
"""

from __future__ import annotations

import re
from typing import Any, Sequence

import numpy as np

from fuzzy_mujoco.paper.adaptation_law import PIGains, pi_integrand, pi_theta
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.paper.fuzzy_basis import FuzzyBasis, InputUniverse
from fuzzy_mujoco.paper.section5 import N_SETS, STATE_UNIVERSE, U_UNIVERSE
from fuzzy_mujoco.paper.robust_terms import ROBUST_KINDS, robust_function
from fuzzy_mujoco.controllers.controller import Controller, Observation, PlantInfo
from fuzzy_mujoco.config.schema import Vec  # noqa: F401  (the marker lives with the schema; re-exported)

_OBS_SIGNALS = {"e": "e", "ed": "e_dot", "S": "S", "v": "v", "yd": "yd"}
_NAME = re.compile(r"^(e|ed|S|v|yd|u|x)([1-9][0-9]*)$")


FUZZY_DEFAULTS: dict[str, Any] = {
    "lambda": Vec(2.0),  # λ_i of eq. 5
    "k1": Vec(0.2),  # k1i of eq. 39
    "k0": Vec(0.2),  # k0i of eq. 39
    "robust": {"type": "sign", "k": 10.0, "eps": 0.01},  # Remark 9(a)
    "k0_adaptive": {"enabled": False, "gamma2": Vec(1.0)},  # Remark 9(b): k̇0i = γ2i |S_i|
    "adaptation": {"gamma0": Vec(500.0), "gamma1": Vec(500.0), "sigma": Vec(0.005), "theta0": 0.0},
    "fuzzy": {
        "inputs": None,  # None: the controller's default (Section 5.1)
        "universe": {"lo": STATE_UNIVERSE[0], "hi": STATE_UNIVERSE[1], "n_sets": N_SETS, "kind": "triangular"},
        "universes": {},  # per input name, overriding ``universe``
    },
}

FUZZY_CONSTRAINTS: dict[str, Any] = {
    "lambda": "positive",
    "k1": "nonnegative",
    "k0": "nonnegative",
    "robust.type": ROBUST_KINDS,
    "robust.k": "positive",
    "robust.eps": "positive",
    "k0_adaptive.gamma2": "nonnegative",
    "adaptation.gamma0": "nonnegative",
    "adaptation.gamma1": "nonnegative",
    "adaptation.sigma": "nonnegative",
    "fuzzy.universe.n_sets": "int>=2",
    "fuzzy.universe.kind": ("triangular", "gaussian"),
}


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
    cfg: dict[str, Any], default_inputs: list[list[str]], info: PlantInfo, allow_u: bool = False
) -> dict[str, Any]:
    """Make ``fuzzy.inputs`` and the universe of every used input explicit, and check them.

    ``allow_u``: z_i may contain u_{i+1}..u_p (the sequential synthesis of eq. 61).
    """
    fz = cfg["fuzzy"]
    inputs = fz["inputs"] if fz["inputs"] is not None else default_inputs
    if not isinstance(inputs, list) or not all(isinstance(z, list) and z for z in inputs):
        raise ConfigError("expected a list of non-empty lists of input names", key="controller.fuzzy.inputs")
    if len(inputs) != len(default_inputs):
        raise ConfigError(
            f"expected one input list per output ({len(default_inputs)}), got {len(inputs)}",
            key="controller.fuzzy.inputs",
        )
    universes = {}
    for z in inputs:
        for name in z:
            if not isinstance(name, str):
                raise ConfigError(f"input names must be strings, got {name!r}", key="controller.fuzzy.inputs")
            base = dict(fz["universe"])
            if name.startswith("u") and name[1:].isdigit():
                base.update(lo=U_UNIVERSE[0], hi=U_UNIVERSE[1])  # Section 5.1(b): u2 on [-25, 25]
            over = fz["universes"].get(name, {})
            if not isinstance(over, dict):
                raise ConfigError("expected a mapping with lo, hi, n_sets, kind", key=f"controller.fuzzy.universes.{name}")
            unknown = set(over) - set(base)
            if unknown:
                raise ConfigError(
                    f"unknown key {sorted(unknown)[0]!r}; expected lo, hi, n_sets, kind",
                    key=f"controller.fuzzy.universes.{name}",
                )
            base.update(over)
            universes[name] = base
    for name in fz["universes"]:
        if name not in universes:
            raise ConfigError("universe given for an input no fuzzy system uses", key=f"controller.fuzzy.universes.{name}")
    for i, z in enumerate(inputs):
        for name in z:
            signal_getter(name, info, allow_u=range(i + 1, info.p) if allow_u else ())
    for name in universes:
        build_basis([name], universes)  # validates lo < hi, n_sets, kind
    cfg["fuzzy"] = {"inputs": inputs, "universe": fz["universe"], "universes": universes}
    return cfg


def build_basis(names: Sequence[str], universes: dict[str, dict[str, Any]]) -> FuzzyBasis:
    """The FuzzyBasis of one fuzzy system from its input names and their universes."""
    us = []
    for name in names:
        u = universes[name]
        iu = InputUniverse(lo=float(u["lo"]), hi=float(u["hi"]), n_sets=int(u["n_sets"]), kind=str(u["kind"]))
        iu.validate(f"controller.fuzzy.universes.{name}")
        us.append(iu)
    return FuzzyBasis(us)


class FuzzyPIController(Controller):
    """Shared shell of controllers 1-3: p fuzzy systems adapted by the PI law of eq. 42.

    Subclasses implement :meth:`torque` using :meth:`_fuzzy_step`, which evaluates
    θ_iᵀψ_i(z_i) and stores the step's İ_i for :meth:`advance`.
    """

    DEFAULTS = FUZZY_DEFAULTS
    CONSTRAINTS = FUZZY_CONSTRAINTS
    allow_u: bool = False  # whether z_i may contain u_{i+1}..u_p (eq. 61)

    def __init__(self, cfg, info):
        super().__init__(cfg, info)
        p = info.p
        fz = cfg["fuzzy"]
        self.bases = [build_basis(z, fz["universes"]) for z in fz["inputs"]]
        self.sources = [
            [signal_getter(n, info, allow_u=range(i + 1, p) if self.allow_u else ()) for n in z]
            for i, z in enumerate(fz["inputs"])
        ]
        a = cfg["adaptation"]
        self.gains = [PIGains(a["gamma0"][i], a["gamma1"][i], a["sigma"][i]) for i in range(p)]
        self.k1 = np.asarray(cfg["k1"], float)
        self.k0_init = np.asarray(cfg["k0"], float)
        self.k0_adaptive = bool(cfg["k0_adaptive"]["enabled"])
        self.gamma2 = np.asarray(cfg["k0_adaptive"]["gamma2"], float)
        r = cfg["robust"]
        self.robust = robust_function(r["type"], r["k"], r["eps"])
        self.theta0 = float(a["theta0"])
        self.reset()

    def reset(self) -> None:
        # θ(0) = θ0 with S(0)-independent start: I(0) = θ0 makes θ(0) = θ0 when S(0)ψ is 0.
        self.integrals = [np.full(b.n_rules, self.theta0) for b in self.bases]
        self.k0 = self.k0_init.copy()
        self._dI = [np.zeros(b.n_rules) for b in self.bases]
        self._absS = np.zeros(self.info.p)
        self._theta_norm = np.array([np.linalg.norm(I) for I in self.integrals])

    def _z(self, i: int, obs: Observation, u: np.ndarray | None) -> np.ndarray:
        out = np.empty(len(self.sources[i]))
        for k, (src, j) in enumerate(self.sources[i]):
            out[k] = u[j] if src == "u" else getattr(obs, src)[j]
        return out

    def _fuzzy_step(self, i: int, obs: Observation, u: np.ndarray | None = None) -> float:
        """θ_iᵀψ_i(z_i) for this step; records İ_i (eq. 42) and ‖θ_i‖ for advance/diagnostics."""
        S = float(obs.S[i])
        psi = self.bases[i].psi(self._z(i, obs, u))
        theta = pi_theta(self.integrals[i], S, psi, self.gains[i])
        self._dI[i] = pi_integrand(theta, S, psi, self.gains[i])
        self._absS[i] = abs(S)
        self._theta_norm[i] = float(np.sqrt(theta @ theta))
        return float(theta @ psi)

    def _robust_terms(self, S: np.ndarray) -> np.ndarray:
        """K1 S + K0 Sign(S) (or a Remark 9(a) replacement), per output."""
        return self.k1 * S + self.k0 * np.array([self.robust(float(s)) for s in S])

    def advance(self, dt: float) -> None:
        for i in range(self.info.p):
            self.integrals[i] = self.integrals[i] + dt * self._dI[i]
        if self.k0_adaptive:
            self.k0 = self.k0 + dt * self.gamma2 * self._absS  # Remark 9(b)

    def diagnostics(self):
        out = {"theta_norm": self._theta_norm.copy()}
        if self.k0_adaptive:
            out["k0"] = self.k0.copy()
        return out
