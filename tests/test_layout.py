"""The package layout shows the design: unique module names and no import cycles (issue 9)."""

from __future__ import annotations

import ast
from collections import Counter
from pathlib import Path

PKG = Path(__file__).resolve().parents[1] / "fuzzy_mujoco"


def _modules() -> dict[str, Path]:
    out = {}
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG.parent).with_suffix("")
        parts = list(rel.parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _top_level_imports(path: Path, modules: dict[str, Path]) -> set[str]:
    """Modules of the package imported at import time (not inside functions, not under TYPE_CHECKING)."""
    found = set()
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            continue
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names = [node.module] + [f"{node.module}.{a.name}" for a in node.names]
        for n in names:
            if n in modules:
                found.add(n)
    return found


def test_no_two_modules_share_a_basename():
    names = Counter(p.name for p in PKG.rglob("*.py") if p.name not in ("__init__.py", "__main__.py"))
    assert [n for n, c in names.items() if c > 1] == []


def test_no_import_cycles():
    modules = _modules()
    # an edge to one's own parent packages is left out: Python runs a package's __init__ before any of its
    # submodules anyway, and `from fuzzy_mujoco.api import catalog` inside the package means the submodule
    graph = {m: {n for n in _top_level_imports(p, modules) if not m.startswith(n + ".")} - {m}
             for m, p in modules.items()}
    state: dict[str, int] = {}
    cycle: list[str] = []

    def visit(m: str, stack: list[str]) -> bool:
        state[m] = 1
        for n in sorted(graph[m]):
            if state.get(n) == 1:
                cycle.extend(stack[stack.index(n):] + [n] if n in stack else [m, n])
                return True
            if state.get(n) is None and visit(n, stack + [n]):
                return True
        state[m] = 2
        return False

    for m in sorted(graph):
        if state.get(m) is None and visit(m, [m]):
            break
    assert cycle == [], " -> ".join(cycle)


def test_the_cycle_check_can_fail(tmp_path, monkeypatch):
    """The checker itself finds a planted cycle (a -> b -> a)."""
    pkg = tmp_path / "fuzzy_mujoco"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "a.py").write_text("from fuzzy_mujoco.b import x\n")
    (pkg / "b.py").write_text("from fuzzy_mujoco.a import y\n")
    monkeypatch.setattr(__import__(__name__), "PKG", pkg)
    try:
        test_no_import_cycles()
    except AssertionError as exc:
        assert "fuzzy_mujoco.a" in str(exc) and "fuzzy_mujoco.b" in str(exc)
    else:
        raise AssertionError("a planted cycle went unnoticed")
