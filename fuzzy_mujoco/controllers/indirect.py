"""Controller 2, the indirect fuzzy adaptive controller with known signs D (eq. 63, Section 4.2).

Lemma 2 (eq. 57) writes G = Gs·D·T; the upper-triangular T makes α_i of eq. 60 depend on
u_{i+1}..u_p only (eq. 61), so the controls are computed in the order u_p, u_{p-1}, ..., u_1
("algebraic loop free sequential synthesis"), each fuzzy system z̄_i fed the final u_j, j > i.

The pieces shared with controller 3 (eq. 67) live here: the default inputs z̄_i (:func:`default_zbar`)
and the sequential synthesis (:func:`sequential_synthesis`, a compiled helper of the torque stages).
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any, Sequence

import numpy as np

from fuzzy_mujoco.controllers.controller import ControllerStages, PlantInfo, register_controller
from fuzzy_mujoco.controllers.fuzzy_terms import (
    FUZZY_CONSTRAINTS,
    FUZZY_DEFAULTS,
    FuzzyPIController,
    Vec,
    bracket,
    fuzzy_diagnostics,
    fuzzy_update,
    resolve_fuzzy,
    robust_terms,
    skip_output,
)
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import helper, stage
from fuzzy_mujoco.keys import Section
from fuzzy_mujoco.paper import section5 as paper

ZBAR_MODES = ("paper", "x", "x_E")
"""Default fuzzy inputs z̄_i when ``controller.fuzzy.inputs`` is null (see :func:`default_zbar`)."""


def default_zbar(info: PlantInfo, mode: str) -> list[list[str]]:
    """Default input names of the p fuzzy systems θ_iᵀψ_i(z̄_i) of eq. 62.

    Parameters
    ----------
    info
        Plant shape (state names, p, relative degrees).
    mode
        ``"paper"``: z̄_i = [x, u_{i+1}, ..., u_p], Section 5.1(b) (eq. 61 also lists S, which the
        simulations of Section 5 drop); ``"x"``: z̄_i = x (Remark 5, and Remark 6(b)'s cheap choice);
        ``"x_E"``: z̄_i = [x, E] (Remark 5), E = (e_i, ė_i) of every output (ė_i only when r_i >= 2).

    Returns
    -------
    list of list of str
        ``inputs[i]`` names z̄_{i+1}; for the arm and ``"paper"``:
        ``[["q1", "qd1", "q2", "qd2", "u2"], ["q1", "qd1", "q2", "qd2"]]``.

    Raises
    ------
    ConfigError
        With key ``controller.zbar`` for an unknown mode.
    """
    x = list(info.state_names)
    if mode == "paper":
        return [x + [f"u{j + 1}" for j in range(i + 1, info.p)] for i in range(info.p)]
    if mode == "x":
        return [list(x) for _ in range(info.p)]
    if mode == "x_E":
        E = []
        for i, r in enumerate(info.degrees):
            E += [f"e{i + 1}", f"ed{i + 1}"] if r >= 2 else [f"e{i + 1}"]
        return [x + E for _ in range(info.p)]
    raise ConfigError(f"expected one of {', '.join(ZBAR_MODES)}, got {mode!r}", key="controller.zbar")


@helper
def sequential_synthesis(term, skip, cp, cs, sig, u, B, gain):
    """The algebraic-loop-free order of eq. 61: u_p first, then u_{p-1}, ..., u_1; u_i = gain_i·B_i.

    ``term(i, cp, cs, sig)`` is B_i, the bracket of eq. 63 / 67 for output i (0-based); it may read the
    final u_{i+1}..u_p from the u slots of ``sig`` (z̄_i of eq. 61), which this function fills as it goes.
    ``gain`` is d_ii for eq. 63 and ±N(ζ) for eq. 67 / 70. If one of u_{i+1}..u_p is non-finite, ``term`` is
    not called for i: ``skip(i, cp, cs)`` is, and B_i = u_i = nan, so a diverging run yields a non-finite u
    instead of an exception.
    """
    p = u.shape[0]
    u_off = cp.u_off
    later_ok = True
    for i in range(p - 1, -1, -1):
        if later_ok:
            B[i] = term(i, cp, cs, sig)
            u[i] = gain[i] * B[i]
        else:
            B[i] = math.nan
            u[i] = math.nan
            skip(i, cp, cs)
        sig[u_off + i] = u[i]
        if not math.isfinite(u[i]):
            later_ok = False


IndirectParams = namedtuple("IndirectParams", "fz D")
IndirectParams.__doc__ = (
    """Parameters of :func:`indirect_torque`: the shared ``fz`` (FuzzyParams) and D (p,), d_ii = ±1."""
)


@stage
def indirect_torque(cp, cs, t, sig, u, diag):
    """u = D[θᵀψ(z̄) + K1 S + K0 Sign(S)]  (eq. 63), synthesised u_p first (eq. 61)."""
    robust_terms(cp.fz, cs, sig)
    sequential_synthesis(bracket, skip_output, cp.fz, cs, sig, u, cs.B, cp.D)
    fuzzy_diagnostics(cp.fz, cs, diag)


@stage
def indirect_advance(cp, cs, sig, dt):
    """One update of the shared state (:func:`~fuzzy_mujoco.controllers.fuzzy_terms.fuzzy_update`)."""
    fuzzy_update(cp.fz, cs, sig, dt)


def check_signs(D: Sequence[float]) -> list[float]:
    """The diagonal of D in eq. 63 as floats ±1.0.

    Raises
    ------
    ConfigError
        With key ``controller.D`` if an entry is not 1 or -1.
    """
    bad = [d for d in D if d not in (1.0, -1.0)]
    if bad:
        raise ConfigError(
            f"expected every entry 1 or -1 (d_ii = sign of Δ_i/Δ_(i-1), Lemma 2, eq. 57), got {list(D)!r}",
            key="controller.D",
        )
    return [float(d) for d in D]


def gain_defaults(gamma0: float, gamma1: float, sigma: float, lam: float, k1: float, k0: float) -> dict[str, Any]:
    """FUZZY_DEFAULTS with the printed design constants of one controller of Section 5.1."""
    return {
        **FUZZY_DEFAULTS,
        "lambda": Vec(lam),
        "k1": Vec(k1),
        "k0": Vec(k0),
        "adaptation": {
            **FUZZY_DEFAULTS["adaptation"],
            "gamma0": Vec(gamma0),
            "gamma1": Vec(gamma1),
            "sigma": Vec(sigma),
        },
    }


@register_controller
class IndirectController(FuzzyPIController):
    """u = D[θᵀψ(z̄) + K1 S + K0 Sign(S)]  (eq. 63), synthesised u_p first (eq. 61).

    θ_iᵀψ_i(z̄_i) estimates α_i of eq. 60; D = diag(d_ii), d_ii = ±1, the known signs of Lemma 2
    (Assumption 2(a); ``controller.D``, default I, right for the arm and the academic plant).
    G need not be symmetric. Defaults: Section 5.1(b), which prints controller 1's numbers.

    Config keys beyond the shared fuzzy ones: ``D`` (per output, each 1 or -1) and ``zbar``
    (``paper`` | ``x`` | ``x_E``, the default inputs when ``fuzzy.inputs`` is null).
    """

    name = "indirect"
    allow_u = True
    DEFAULTS = {
        **gain_defaults(
            paper.EX1_C2_GAMMA0,
            paper.EX1_C2_GAMMA1,
            paper.EX1_C2_SIGMA,
            paper.EX1_C2_LAMBDA,
            paper.EX1_C2_K1,
            paper.EX1_C2_K0,
        ),
        "D": Vec(1.0),
        "zbar": "paper",
    }
    CONSTRAINTS = {**FUZZY_CONSTRAINTS, "zbar": ZBAR_MODES}

    TORQUE = indirect_torque

    @classmethod
    def resolve(cls, cfg, info: PlantInfo):
        sec = Section(cfg, cls.DEFAULTS)
        resolved = resolve_fuzzy(sec.fuzzy, default_zbar(info, sec.zbar), info, allow_u=True)
        return {**cfg, "D": check_signs(sec.D.tolist()), "fuzzy": resolved}

    def build(self) -> ControllerStages:
        st = super().build()
        return st._replace(advance=indirect_advance, params=IndirectParams(st.params, np.array(self.section.D)))
