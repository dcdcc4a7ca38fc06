"""The ``fuzzy-mujoco`` command line, a thin layer over :mod:`fuzzy_mujoco`'s public API."""

from __future__ import annotations

from collections.abc import Sequence

from fuzzy_mujoco.cli.main import main as cli_main  # (binds the submodule to .main first; the def below rebinds it)
from fuzzy_mujoco.process_exit import quick_exit


def main(argv: Sequence[str] | None = None) -> int:
    """The ``fuzzy-mujoco`` console script (and ``python -m fuzzy_mujoco``): :func:`fuzzy_mujoco.cli.main.main`,
    then :func:`fuzzy_mujoco.process_exit.quick_exit` with its exit code. In-process callers use :func:`fuzzy_mujoco.cli.main.main`."""
    code = cli_main(argv)
    quick_exit(code)
    return code


__all__ = ["main", "quick_exit"]
