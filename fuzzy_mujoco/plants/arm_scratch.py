"""The arm's scratch spec, one copy of ``two_link_arm.xml`` per thread that ``build_arm_model`` compiles.

:func:`fuzzy_mujoco.plants.arm.build_arm_model` rewrites it whole and compiles it at once (no copy per model):
every field ``build_arm_spec`` and ``build_arm_model`` write is written on every call and nothing else is, so
each compile is the model of a fresh copy, array by array (``tests/plants/test_arm_scratch.py``).
"""

from __future__ import annotations

import os
import threading
from typing import Any, Callable

import mujoco

from fuzzy_mujoco.errors import AssetError


def arm_elements(spec: mujoco.MjSpec, path: Any) -> tuple[Any, Any, Any, tuple[Any, ...]]:
    """The spec's elements :func:`build_arm_spec` writes: link1, link2, link1_visual and both motors."""
    link1, link2 = spec.body("link1"), spec.body("link2")
    geom1 = spec.geom("link1_visual")
    motors = tuple(spec.actuator(name) for name in ("shoulder_motor", "elbow_motor"))
    if None in (link1, link2, geom1, *motors):
        raise AssetError(
            f"{path}: expected bodies link1, link2, geom link1_visual and actuators shoulder_motor, elbow_motor"
        )
    return link1, link2, geom1, motors


_SCRATCH = threading.local()  # .kept: (tag, spec, elements) of this thread; .path: the asset's, by .finder


def scratch_spec(name: str, find: Callable[[str], Any], parse: Callable[[Any], mujoco.MjSpec]) -> Any:
    """This thread's scratch spec of the asset ``name`` and its elements (:func:`arm_elements`): ``parse`` of
    the path ``find`` gives (the arm's ``asset_spec``: a copy), taken again when the file's path, size or
    modification time changes or ``find`` or ``parse`` is another function; None when the file cannot be read (the
    caller's ordinary path then raises the right AssetError)."""
    path = getattr(_SCRATCH, "path", None)
    if path is None or getattr(_SCRATCH, "finder", None) is not find:  # found by this very function
        path = _SCRATCH.path = str(find(name))
        _SCRATCH.finder = find
    try:
        st = os.stat(path)
    except OSError:
        _SCRATCH.path = None
        return None
    tag = (path, st.st_mtime_ns, st.st_size, parse)
    kept = getattr(_SCRATCH, "kept", None)
    if kept is None or kept[0] != tag:
        spec = parse(path)
        kept = _SCRATCH.kept = (tag, spec, arm_elements(spec, path))
    return kept[1], kept[2]
