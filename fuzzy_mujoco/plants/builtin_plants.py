"""Importing this module registers the built-in plants."""

from fuzzy_mujoco.plants import (
    academic,  # noqa: F401
    arm,  # noqa: F401
    mjcf,  # noqa: F401
)
