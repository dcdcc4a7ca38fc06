"""Errors in the words of the caller: command-line flags for the CLI, argument names for the Python API.

Messages below the API are written once, in the CLI's words (``--set``, ``--out DIR``); the public
functions are wrapped by :func:`speaks_api`, which rewrites a :class:`FuzzyMujocoError` raised through
them into the API's words (``overrides``, ``out=DIR``) unless the CLI is the caller (:func:`cli_words`).
"""

from __future__ import annotations

import contextlib
import contextvars
import functools
import re
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

from fuzzy_mujoco.errors import ConfigError, FuzzyMujocoError

F = TypeVar("F", bound=Callable[..., Any])
_CLI: contextvars.ContextVar[bool] = contextvars.ContextVar("fuzzy_mujoco_cli_words", default=False)

RULES: tuple[tuple[str, str], ...] = (
    (r"--set '([^']+)'", r"overrides=['\1']"),
    (r"--set ([^\s)]+=[^\s)]+)", r"overrides=['\1']"),
    (r"--set\b", "overrides"),
    (r"--rerun connect URL", "rerun=RerunOptions('connect', url=URL)"),
    (r"--rerun-fallback save", "RerunOptions(fallback='save')"),
    (r"--rerun-fallback\b", "RerunOptions.fallback"),
    (r"--rerun-url\b", "RerunOptions.url"),
    (r"--rerun (spawn|save|connect|off)\b", r"rerun='\1'"),
    (r"--rerun\b", "rerun"),
    (r"--bind\b", "RerunOptions.bind"),
    (r"--(out|by|resume|workers|backend|metric|engine) (\S+)", r"\1=\2"),
    (r"--(out|by|resume|workers|backend|metric|engine)\b", r"\1"),
    (r"--ray-address\b", "ray_address"),
    (r"--local-mode\b", "local_mode"),
    (r"--rank-by\b", "rank_by"),
    (r"fuzzy-mujoco configs --studies", "fm.list_studies()"),
    (r"fuzzy-mujoco configs", "fm.list_configs()"),
    (r"fuzzy-mujoco compare (\S+)", r"fm.compare(['\1'])"),
    (r"fuzzy-mujoco sweep --resume (\S+)", r"fm.sweep(resume='\1')"),
)
"""(pattern, replacement) pairs turning the CLI's words into the API's, applied in order."""


def to_api(text: str) -> str:
    """``text`` with the CLI's flags replaced by the API's argument names (:data:`RULES`)."""
    for pattern, repl in RULES:
        text = re.sub(pattern, repl, text)
    return text


@contextlib.contextmanager
def cli_words() -> Iterator[None]:
    """While the block runs, errors keep the CLI's words (the ``fuzzy-mujoco`` command is the caller)."""
    token = _CLI.set(True)
    try:
        yield
    finally:
        _CLI.reset(token)


def translate(exc: FuzzyMujocoError) -> FuzzyMujocoError:
    """Rewrite ``exc`` in place into the API's words (its type, key and traceback kept); return it."""
    if isinstance(exc, ConfigError):
        exc.source = to_api(exc.source) if exc.source else exc.source
        exc.message = to_api(exc.message)
        exc.args = (str(exc),)
    else:
        exc.args = tuple(to_api(a) if isinstance(a, str) else a for a in exc.args)
    return exc


def speaks_api(fn: F) -> F:
    """``fn`` whose FuzzyMujocoErrors speak the API's words unless called from the CLI."""

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        try:
            return fn(*args, **kwargs)
        except FuzzyMujocoError as exc:
            if not _CLI.get():
                translate(exc)
            raise

    return wrapper  # type: ignore[return-value]
