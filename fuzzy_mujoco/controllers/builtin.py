"""Importing this module registers the built-in controllers."""

from fuzzy_mujoco.controllers import computed_torque  # noqa: F401
from fuzzy_mujoco.controllers import direct
from fuzzy_mujoco.controllers import indirect
from fuzzy_mujoco.controllers import nussbaum
from fuzzy_mujoco.controllers import pd  # noqa: F401
from fuzzy_mujoco.controllers import smc  # noqa: F401
