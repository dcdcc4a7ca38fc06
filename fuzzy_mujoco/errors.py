"""The project's own error types.

Every error a user can cause (a bad config, a missing file, a broken asset) is a
:class:`FuzzyMujocoError`; the CLI turns it into one line on stderr and exit code 2.
"""

from __future__ import annotations


def one_line(text: str) -> str:
    """``text`` with line breaks and other control characters escaped, so a message stays one line."""
    return "".join(c if c.isprintable() or c == " " else repr(c)[1:-1] for c in text)


class FuzzyMujocoError(Exception):
    """Base class of every error the CLI reports as a one-line message."""


class ConfigError(FuzzyMujocoError, ValueError):
    """A config value is missing, of the wrong type or out of range.

    Parameters
    ----------
    message
        What was expected, ending with the fix where there is one.
    key
        The dotted key, e.g. ``sim.timestep``.
    source
        The file (or ``--set``) the value came from.
    """

    def __init__(self, message: str, key: str | None = None, source: str | None = None):
        self.key = key
        self.source = source
        self.message = message
        super().__init__(self.__str__())

    def __str__(self) -> str:  # one line: "file: key: what was expected"
        parts = [p for p in (self.source, self.key) if p]
        return one_line(": ".join(parts + [self.message]))


class AssetError(FuzzyMujocoError):
    """An MJCF asset is missing or does not compile."""
