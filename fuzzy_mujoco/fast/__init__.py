"""The compiled closed loop (numba): the runner's equations at close to the cost of the physics.

:func:`run` dispatches a resolved config to the compiled engine when it covers it
(:func:`supports`, :func:`unsupported_reason`) and to the numpy reference
:func:`fuzzy_mujoco.runner.simulate` otherwise. See :mod:`fuzzy_mujoco.fast.engine`.
"""

from .engine import ENGINES, run, simulate_compiled, supports, unsupported_reason

__all__ = ["ENGINES", "run", "simulate_compiled", "supports", "unsupported_reason"]
