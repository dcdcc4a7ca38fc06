"""The ``fuzzy-mujoco`` command's exit codes, and the one a run's status maps to (documented in
:mod:`fuzzy_mujoco.cli.main`)."""

from __future__ import annotations

EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERRUPTED, EXIT_ENVIRONMENT = 0, 1, 2, 3, 4, 5
EXIT_CODES = (EXIT_OK, EXIT_INTERNAL, EXIT_BAD_INPUT, EXIT_DIVERGED, EXIT_INTERRUPTED, EXIT_ENVIRONMENT)
STATUS_EXIT = {
    "completed": EXIT_OK,
    "diverged": EXIT_DIVERGED,
    "interrupted": EXIT_INTERRUPTED,
    "failed": EXIT_BAD_INPUT,
}
"""A ``failed`` run: a plugin's stage raised mid-run (the rows so far are kept); the plugin's fault, so exit 2."""
