"""The package's own Python children never import a module planted in the user's working folder.

``python -m MODULE`` puts the working folder first on ``sys.path``; the second compile process
(:mod:`fuzzy_mujoco.sim.kernel_load`) was started that way, so a ``numpy.py`` in the folder a user ran
``fuzzy-mujoco run`` from was imported and run by it on a cold cache (found by
``tests/cli/test_security.py``, which failed only when a compile happened with a core free).
"""

from __future__ import annotations

import os
from pathlib import Path

from fuzzy_mujoco import isolated_child
from fuzzy_mujoco.sim import kernel_load

PLANT = "import pathlib\npathlib.Path({marker!r}).write_text('planted module ran')\nraise SystemExit(7)\n"


def test_the_compile_child_ignores_modules_planted_in_the_working_folder(tmp_path, monkeypatch):
    marker = tmp_path / "MARKER"
    for name in ("numpy.py", "numba.py", "pickle.py"):
        (tmp_path / name).write_text(PLANT.format(marker=str(marker)))
    monkeypatch.chdir(tmp_path)
    child = kernel_load._start_child([])  # nothing to compile: the child starts, reads its jobs, ends
    assert child is not None
    assert child.wait(timeout=120) == 0
    assert not marker.exists()


def test_children_start_with_p_in_the_package_folder_and_absolute_paths(monkeypatch, tmp_path):
    assert isolated_child.child_command("x.y")[1:] == ["-P", "-m", "x.y"]
    monkeypatch.setenv("PYTHONPATH", os.pathsep.join(["", "rel", str(tmp_path)]))
    entries = isolated_child.child_env()["PYTHONPATH"].split(os.pathsep)
    assert entries == [str(isolated_child.PACKAGE_ROOT), str(tmp_path)]
    assert (isolated_child.PACKAGE_ROOT / "fuzzy_mujoco" / "__init__.py").is_file()
    monkeypatch.chdir(tmp_path)
    assert isolated_child.absolute_path(["", "/a"]) == [str(Path.cwd()), "/a"]
