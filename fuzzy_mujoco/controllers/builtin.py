"""Importing this module registers the built-in controllers."""

from fuzzy_mujoco.controllers import (
    computed_torque,  # noqa: F401
    direct,
    indirect,
    nussbaum,
    pd,  # noqa: F401
    smc,  # noqa: F401
)
