"""The console script ends the process without the interpreter's teardown (fuzzy_mujoco.cli.quick_exit),
but still with the command's exit code, its atexit handlers run and its output flushed."""

from __future__ import annotations

import subprocess
import sys
import textwrap
from pathlib import Path


def _script(tmp_path: Path, body: str) -> subprocess.CompletedProcess:
    code = textwrap.dedent(
        f"""
        import atexit, pathlib, sys, threading, time
        marker = pathlib.Path({str(tmp_path / "atexit")!r})
        atexit.register(marker.write_text, "ran")
        sys.stdout.write("buffered ")  # no newline, no flush: quick_exit must flush it
        from fuzzy_mujoco.cli import main
        {body}
        print("not reached when quick_exit ended the process")
        """
    )
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)


def test_quick_exit_keeps_exit_code_atexit_and_output(tmp_path):
    res = _script(tmp_path, "main(['configs'])")
    assert res.returncode == 0, res.stderr
    assert res.stdout.startswith("buffered paper/")  # the command's output, flushed
    assert "not reached" not in res.stdout  # the process ended in quick_exit
    assert (tmp_path / "atexit").read_text() == "ran"


def test_quick_exit_passes_an_error_code(tmp_path):
    res = _script(tmp_path, "main(['run', '--set', 'nope.x=1', '--out', 'x'])")
    assert res.returncode == 2
    assert "unknown key" in res.stderr and "not reached" not in res.stdout
    assert (tmp_path / "atexit").read_text() == "ran"


def test_quick_exit_leaves_a_live_thread_to_python(tmp_path):
    # the thread ends only once the main thread has printed after main(): if quick_exit ended the process
    # while the thread was alive, "main returned" would never be printed
    go = tmp_path / "go"
    body = (
        f"go = pathlib.Path({str(go)!r}); "
        "t = threading.Thread(target=lambda: ([time.sleep(0.05) for _ in range(1200) if not go.exists()], "
        "print('thread done'))); t.start(); "
        "print('main returned', main(['configs'])); go.write_text('go')"
    )
    res = _script(tmp_path, body)
    assert res.returncode == 0, res.stderr
    assert "main returned 0" in res.stdout and res.stdout.rstrip().endswith("thread done")
