"""A Gymnasium environment over the signal chain: ``fm.make_env(config)`` (the ``gym`` extra).

One ``env.step(action)`` runs one controller update of the chain, ``controller.period`` (one physics
step without one), through the same loop as every run: :func:`fuzzy_mujoco.sim.chain.run_chain`, the only
caller of ``mj_step``, compiled (or interpreted), from step k to k + K. There is no second
implementation of the physics step: the action enters as the chain's controller stage.

- ``action="torque"``: the action is u itself (the chain's controller stage returns it; the config's
  controller is not used);
- ``action="residual"``: u = u_controller + action, with the config's controller (any of them, its
  adaptive state advancing once per update as in a run); the residual stage wraps the controller's own
  compiled ``torque`` and ``advance``.

Either way u then goes through the chain's actuator (``sim.torque_limit``, delay, lag), disturbance and
plant stages. The action space is a Box of p entries in ±``action_limit`` (plant input units; default
``sim.torque_limit`` when set, else 10). The observation is float64, [x (state), y_d, e] at the start of
the next update: x of the plant's ``STATE_LAYOUT``, y_d and e = y_d − y per output. The reward is
−Σ e_i² · K·dt (the squared tracking error of the update's first row, times its length; change it with a
wrapper). An episode ends (``terminated``) when the chain stops the run (divergence, a huge u, a bad
state) and is truncated at ``sim.duration``.
"""

from __future__ import annotations

import math
from collections import namedtuple
from typing import Any, Mapping

import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import stage

try:
    import gymnasium as gym
    from gymnasium import spaces
except ImportError:  # pragma: no cover - the gym extra is optional
    gym = None  # type: ignore[assignment]

ACTIONS = ("torque", "residual")
DEFAULT_ACTION_LIMIT = 10.0

ActionParams = namedtuple("ActionParams", "action")
ResidualParams = namedtuple("ResidualParams", "fn adv params action")
ResidualParams.__doc__ = """The residual stage's parameters: the controller's compiled ``torque`` and
``advance``, its parameters and the action (p,) that the environment writes before each update."""


@stage
def action_torque(cp, cs, t, sig, u, diag):
    """u = the action (the environment's ``torque`` mode)."""
    for i in range(u.shape[0]):
        u[i] = cp.action[i]


@stage
def action_advance(cp, cs, sig, dt):
    """No adaptive state in the ``torque`` mode."""


@stage
def residual_torque(cp, cs, t, sig, u, diag):
    """u = the controller's u + the action (the ``residual`` mode)."""
    cp.fn(cp.params, cs, t, sig, u, diag)
    for i in range(u.shape[0]):
        u[i] += cp.action[i]


@stage
def residual_advance(cp, cs, sig, dt):
    """The controller's own update, once per controller update."""
    cp.adv(cp.params, cs, sig, dt)


def _require_gym() -> None:
    if gym is None:
        raise ConfigError("the Gymnasium environment needs the gym extra: pip install 'fuzzy-mujoco[gym]'")


class FuzzyMujocoEnv(gym.Env if gym is not None else object):  # type: ignore[misc]
    """The chain as a Gymnasium environment (see the module docstring); build it with :func:`make_env`."""

    metadata: dict[str, Any] = {"render_modes": []}

    def __init__(
        self,
        cfg: Any,
        action: str = "torque",
        action_limit: float | None = None,
        engine: str = "compiled",
    ):
        _require_gym()
        if action not in ACTIONS:
            raise ConfigError(f"expected one of {', '.join(ACTIONS)}, got {action!r}", key="action")
        from fuzzy_mujoco.config.plan_builder import build_plan
        from fuzzy_mujoco.sim.experiment import Experiment

        self.plan = plan = build_plan(cfg)  # once: every reset builds its chain from this plan
        self.cfg, self.mode, self.engine = plan.cfg, action, engine
        self._experiment = Experiment
        self.p, nx = plan.info.p, len(plan.info.state_names)
        lim = action_limit if action_limit is not None else (plan.sim.torque_limit or DEFAULT_ACTION_LIMIT)
        lim_arr = np.broadcast_to(np.asarray(lim, float), (self.p,)).copy()
        if not np.all(np.isfinite(lim_arr)) or np.any(lim_arr <= 0):
            raise ConfigError(f"expected a positive finite limit, got {lim!r}", key="action_limit")
        self.action_space = spaces.Box(-lim_arr, lim_arr, dtype=np.float64)
        self._low, self._high = -lim_arr, lim_arr
        self.observation_space = spaces.Box(-np.inf, np.inf, shape=(nx + 2 * self.p,), dtype=np.float64)
        self._dt, self._n_steps = plan.sim.timestep, plan.sim.n_steps
        self._built = False

    # ---- building the chain with the action stage ----------------------------------------------------

    def _build(self) -> None:
        from fuzzy_mujoco.sim import chain as C
        from fuzzy_mujoco.sim.assemble import assemble
        from fuzzy_mujoco.sim.engine import _entry_point

        exp = self._experiment.from_config(self.plan)
        compiled = self.engine == "compiled"
        every = self.plan.sim.period_steps  # K physics steps per update: one env step, one chunk
        asm = assemble(exp, compiled=compiled, chunk=every)
        action = np.zeros(self.p)
        fns: tuple[Any, ...]
        cparams: Any
        if self.mode == "torque":
            fns, cparams = (action_torque, action_advance), ActionParams(action)
        else:  # the controller's own stages (interpreted twins when not compiled) inside the residual stage
            fns = (residual_torque, residual_advance)
            cparams = ResidualParams(asm.chain.torque, asm.chain.advance, asm.params.controller, action)
        if not compiled:
            from fuzzy_mujoco.jit import interpreted

            fns = tuple(interpreted(f) for f in fns)
        chain = asm.chain._replace(torque=fns[0], advance=fns[1])
        params = asm.params._replace(controller=cparams)
        self._loop = C.compiled_loop(chain) if compiled else C.interpreted_loop()
        self._args = (chain, params, asm.state, asm.scratch, asm.buffers)
        self._exp, self._asm, self._action, self._every = exp, asm, action, every
        self._entry = _entry_point
        self._first = True
        # the observation: x through the plant's layout, y_d by the chain's own reference stage (compiled)
        d = exp.plant.data
        src, idx = exp.plant.layout()
        self._qpos_rows, self._qvel_rows = idx[src == 0], idx[src == 1]
        self._pos_of, self._vel_of = np.flatnonzero(src == 0), np.flatnonzero(src == 1)
        self._qpos, self._qvel, self._time = d.qpos, d.qvel, d
        self._yd_of = np.asarray(asm.params.tracker.xoff, np.int64)
        self._yd = np.zeros_like(asm.scratch.yd)
        self._ref = (asm.chain.reference, asm.params.reference)
        self._ref_first = True
        self._x = np.zeros(len(src))
        self._built = True

    # ---- the Gymnasium interface --------------------------------------------------------------------

    def _obs(self) -> np.ndarray:
        x = self._x
        x[self._pos_of] = self._qpos[self._qpos_rows]
        x[self._vel_of] = self._qvel[self._qvel_rows]
        fn, rp = self._ref
        fn(rp, float(self._time.time), self._yd)
        if self._ref_first and self.engine == "compiled":  # later calls skip numba's typing of the params
            self._ref = (self._entry(fn, (rp, 0.0, self._yd)), rp)
            self._ref_first = False
        yd = self._yd[0]
        return np.concatenate([x, yd, yd - x[self._yd_of]])

    def reset(self, *, seed: int | None = None, options: dict | None = None):
        super().reset(seed=seed)
        if not self._built:
            self._build()
        else:  # a fresh plant state and controller state: rebuild the experiment's objects
            self._built = False
            self._build()
        self._k = 0
        return self._obs(), {"t": 0.0}

    def step(self, action):
        act = self._action
        np.minimum(np.maximum(np.asarray(action, float).reshape(self.p), self._low, out=act), self._high, out=act)
        lo = self._k
        hi = lo + self._every if lo + self._every < self._n_steps else self._n_steps
        rows, rc, _ = self._loop(*self._args, lo, hi)
        if self._first and self.engine == "compiled":  # later calls skip numba's typing of the ~70 arrays
            self._loop = self._entry(self._loop, self._args + (lo, hi))
            self._first = False
        self._k = k = int(rows)
        n = k - lo
        buf = self._asm.buffers
        e0 = buf.e[0]
        reward = -float(e0 @ e0) * self._dt * (n if n > 0 else 1) if n > 0 else -1e9
        obs = self._obs()
        terminated = rc != 0 or not math.isfinite(reward) or not math.isfinite(float(obs.sum()))  # 0: RC_OK
        if terminated and not np.all(np.isfinite(obs)):
            obs = np.nan_to_num(obs, nan=0.0, posinf=0.0, neginf=0.0)
        truncated = not terminated and k >= self._n_steps
        info = {"t": k * self._dt, "u": buf.u[n - 1 if n > 0 else 0].copy(), "code": int(rc)}
        return obs, (reward if math.isfinite(reward) else -1e9), terminated, truncated, info


def make_env(
    config: Any = None,
    overrides: Mapping[str, Any] | None = None,
    *,
    action: str = "torque",
    action_limit: float | None = None,
    engine: str = "compiled",
) -> FuzzyMujocoEnv:
    """A Gymnasium environment over the chain of a config (the module docstring).

    Parameters
    ----------
    config
        A config file, a packaged name (``paper/ex1_controller1``), a resolved config dict, or None for the
        defaults (as :func:`fuzzy_mujoco.run` takes them).
    overrides
        Dotted keys to set, ``{"sim.duration": 5}``.
    action
        ``torque`` (the action is u) or ``residual`` (u = the controller's u + the action).
    action_limit
        Bound of the action Box, per output or one for all (plant input units).
    engine
        ``compiled`` (default) or ``interpreted``: how the chain runs.
    """
    _require_gym()
    if isinstance(config, Mapping) and not overrides and "sim" in config and "plant" in config:
        plan: Any = dict(config)  # a resolved config: FuzzyMujocoEnv makes its plan
    else:
        from fuzzy_mujoco.api.configs import load_plan, warn_config

        plan, found = load_plan(config, dict(overrides or {}))
        warn_config(found)
    return FuzzyMujocoEnv(plan, action=action, action_limit=action_limit, engine=engine)
