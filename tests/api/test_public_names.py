"""One list of the public names: ``fuzzy_mujoco._PUBLIC``. ``__all__``, the lazy imports, the
``TYPE_CHECKING`` imports, ``fuzzy_mujoco.api.__all__`` and docs/api.md are held to it."""

from __future__ import annotations

import ast
import importlib
import re
from pathlib import Path

import fuzzy_mujoco as fm
from fuzzy_mujoco import api

ROOT = Path(__file__).resolve().parents[2]


def test_all_is_the_list():
    assert fm.__all__ == ["__version__", *fm._PUBLIC]
    assert list(fm._PUBLIC) == sorted(fm._PUBLIC, key=lambda n: (not n[0].isupper(), n))  # classes first, sorted


def test_every_name_is_the_object_of_its_module():
    for name, module in fm._PUBLIC.items():
        want = getattr(importlib.import_module(module), name)
        got = getattr(fm, name)
        assert got is want or got.__wrapped__ is want, name  # the study's functions speak the API's words


def test_the_type_checking_imports_are_the_list():
    tree = ast.parse((ROOT / "fuzzy_mujoco" / "__init__.py").read_text(encoding="utf-8"))
    block = next(n for n in tree.body if isinstance(n, ast.If) and "TYPE_CHECKING" in ast.unparse(n.test))
    imported = {a.name: n.module for n in block.body if isinstance(n, ast.ImportFrom) for a in n.names}
    assert imported == fm._PUBLIC


def test_the_api_package_exports_its_share():
    assert set(api.__all__) == {n for n, m in fm._PUBLIC.items() if m == "fuzzy_mujoco.api"}


def test_docs_api_lists_every_public_name_once():
    text = (ROOT / "docs" / "api.md").read_text(encoding="utf-8")
    table = [ln for ln in text.splitlines() if ln.startswith("| `fm.")]
    names = [re.match(r"\| `fm\.(\w+)", ln).group(1) for ln in table]  # type: ignore[union-attr]
    assert sorted(names) == sorted(fm._PUBLIC) and len(names) == len(set(names))
