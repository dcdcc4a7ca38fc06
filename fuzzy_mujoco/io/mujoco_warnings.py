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


_active: dict[int, list[WarningLog]] = {}  # thread id → the captures open in that thread (innermost last)
_previous: list[object] = []  # the handler before the first open capture


def _dispatch(message: str) -> None:
    """The installed handler: MuJoCo calls it in the thread whose mj_step warned; that thread's innermost
    capture gets the message, and a thread without one falls back to the previous handler."""
    logs = _active.get(threading.get_ident())
    if logs:
        logs[-1](message)
    elif _previous and callable(_previous[0]):
        _previous[0](message)


@contextlib.contextmanager
def capture_mujoco_warnings() -> Iterator[WarningLog]:
    """Collect MuJoCo's warnings while the block runs; no ``MUJOCO_LOG.TXT``, nothing on stdout.

    MuJoCo's handler is process-global; one dispatcher is installed while any capture is open and hands
    each warning to the capture of the thread that caused it, so runs in parallel threads (a sweep's
    thread workers) keep their own warnings, and nested captures restore the handler in any order.

    Yields
    ------
    WarningLog
        Its ``messages`` list fills as MuJoCo warns.
    """
    import mujoco

    log = WarningLog()
    me = threading.get_ident()
    with _lock:
        if not _active:
            _previous[:] = [mujoco.get_mju_user_warning()]
            mujoco.set_mju_user_warning(_dispatch)
        _active.setdefault(me, []).append(log)
    try:
        yield log
    finally:
        with _lock:
            logs = _active[me]
            logs.remove(log)
            if not logs:
                del _active[me]
            if not _active:
                mujoco.set_mju_user_warning(_previous[0] if _previous else None)
                _previous.clear()
