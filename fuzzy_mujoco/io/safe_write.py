"""Writing files safely: through a temporary file in the same folder, never through a symlink.

Every file the package writes (run folders, figures, sweep tables) goes through :func:`atomic_write_bytes`,
so a crash never leaves a half-written file, and a symlink planted where an output belongs (for example
``figure.png -> ~/.bashrc`` in a run folder someone handed you) is refused instead of followed.
"""

from __future__ import annotations

import os
from pathlib import Path

from fuzzy_mujoco.errors import FuzzyMujocoError


def atomic_write_bytes(path: str | Path, data: bytes, *, overwrite: bool = True) -> Path:
    """Write ``data`` to ``path`` through a temporary file and ``os.replace``.

    Parameters
    ----------
    path
        Destination file.
    data
        The whole content.
    overwrite
        When False, an existing ``path`` is an error.

    Raises
    ------
    FuzzyMujocoError
        If ``path`` or its folder is a symlink, ``path`` exists and ``overwrite`` is False, or the write
        fails (the temporary file is removed first).
    """
    path = Path(path)
    if path.is_symlink():
        raise FuzzyMujocoError(f"{path}: is a symlink; refusing to write through it (remove it first)")
    if path.parent.is_symlink():
        raise FuzzyMujocoError(f"{path.parent}: is a symlink; refusing to write into it")
    if not overwrite and path.exists():
        raise FuzzyMujocoError(f"{path}: already exists; choose another name")
    tmp = path.with_name(f".{path.name}.tmp-{os.getpid()}")
    try:
        fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL | getattr(os, "O_NOFOLLOW", 0), 0o644)
        with os.fdopen(fd, "wb") as f:
            f.write(data)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    except OSError as exc:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise FuzzyMujocoError(f"{path}: cannot write: {exc.strerror or exc}") from None
    return path
