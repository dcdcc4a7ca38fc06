"""The actuator stages: zero-order hold, command delay, first-order motor lag, torque limit.

Per physics step k (step h, t_k = k h) the chain does, in this order:

1. **Zero-order hold** (``controller.period`` = K h, K ≥ 1 an integer; ``null`` is K = 1):
   :func:`zoh_due` (k, K) is true exactly when k ≡ 0 (mod K), once per period. Only then does the chain
   call the controller (whose adaptive state then advances by K h); the chain holds the command u_c
   between updates and passes it to :func:`actuate` every step.
2. **Delay** (``actuator.delay`` = D h, D ≥ 0 an integer): a ring buffer of D commands. The command
   applied at step k is the held command of step k − D; for k < D the buffer's initial content is
   applied, which is **zeros** (the drive outputs nothing until the first command has crossed the link).
3. **Motor lag** (``actuator.time_constant`` τ > 0): τ u̇_a = u_d − u_a with u_d held over the step,
   discretised exactly: ``u_a,k+1 = u_a,k + α (u_d,k − u_a,k)``, ``α = 1 − exp(−h/τ)``. The torque
   applied over step k is the sample u_a,k (the value at the start of the step), so the response to a
   unit step at t = 0 from rest is exactly 1 − e^{−t_k/τ} at the sample times. τ = 0 (the default)
   removes the stage: it does not become a one-step delay.
4. **Torque limit** (``sim.torque_limit``, N·m per input): ``clip(u_a, −limit, limit)``, last, because
   a drive limits the torque it produces, whatever its command. Without delay and lag this is the
   existing behaviour of ``sim.torque_limit``.

MuJoCo's own actuator dynamics
------------------------------
``dyntype="filterexact"`` with ``dynprm=τ`` integrates ``act`` by the same exact formula, and with the
default ``actearly="false"`` the force of step k uses ``act`` at the start of the step, exactly as here
(the test suite checks the two agree step by step). It is not used because (a) the academic plant
applies u through ``qfrc_applied``, not an actuator, and one stage must serve both plants; (b) an
``act`` state would change ``MjData`` (``na`` = 2) under the golden tests and under ``mj_inverse``'s
scratch data; (c) the delay and the clip must sit before and after the lag in one place, and a
``forcerange`` clip would be reported as ``actuator_force`` while the logged u stays the command.
MuJoCo 4.0.1's ``MjSpec`` actuators also expose ``delay``/``nsample``/``interp`` (a control history);
this stage does not depend on them, so its semantics (zeros first, exact integer shift) are fixed here.

Every stage allocates nothing; D and K are fixed for a run.
"""

from __future__ import annotations

import math
import numbers
from collections import namedtuple
from typing import Any

import numpy as np

from fuzzy_mujoco.errors import ConfigError
from fuzzy_mujoco.jit import helper as _jit
from fuzzy_mujoco.jit import stage as _stage

ActuatorParams = namedtuple("ActuatorParams", "period delay alpha lag limit fifo head u_a use_limit")
ActuatorParams.__doc__ = """Parameters and state of :func:`actuate` (state arrays written in place).

period : int
    K, physics steps per controller update (1: every step); the chain's ZOH uses it.
delay : int
    D, physics steps of command delay (0: none).
alpha : float
    1 − exp(−h/τ) of the motor lag.
lag : int
    1 if the lag is on, 0 if τ = 0.
limit : float64 array (nu,)
    Torque limit per input (N·m); ``inf`` for none.
fifo : float64 (max(D, 1), nu)
    The delay line, zeros at the start; head int64 (1,) its next slot.
u_a : float64 (nu,)
    The lagged torque, zero at the start.
use_limit : bool
    True when ``sim.torque_limit`` is set; the chain's builder (:func:`fuzzy_mujoco.config.plan_builder.build_stages`)
    also sets it with a delay or a lag. Either way the applied u may differ from the command, which the
    chain then records as ``u_cmd``.
"""


@_jit
def zoh_due(k, period):
    """True when step ``k`` starts a controller period: exactly once per ``period`` steps."""
    return k % period == 0


@_stage
def actuate(p, u, out):
    """Torque applied over this step, from the held command ``u`` (nu,), written into ``out`` (nu,).

    The chain's actuator stage: call once per physics step with the command the ZOH holds.
    """
    nu = out.shape[0]
    if p.delay > 0:
        h = p.head[0]
        for i in range(nu):
            out[i] = p.fifo[h, i]
            p.fifo[h, i] = u[i]
        p.head[0] = (h + 1) % p.delay
    else:
        for i in range(nu):
            out[i] = u[i]
    if p.lag == 1:
        for i in range(nu):
            ua = p.u_a[i]
            p.u_a[i] = ua + p.alpha * (out[i] - ua)
            out[i] = ua
    for i in range(nu):
        lim = p.limit[i]
        if out[i] > lim:
            out[i] = lim
        elif out[i] < -lim:
            out[i] = -lim


def steps_of(value: Any, dt: float, key: str, allow_zero: bool) -> int:
    """``value`` (s) as an integer number of steps of ``dt``; ConfigError naming ``key`` otherwise.

    A value within 1e-9 relative of an integer multiple counts as that multiple (0.002 / 0.001 is not
    exactly 2 in binary floating point).
    """
    if isinstance(value, bool) or not isinstance(value, numbers.Real) or not math.isfinite(value):
        raise ConfigError(f"expected a finite number of seconds, got {value!r}", key=key)
    ratio = float(value) / dt
    n = round(ratio)
    if abs(ratio - n) > 1e-9 * max(1.0, abs(ratio)) or n < (0 if allow_zero else 1):
        least = "0" if allow_zero else "one step"
        raise ConfigError(f"expected a multiple of sim.timestep = {dt:g} s (at least {least}), got {value!r}", key=key)
    return int(n)


def make_actuator(
    controller_period: Any,
    delay: Any,
    time_constant: Any,
    torque_limit: Any,
    nu: int,
    dt: float,
    *,
    horizon: int | None = None,
) -> ActuatorParams:
    """Build the actuator stages from ``controller.period``, ``actuator.delay``,
    ``actuator.time_constant`` and ``sim.torque_limit`` (each may be None) for ``nu`` inputs, step ``dt``.

    ``horizon`` (steps, the run's length) bounds the delay: its ring buffer holds D commands, so a
    delay of 1e9 s would ask for terabytes, and a delay longer than the run never delivers a command.
    """
    period = 1 if controller_period is None else steps_of(controller_period, dt, "controller.period", False)
    n_delay = 0 if delay is None else steps_of(delay, dt, "actuator.delay", True)
    if horizon is not None and n_delay > horizon:
        raise ConfigError(
            f"expected at most the run's length, sim.duration = {horizon * dt:g} s (a longer delay never "
            f"delivers a command), got {delay!r}",
            key="actuator.delay",
        )
    tau = 0.0 if time_constant is None else time_constant
    if isinstance(tau, bool) or not isinstance(tau, numbers.Real) or not math.isfinite(tau) or tau < 0:
        raise ConfigError(f"expected a finite number of seconds >= 0, got {tau!r}", key="actuator.time_constant")
    alpha = 1.0 if tau == 0 else -math.expm1(-dt / float(tau))  # 1 − e^{−h/τ} without cancellation
    if torque_limit is None:
        limit = np.full(nu, np.inf)
    else:
        items = torque_limit if isinstance(torque_limit, (list, tuple)) else [torque_limit] * nu
        if len(items) != nu or any(
            isinstance(v, bool) or not isinstance(v, numbers.Real) or not float(v) > 0 for v in items
        ):
            raise ConfigError(
                f"expected null, a number > 0 or a list of {nu} of them, got {torque_limit!r}", key="sim.torque_limit"
            )
        limit = np.array([float(v) for v in items])
    return ActuatorParams(
        period,
        n_delay,
        float(alpha),
        int(float(tau) > 0),
        limit,
        np.zeros((max(n_delay, 1), nu)),
        np.zeros(1, np.int64),
        np.zeros(nu),
        torque_limit is not None,
    )
