"""Importing this module registers the built-in controllers."""

from . import direct, pd  # noqa: F401
