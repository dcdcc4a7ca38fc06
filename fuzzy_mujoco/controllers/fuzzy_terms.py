"""Shared machinery of the fuzzy controllers: named fuzzy inputs, θ_i state, the PI update.

Each output i owns one fuzzy system θ_iᵀψ_i(z_i) (eq. 34 / 62). Its inputs z_i are named
signals: a state name (``q1``, ``qd1``, ... for the arm; ``x1``..``xr`` for any plant),
``e1``, ``ed1`` (ė1), ``S1``, ``v1``, ``yd1`` and, for the indirect schemes, ``u2``..``up``
(eq. 61). The PI state is the integral I_i; θ_i is derived (Remark 3, :mod:`fuzzy_mujoco.paper.adaptation_law`).

The stages shared by controllers 1-3 live here: the robust terms (eq. 39), one fuzzy system's output, the
diagnostics and the update of the adaptive state (the PI law, Remark 9(b)'s k0).
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any

import numpy as np

from fuzzy_mujoco.controllers.controller import Controller, ControllerStages
from fuzzy_mujoco.controllers.fuzzy_inputs import (  # noqa: F401  (re-exported: the fuzzy controllers import them here)
    FUZZY_FORMS,
    build_basis,
    resolve_fuzzy,
    signal_getter,
)
from fuzzy_mujoco.jit import helper, interpreted, stage
from fuzzy_mujoco.keys import MapOf, Vec  # the markers of plugin keys; Vec is re-exported
from fuzzy_mujoco.paper import section5 as paper
from fuzzy_mujoco.paper.adaptation_law import (
    ST_Q,
    ST_QMAX,
    ST_SCALE,
    ST_SIZE,
    PIParams,
    PIState,
    exact_q,
    pi_advance,
    pi_eval,
    pi_start_whole,
)
from fuzzy_mujoco.paper.fuzzy_basis import MEMBERSHIP_KINDS, active_rules
from fuzzy_mujoco.paper.robust_terms import ROBUST_KINDS, robust_value
from fuzzy_mujoco.paper.section5 import N_SETS, STATE_UNIVERSE

FUZZY_DEFAULTS: dict[str, Any] = {
    "lambda": Vec(paper.EX1_C1_LAMBDA),  # λ_i of eq. 5
    "k1": Vec(paper.EX1_C1_K1),  # k1i of eq. 39
    "k0": Vec(paper.EX1_C1_K0),  # k0i of eq. 39
    "robust": {"type": "sign", "k": 10.0, "eps": 0.01},  # Remark 9(a)
    "k0_adaptive": {"enabled": False, "gamma2": Vec(1.0)},  # Remark 9(b): k̇0i = γ2i |S_i|
    "adaptation": {
        "gamma0": Vec(paper.EX1_C1_GAMMA0),
        "gamma1": Vec(paper.EX1_C1_GAMMA1),
        "sigma": Vec(paper.EX1_C1_SIGMA),
        "theta0": 0.0,
        "theta0_mode": "integral",
    },
    "fuzzy": {
        "inputs": None,  # None or "full": the controller's default (Section 5.1); "joint": decentralised
        "universe": {"lo": STATE_UNIVERSE[0], "hi": STATE_UNIVERSE[1], "n_sets": N_SETS, "kind": "triangular"},
        "universes": MapOf("universe"),  # per input name, overriding ``universe``
    },
}

THETA0_MODES = ("integral", "whole")
"""Values of ``controller.adaptation.theta0_mode``: what "θ(0) = θ0" sets (see :func:`fuzzy_term`)."""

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
    "adaptation.theta0_mode": THETA0_MODES,
    "fuzzy.universe.n_sets": "int>=2",
    "fuzzy.universe.kind": ("triangular", "gaussian"),
}


FUZZY_DOCS: dict[str, str] = {
    "fuzzy.inputs": (
        "`full` (or null): the controller's default inputs (Section 5.1: every state, for controllers 2-3 also "
        "u_{i+1..p}; n_sets^(2p) rules or more per output); `joint`: output i reads only its own q_i, q̇_i "
        "(decentralised, outside the paper's analysis: docs/mjcf.md); or one list of input names per output "
        "(state names, `e1`, `ed1`, `S1`, `v1`, `yd1`, for the indirect schemes `u2..up`)"
    ),
    "adaptation.theta0": "initial value of every entry of θ: of its integral part (`theta0_mode: integral`) or "
    "of the whole θ (`whole`)",
    "adaptation.theta0_mode": (
        "`integral`: I(0) = θ0, so θ(0) = θ0 + γ1 S(0)ψ(0) when S(0) ≠ 0 (Remark 3's "
        "form, the default); `whole`: θ(0) = θ0, i.e. I(0) = θ0(1 + γ1σ\\|S(0)\\|) − "
        "γ1 S(0)ψ(0)"
    ),
}
"""One-line docs of the shared keys that the schema's built-in table does not carry."""
FUZZY_UNITS: dict[str, str] = {}


FuzzyParams = namedtuple(
    "FuzzyParams",
    "pi fz_in centres k1 gamma2 k0_adaptive robust robust_k robust_eps s_off u_off theta0 theta0_whole",
)
"""Constants shared by controllers 1-3: the PI law's, the fuzzy inputs' rows and centres, the robust terms
of eq. 39, Remark 9(b)'s k0 law, the offsets of S_1 and u_1 in the signals, θ0 and its mode. What one
controller alone uses lives in its own module (D: :mod:`~fuzzy_mujoco.controllers.indirect`; ζ:
:mod:`~fuzzy_mujoco.controllers.nussbaum`), in a named tuple that holds these as ``fz``."""
FuzzyState = namedtuple("FuzzyState", "pi k0 thn B rob gain first")
"""Adaptive state and scratch: PI state, k0 (p,), ‖θ_i‖, brackets B_i, robust terms, per-output gains of
eq. 63 / 67, ``first`` (1,): 1 until the first controller update."""


@helper
def robust_terms(cp, cs, sig):
    """K1 S + K0 Sign(S) of eq. 39 (or a Remark 9(a) replacement of Sign), per output, into ``cs.rob``."""
    for i in range(cs.rob.shape[0]):
        S = sig[cp.s_off + i]
        cs.rob[i] = cp.k1[i] * S + cs.k0[i] * robust_value(cp.robust, S, cp.robust_k, cp.robust_eps)


@helper
def fuzzy_term(i, cp, cs, sig):
    """θ_iᵀψ_i(z_i) (eq. 22 with the PI law's θ_i); stores ‖θ_i‖ in ``cs.thn``.

    With ``theta0_mode: whole``, before the first update I_i(0) is set so that the whole θ_i(0) = θ0
    (:func:`fuzzy_mujoco.paper.adaptation_law.pi_start_whole`; idempotent, so ``torque`` stays repeatable).
    """
    cs.pi.cnt_a[i] = active_rules(i, sig, cp.pi.fz_sys, cp.fz_in, cp.centres, cs.pi.idx, cs.pi.val)
    if cp.theta0_whole and cs.first[0] != 0:
        pi_start_whole(i, sig[cp.s_off + i], cp.theta0, cp.pi, cs.pi)
    out, cs.thn[i] = pi_eval(i, sig[cp.s_off + i], cp.pi, cs.pi)
    return out


@helper
def bracket(i, cp, cs, sig):
    """B_i = θ_iᵀψ_i(z̄_i) + k1i S_i + k0i Sign(S_i), the bracket of eq. 63 / 67."""
    return fuzzy_term(i, cp, cs, sig) + cs.rob[i]


@helper
def skip_output(i, cp, cs):
    """Output i was not evaluated this step (a u_j of z̄_i is non-finite): ‖θ_i‖ is unknown."""
    cs.thn[i] = math.nan


@helper
def fuzzy_diagnostics(cp, cs, diag):
    """diag = [‖θ_i‖ (p) | k0 (p) if it adapts]; returns the next free index (a controller's own follow)."""
    p = cs.thn.shape[0]
    for i in range(p):
        diag[i] = cs.thn[i]
    if not cp.k0_adaptive:
        return p
    for i in range(p):
        diag[p + i] = cs.k0[i]
    return 2 * p


@helper
def fuzzy_update(cp, cs, sig, dt):
    """One update of the shared state: each I_i by the PI law, k0 by Remark 9(b) (k̇0i = γ2i |S_i|)."""
    p = cs.thn.shape[0]
    for i in range(p):
        pi_advance(i, dt, cp.pi, cs.pi)
    cs.first[0] = 0
    if cp.k0_adaptive:
        for i in range(p):
            cs.k0[i] = cs.k0[i] + dt * cp.gamma2[i] * abs(sig[cp.s_off + i])


@stage
def fuzzy_advance(cp, cs, sig, dt):
    """The ``advance`` stage of controller 1 (:func:`fuzzy_update`; controllers 2-3 wrap the params)."""
    fuzzy_update(cp, cs, sig, dt)


_FILLS: dict[tuple[str, int], tuple[Any, Any]] = {}
_DERIVED: dict[tuple[Any, ...], tuple[Any, ...]] = {}
"""A fuzzy controller's bases, input sources and params (a copy never handed out) per (class, allow_u, info,
id of its typed section), with that section, for :meth:`FuzzyPIController.__init__` to copy from."""


def own_arrays(value: tuple) -> Any:
    """The named tuple ``value`` with every numpy array in it copied, through nested named tuples (a params
    tuple of one's own)."""
    out = []
    for v in value:
        if isinstance(v, np.ndarray):
            v = v.copy()
        elif isinstance(v, tuple) and hasattr(v, "_fields"):
            v = own_arrays(v)
        out.append(v)
    return type(value)(*out)


def constant_fill(theta0: float, n: int) -> tuple[Any, Any]:
    """(Q, ‖I‖) of I = J = n entries θ0, scale 1: Q by :func:`exact_q` interpreted (the loop's own sum, as
    :meth:`FuzzyPIController._set_integral` computes it) and ‖I‖ by ``np.linalg.norm``, each computed once
    per process for each (θ0's exact bits, n); a NaN θ0 is computed each time."""
    key = (float(theta0).hex(), int(n))
    hit = _FILLS.get(key)
    if hit is None:
        J = np.full(n, theta0)
        hit = (interpreted(exact_q)(0, J, np.array([[0, 0, 0, n]], np.int64)), np.linalg.norm(1.0 * J))
        if theta0 == theta0:
            if len(_FILLS) >= 256:
                _FILLS.clear()
            _FILLS[key] = hit
    return hit


class _Integrals(list):
    """The list :attr:`FuzzyPIController.integrals` returns: ``ctrl.integrals[i] = I`` writes I_i back."""

    def __init__(self, owner: FuzzyPIController, values: list[np.ndarray]):
        super().__init__(values)
        self._owner = owner

    def __setitem__(self, i, value):  # type: ignore[override]
        super().__setitem__(i, value)
        self._owner._set_integral(i, value)


class FuzzyPIController(Controller):
    """Shared shell of controllers 1-3: p fuzzy systems adapted by the PI law.

    Subclasses set ``TORQUE`` (their torque stage) and, for controllers 2-3, ``allow_u``; the adaptive state
    (``integrals``, ``k0``; controller 3 adds ``zeta``) lives in numpy arrays that the chain updates in place.
    """

    DEFAULTS = FUZZY_DEFAULTS
    CONSTRAINTS = FUZZY_CONSTRAINTS
    DOCS = FUZZY_DOCS
    UNITS = FUZZY_UNITS
    allow_u: bool = False  # whether z_i may contain u_{i+1}..u_p (eq. 61)
    TORQUE: Any = None

    def __init__(self, cfg, info):
        super().__init__(cfg, info)
        p, sec = info.p, self.section
        a = sec.adaptation
        self.k0_init = np.array(sec.k0)
        self.theta0 = float(a.theta0)
        self.theta0_whole = a.theta0_mode == "whole"
        # what follows depends only on (class, allow_u, info, section): a sweep's runs of one section share it
        key = (type(self), bool(self.allow_u), info, id(sec))
        kept = _DERIVED.get(key) if type(self)._params is FuzzyPIController._params else None
        if kept is not None and kept[0] is sec:  # the very section object (held by the entry: its id is not reused)
            _, bases, sources, params = kept
            self.bases, self.sources = list(bases), [list(z) for z in sources]
            self.params = own_arrays(params)
            self.gains = self.params.pi.gains
            self.state = self._state(info)
            self.reset()
            return
        fz = sec.fuzzy
        self.bases = [build_basis(z, fz.universes) for z in fz.inputs]
        self.sources = [
            [signal_getter(n, info, allow_u=range(i + 1, p) if self.allow_u else ()) for n in z]
            for i, z in enumerate(fz.inputs)
        ]
        self.gains = np.array([(a.gamma0[i], a.gamma1[i], a.sigma[i]) for i in range(p)], float)
        self.params = self._params(info)
        if type(self)._params is FuzzyPIController._params:
            if len(_DERIVED) >= 64:
                _DERIVED.clear()
            kept_sources = tuple(tuple(z) for z in self.sources)
            _DERIVED[key] = (sec, tuple(self.bases), kept_sources, own_arrays(self.params))
        self.state = self._state(info)
        self.reset()

    def _params(self, info) -> FuzzyParams:
        rows: list[Any] = []
        cents: list[Any] = []
        sys_rows: list[Any] = []
        off = 0
        for i, b in enumerate(self.bases):
            sys_rows.append((len(rows), b.n_inputs, off, b.n_rules))
            for (src, j), u, c in zip(self.sources[i], b.universes, b.input_centres):
                rows.append((info.signal_index(src, j), u.n_sets, MEMBERSHIP_KINDS.index(u.kind)))
                cents.append(c)
            off += b.n_rules
        centres = np.zeros((len(rows), max(r[1] for r in rows)))
        for j, c in enumerate(cents):
            centres[j, : len(c)] = c
        sec = self.section
        r, k0a = sec.robust, sec.k0_adaptive
        return FuzzyParams(
            PIParams(np.array(sys_rows, np.int64).reshape(-1, 4), self.gains),
            np.array(rows, np.int64).reshape(-1, 3),
            centres,
            np.array(sec.k1),
            np.array(k0a.gamma2),
            bool(k0a.enabled),
            ROBUST_KINDS.index(r.type),
            float(r.k),
            float(r.eps),
            info.signal_index("S", 0),
            info.signal_index("u", 0),
            self.theta0,
            self.theta0_whole,
        )

    def _state(self, info) -> FuzzyState:
        p = info.p
        width = max(math.prod(2 if u.kind == "triangular" else u.n_sets for u in b.universes) for b in self.bases)
        n = sum(b.n_rules for b in self.bases)
        pi = PIState(
            np.zeros(n),
            np.zeros((p, ST_SIZE)),
            np.zeros(p, np.int64),
            np.zeros((p, width), np.int64),
            np.zeros((p, width)),
            np.zeros((p, width)),
            np.zeros((p, width)),
            np.zeros(p, np.int64),
        )
        return FuzzyState(pi, np.zeros(p), np.zeros(p), np.zeros(p), np.zeros(p), np.zeros(p), np.ones(1, np.int64))

    def reset(self) -> None:
        """I(0) = θ0 (θ(0) = θ0 when S(0)ψ is 0; with ``theta0_mode: whole`` the first update resets I so that
        θ(0) = θ0 exactly) and k0 at its initial value."""
        pi, st = self.state.pi, self.state
        for i, (_, _, o, n) in enumerate(self.params.pi.fz_sys.tolist()):
            # what ``self.integrals[i] = np.full(n, θ0)`` writes, and ‖I_i‖, from a fill computed once
            q, norm = constant_fill(self.theta0, n)
            pi.J[o : o + n] = self.theta0
            pi.st[i, ST_SCALE] = 1.0
            pi.st[i, ST_Q] = pi.st[i, ST_QMAX] = q
            pi.cnt_q[i] = 0
            st.thn[i] = norm
        st.first[0] = 1
        st.k0[:] = self.k0_init

    @property
    def integrals(self) -> list[np.ndarray]:
        """I_i of every fuzzy system (values I = s·J; assigning an entry or the list writes them back)."""
        pi, fz_sys = self.state.pi, self.params.pi.fz_sys
        return _Integrals(self, [pi.st[i, ST_SCALE] * pi.J[o : o + n] for i, (_, _, o, n) in enumerate(fz_sys)])

    @integrals.setter
    def integrals(self, values: list[np.ndarray]) -> None:
        for i in range(len(self.params.pi.fz_sys)):
            self._set_integral(i, values[i])

    def _set_integral(self, i: int, value: np.ndarray) -> None:
        pi, fz_sys = self.state.pi, self.params.pi.fz_sys
        o, n = int(fz_sys[i, 2]), int(fz_sys[i, 3])
        pi.J[o : o + n] = np.asarray(value, float).reshape(n)
        pi.st[i, ST_SCALE] = 1.0
        # Q = ‖J_i‖² by the loop's own sum, interpreted (no compiled code to load before the run starts)
        pi.st[i, ST_Q] = pi.st[i, ST_QMAX] = interpreted(exact_q)(i, pi.J, fz_sys)
        pi.cnt_q[i] = 0

    @property
    def k0(self) -> np.ndarray:
        return self.state.k0.copy()

    @k0.setter
    def k0(self, value) -> None:
        self.state.k0[:] = value

    def _diagnostics(self) -> tuple[tuple[str, tuple[int, ...]], ...]:
        p = self.info.p
        out: list[tuple[str, tuple[int, ...]]] = [("theta_norm", (p,))]
        if self.params.k0_adaptive:
            out.append(("k0", (p,)))
        return tuple(out)

    def build(self) -> ControllerStages:
        """The stages over :class:`FuzzyParams` / :class:`FuzzyState` (controller 1's; 2 and 3 wrap them)."""
        return ControllerStages(type(self).TORQUE, fuzzy_advance, self.params, self.state, self._diagnostics())
