"""Every sub-command on generated bad arguments: no traceback, an exit code from the documented set.

In-process through :func:`fuzzy_mujoco.cli.main.main` (subprocesses are slow), with the run kept tiny and
no viewer or network reachable; a few subprocess cases check what a user's shell sees.
"""

from __future__ import annotations

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from fuzzy_mujoco.cli.main import EXIT_CODES, main
from tests.support.cli import cli

COMMANDS = ["run", "validate", "configs", "controllers", "view", "plot"]
FLAGS = ["--set", "--out", "--runs-root", "--rerun", "--rerun-url", "--rerun-fallback", "--bind", "--engine",
         "--profile", "--quiet", "--port", "--help", "--version", "-h"]
WORDS = ["off", "save", "spawn", "connect", "sim.duration=0.002", "sim.duration=-1", "sim.duration", "x=",
         "=1", "controller.type=nope", "paper/ex1_controller1", "paper/../..", "/dev/null", "/", "", "a.b.c=[",
         "rerun+http://127.0.0.1:1/proxy", "127.0.0.1", "0.0.0.0", "save", "fail", "compiled", "reference",
         "plant.type=academic", "sim.timestep=abc", "output.rerun=connect", "output.rerun_url=http://[::1",
         "65536", "-1", "\x00", "é", "--", "-"]
tokens = st.one_of(st.sampled_from(FLAGS), st.sampled_from(WORDS), st.text(max_size=10))


@pytest.fixture(autouse=True)
def _sandbox(tmp_path, monkeypatch):
    """Runs write under tmp_path; no display; every socket connection is refused at once."""
    import socket

    monkeypatch.chdir(tmp_path)
    for k in ("DISPLAY", "WAYLAND_DISPLAY", "WAYLAND_SOCKET"):
        monkeypatch.delenv(k, raising=False)

    def refuse(*args, **kwargs):
        raise ConnectionRefusedError(111, "refused by the test")

    monkeypatch.setattr(socket, "create_connection", refuse)


@settings(max_examples=120, deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                                    HealthCheck.function_scoped_fixture])
@given(command=st.sampled_from(COMMANDS), args=st.lists(tokens, max_size=5))
def test_bad_arguments_never_give_a_traceback(capsys, command, args):
    argv = [command, *args]
    if command == "run":
        argv += ["--set", "sim.duration=0.002", "--quiet"]  # keep any run that does start tiny
    code = main(argv)
    out, err = capsys.readouterr()
    assert code in EXIT_CODES, (argv, code)
    assert "Traceback" not in err and "Traceback" not in out, argv
    assert code != 1, (argv, err)  # an internal error is a bug, even in one line
    if code == 2 and "--help" not in argv and "-h" not in argv:
        assert err.startswith("fuzzy-mujoco: error: ") and len(err.strip().splitlines()) == 1, (argv, err)


@pytest.mark.parametrize("argv, code", [
    (["run", "--rerun", "connect", "rerun+http://127.0.0.1:1/proxy", "--set", "sim.duration=0.002"], 2),
    (["view", "no-such-run"], 2),
    (["plot", "no-such-run"], 2),
    (["run", "--set", "sim.duration=0.002", "--set", "sim.timestep=[1"], 2),
    (["validate", "paper/ex1_controller9"], 2),
    (["nonsense"], 2),
])
def test_bad_arguments_in_a_shell(tmp_path, argv, code):
    proc = cli(*argv, cwd=tmp_path, timeout=60)
    assert proc.returncode == code, proc.stderr
    assert "Traceback" not in proc.stderr and len(proc.stderr.strip().splitlines()) == 1, proc.stderr
    assert proc.stderr.startswith("fuzzy-mujoco: error: ")
