"""The ``fuzzy-mujoco`` command line, a thin layer over :mod:`fuzzy_mujoco`'s public API."""

from fuzzy_mujoco.cli.main import main

__all__ = ["main"]
