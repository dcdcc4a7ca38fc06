"""The package has no bare ``assert``: ``python -O`` strips it, so a check written that way vanishes."""

from __future__ import annotations

import ast
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "fuzzy_mujoco"


def asserts_in(pkg: Path) -> list[str]:
    """``file:line`` of every ``assert`` statement below ``pkg``."""
    return [
        f"{path.relative_to(pkg)}:{node.lineno}"
        for path in sorted(pkg.rglob("*.py"))
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8")))
        if isinstance(node, ast.Assert)
    ]


def test_the_package_has_no_bare_assert():
    assert asserts_in(PKG) == []


def test_a_planted_assert_is_found(tmp_path):
    (tmp_path / "m.py").write_text("def f(x):\n    assert x  # a check\n    return x\n# assert in a comment\n")
    assert asserts_in(tmp_path) == ["m.py:2"]
