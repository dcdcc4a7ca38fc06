"""Controller 2, the indirect fuzzy adaptive controller with known signs D (eq. 63, Section 4.2).

Lemma 2 (eq. 57) writes G = Gs·D·T; the upper-triangular T makes α_i of eq. 60 depend on
u_{i+1}..u_p only (eq. 61), so the controls are computed in the order u_p, u_{p-1}, ..., u_1
("algebraic loop free sequential synthesis"), each fuzzy system z̄_i fed the final u_j, j > i.

The pieces shared with controller 3 (eq. 67) live here as pure functions: the default inputs
z̄_i (:func:`default_zbar`) and the sequential synthesis (:func:`sequential_synthesis`).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np

from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.controllers.controller import Observation, PlantInfo, register_controller
from fuzzy_mujoco.controllers.fuzzy_terms import FUZZY_CONSTRAINTS, FUZZY_DEFAULTS, FuzzyPIController, Vec, resolve_fuzzy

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


def sequential_synthesis(
    p: int,
    term: Callable[[int, np.ndarray], float],
    gains: Sequence[float],
    on_skip: Callable[[int], None] | None = None,
) -> tuple[np.ndarray, np.ndarray]:
    """The algebraic-loop-free order of eq. 61: u_p first, then u_{p-1}, ..., u_1.

    Parameters
    ----------
    p
        Number of inputs.
    term
        ``term(i, u) -> B_i``, the bracket of eq. 63 / 67 for output i (0-based). ``u`` holds the final
        u_{i+1}..u_p (0-based entries i+1..p-1); entries 0..i are nan and must not be read.
    gains
        Per-output factor c_i with u_i = c_i·B_i: d_ii for eq. 63, ±N(ζ) for eq. 67 / 70.
    on_skip
        Called with i when ``term`` is skipped (see below), e.g. to mark output i's step as unevaluated.

    Returns
    -------
    u : np.ndarray
        (p,) the controls.
    B : np.ndarray
        (p,) the brackets B_i. If one of u_{i+1}..u_p is non-finite, ``term(i, ·)`` is not called and
        B_i = u_i = nan, so a diverging run yields a non-finite u instead of an exception.
    """
    u = np.full(p, np.nan)
    B = np.full(p, np.nan)
    for i in range(p - 1, -1, -1):
        if all(math.isfinite(v) for v in u[i + 1:]):
            B[i] = term(i, u)
            u[i] = gains[i] * B[i]
        elif on_skip is not None:
            on_skip(i)
    return u, B


def mark_unevaluated(ctrl: FuzzyPIController, i: int) -> None:
    """Fuzzy system i was skipped this step (a u_j of z̄_i is non-finite): its İ_i and ‖θ_i‖ become nan.

    Keeps the step's scratch honest: :meth:`FuzzyPIController.advance` would otherwise reuse the
    previous step's İ_i. The runner stops at the non-finite u before calling ``advance``.
    """
    ctrl._dI[i] = np.full_like(ctrl._dI[i], np.nan)
    ctrl._theta_norm[i] = np.nan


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
        "adaptation": {"gamma0": Vec(gamma0), "gamma1": Vec(gamma1), "sigma": Vec(sigma), "theta0": 0.0},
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
        **gain_defaults(paper.EX1_C2_GAMMA0, paper.EX1_C2_GAMMA1, paper.EX1_C2_SIGMA,
                        paper.EX1_C2_LAMBDA, paper.EX1_C2_K1, paper.EX1_C2_K0),
        "D": Vec(1.0),
        "zbar": "paper",
    }
    CONSTRAINTS = {**FUZZY_CONSTRAINTS, "zbar": ZBAR_MODES}

    def __init__(self, cfg, info):
        self.D = np.asarray(check_signs(cfg["D"]), float)
        super().__init__(cfg, info)

    @classmethod
    def resolve(cls, cfg, info: PlantInfo):
        cfg["D"] = check_signs(cfg["D"])
        return resolve_fuzzy(cfg, default_zbar(info, cfg["zbar"]), info, allow_u=True)

    def torque(self, obs: Observation) -> np.ndarray:
        robust = self._robust_terms(obs.S)
        u, _ = sequential_synthesis(
            self.info.p, lambda i, u: self._fuzzy_step(i, obs, u) + robust[i], self.D,
            lambda i: mark_unevaluated(self, i),
        )
        return u
