"""Shared bits of the study scripts: table cells and writing a markdown result."""

from __future__ import annotations

from pathlib import Path


def cell(v, fmt: str = "{:.3g}") -> str:
    """A table cell: ``–`` for None, comma-separated for a list, else ``fmt``."""
    if v is None:
        return "–"
    if isinstance(v, (list, tuple)):
        return ", ".join(fmt.format(x) for x in v)
    return fmt.format(v)


def emit(text: str, out: str | None, echo: bool = True) -> None:
    """Print ``text`` (unless ``echo`` is false) and, with ``out``, also write it there."""
    if echo:
        print(text)
    if out:
        Path(out).parent.mkdir(parents=True, exist_ok=True)
        Path(out).write_text(text)
