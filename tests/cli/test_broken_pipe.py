"""A reader that stops reading (``fuzzy-mujoco configs | head -1``) is not an internal error."""

from __future__ import annotations

import subprocess

import pytest

from tests.support.cli import MODULE


@pytest.mark.parametrize("command", [["configs"], ["controllers"]])
def test_a_closed_output_pipe_ends_quietly_with_exit_0(command: list[str]) -> None:
    # The read end is closed before the child has written anything (its imports take ~0.5 s), so its
    # first write to stdout meets EPIPE, as under `| head -1` once head has exited.
    proc = subprocess.Popen([*MODULE, *command], stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    assert proc.stdout is not None and proc.stderr is not None
    proc.stdout.close()
    err = proc.stderr.read().decode()
    assert proc.wait(timeout=120) == 0, err
    assert err == "", err  # no "internal error: BrokenPipeError", no "Exception ignored" at exit
