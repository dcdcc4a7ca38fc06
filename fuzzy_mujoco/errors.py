"""The project's own error types.

Every error a user can cause (a bad config, a missing file, a broken asset) is a
:class:`FuzzyMujocoError`; the CLI turns it into one line on stderr and exit code 2.
"""

from __future__ import annotations

import reprlib
from typing import Any

MAX_MESSAGE = 500  # characters of a message's text; a value in it is already a truncated repr

_REPR = reprlib.Repr()
_REPR.maxstring = _REPR.maxother = 60
_REPR.maxlist = _REPR.maxtuple = _REPR.maxset = 6
_REPR.maxdict = 4
_REPR.maxlevel = 2
_REPR.maxlong = 40


def short_repr(value: Any) -> str:
    """``repr(value)`` truncated (strings, lists, nesting and long integers), in bounded work.

    Messages quote user values through this, so a huge or alias-expanded value can neither make a
    message long nor make building it slow.
    """
    return _REPR.repr(value)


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
        message = self.message if len(self.message) <= MAX_MESSAGE else self.message[:MAX_MESSAGE] + "..."
        return one_line(": ".join(parts + [message]))


class AssetError(FuzzyMujocoError):
    """An MJCF asset is missing or does not compile."""


class PluginError(FuzzyMujocoError):
    """A fault in a plugin's code (a third-party controller or plant), reported as the plugin's, not ours.

    One line: the plugin, its entry point and package, the stage, what went wrong and what was expected.

    Parameters
    ----------
    message
        What went wrong (the plugin's exception, a shape, a signature).
    plugin
        The name it is registered as (``controller.type`` / ``plant.type``), e.g. ``my_pd``.
    kind
        ``controller`` or ``plant``.
    entry_point
        ``module:Class`` of its entry point (``None`` for a class registered in code).
    package
        The distribution that declares the entry point (``None`` when unknown).
    stage
        Where it failed: ``import``, ``register``, ``build``, ``torque``, ``advance``, ``forces``, ...
    expected
        What the project expected there (e.g. the stage's signature).
    """

    def __init__(
        self,
        message: str,
        *,
        plugin: str | None = None,
        kind: str = "controller",
        entry_point: str | None = None,
        package: str | None = None,
        stage: str | None = None,
        expected: str | None = None,
    ):
        self.message, self.plugin, self.kind = message, plugin, kind
        self.entry_point, self.package, self.stage, self.expected = entry_point, package, stage, expected
        super().__init__(self.__str__())

    def where(self) -> str:
        """``controller plugin 'x' (entry point m:C of package p), stage torque``."""
        origin = ", ".join(
            part
            for part in (
                f"entry point {self.entry_point}" if self.entry_point else "",
                f"package {self.package}" if self.package else "",
            )
            if part
        )
        text = f"{self.kind} plugin {self.plugin!r}" if self.plugin else f"{self.kind} plugin"
        text += f" ({origin})" if origin else ""
        return text + (f", stage {self.stage}" if self.stage else "")

    def __str__(self) -> str:
        message = self.message if len(self.message) <= MAX_MESSAGE else self.message[:MAX_MESSAGE] + "..."
        text = f"{self.where()}: {message}"
        if self.expected:
            text += f"; expected {self.expected}"
        return one_line(text)
