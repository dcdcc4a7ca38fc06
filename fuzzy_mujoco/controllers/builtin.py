"""Importing this module registers the built-in controllers."""

from . import direct, indirect, nussbaum, pd  # noqa: F401
