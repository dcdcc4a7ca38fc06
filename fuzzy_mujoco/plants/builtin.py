"""Importing this module registers the built-in plants."""

from fuzzy_mujoco.plants import academic  # noqa: F401
from fuzzy_mujoco.plants import arm  # noqa: F401
