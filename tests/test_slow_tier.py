"""Every entry of the slow tier (tests/conftest.py:SLOW) names a test that exists.

The tier is a list of node-id prefixes; after a file moves or a test is renamed, a stale prefix matches
nothing and its long test silently joins the fast tier. Each prefix must name an existing file and, when it
names a test, a test function of that file whose name starts with it.
"""

from __future__ import annotations

import ast
from pathlib import Path

from tests.conftest import SLOW

ROOT = Path(__file__).resolve().parents[1]


def _test_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(encoding="utf-8"))
    return {n.name for n in ast.walk(tree) if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef)}


def stale_entries(prefixes: tuple[str, ...]) -> list[str]:
    """The prefixes that name no existing file, or no test of their file."""
    stale = []
    for prefix in prefixes:
        file, _, name = prefix.partition("::")
        path = ROOT / file
        if not path.is_file():
            stale.append(f"{prefix}: no file {file}")
            continue
        stem = name.split("[", 1)[0]
        if stem and not any(n.startswith(stem) for n in _test_names(path) if n.startswith("test")):
            stale.append(f"{prefix}: no test starting with {stem!r} in {file}")
    return stale


def test_every_slow_prefix_names_an_existing_test() -> None:
    stale = stale_entries(SLOW)
    assert not stale, "\n".join(stale)


def test_a_moved_file_or_renamed_test_is_caught() -> None:
    here = "tests/test_slow_tier.py"
    assert stale_entries((f"{here}::", f"{here}::test_every_slow[x]")) == []
    assert len(stale_entries(("tests/test_moved_away.py::", f"{here}::test_no_such_test"))) == 2
