"""How this package starts a Python child of its own (the rrd writer, the second compile process).

A child started as ``python -m MODULE`` puts its working folder first on ``sys.path``, so a ``numpy.py`` or
``yaml.py`` planted in the folder a user runs from would be imported, and run, before any of our code. The
children here start with ``-P`` (no working folder on the path), in the folder that holds the package,
with ``PYTHONPATH`` = that folder, then the parent's absolute entries only (an empty or relative entry would
mean the working folder again).
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

PACKAGE_ROOT = Path(__file__).resolve().parent.parent
"""The folder that holds the ``fuzzy_mujoco`` package the parent runs: a child's cwd and first path entry."""


def child_command(module: str) -> list[str]:
    """``python -P -m module`` with this interpreter."""
    return [sys.executable, "-P", "-m", module]


def child_env() -> dict[str, str]:
    """The parent's environment with ``PYTHONPATH`` = :data:`PACKAGE_ROOT`, then its absolute entries."""
    kept = [p for p in os.environ.get("PYTHONPATH", "").split(os.pathsep) if p and os.path.isabs(p)]
    entries = [str(PACKAGE_ROOT)] + [p for p in kept if p != str(PACKAGE_ROOT)]
    return {**os.environ, "PYTHONPATH": os.pathsep.join(entries)}


def absolute_path(path: list[str]) -> list[str]:
    """The parent's ``sys.path`` for a child in another folder: ``''`` (the parent's working folder, on its
    path only when it was started without ``-P``) made absolute, so the child finds what the parent finds."""
    return [os.getcwd() if p == "" else p for p in path]
