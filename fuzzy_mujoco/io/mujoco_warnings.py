"""MuJoCo's warnings through the project's handler, not into ``MUJOCO_LOG.TXT`` in the working folder.

MuJoCo's default warning handler prints ``WARNING: Nan, Inf or huge value in QACC ...`` on stdout and appends
it to ``MUJOCO_LOG.TXT`` in the current working directory. :func:`capture_mujoco_warnings` installs a
handler (``mujoco.set_mju_user_warning``, process-global) that collects the messages instead, so a run
reports them in its metrics (``mujoco_warnings``) and the CLI prints them on stderr; the previous handler
comes back on exit. The engine already turns these conditions into ``diverged`` with its own message.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Iterator

MAX_KEPT = 20  # a diverging batch of runs could warn without end; keep the first few
_lock = threading.Lock()


class WarningLog:
    """The MuJoCo warnings met while :func:`capture_mujoco_warnings` was active (at most :data:`MAX_KEPT`)."""

    def __init__(self) -> None:
        self.messages: list[str] = []
        self.dropped = 0

    def __call__(self, message: str) -> None:
        text = " ".join(str(message).split())
        if len(self.messages) < MAX_KEPT:
            self.messages.append(text)
        else:
            self.dropped += 1


@contextlib.contextmanager
def capture_mujoco_warnings() -> Iterator[WarningLog]:
    """Collect MuJoCo's warnings while the block runs; no ``MUJOCO_LOG.TXT``, nothing on stdout.

    Yields
    ------
    WarningLog
        Its ``messages`` list fills as MuJoCo warns.
    """
    import mujoco

    log = WarningLog()
    with _lock:
        previous = mujoco.get_mju_user_warning()
        mujoco.set_mju_user_warning(log)
    try:
        yield log
    finally:
        with _lock:
            mujoco.set_mju_user_warning(previous)
