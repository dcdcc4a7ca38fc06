"""The package layout shows the design (issue 18): unique module names, the import layers of
``fuzzy_mujoco/_layout.py`` with every import counted (lazy ones included), no cycle but a registry's own,
small modules and short parameter lists."""

from __future__ import annotations

import re
from collections import Counter
from pathlib import Path

from fuzzy_mujoco import _layout

PKG = Path(__file__).resolve().parents[1] / "fuzzy_mujoco"

REGISTRIES = ("controllers", "plants")
"""A registry's own cycle is allowed: ``builtin.py`` imports the built-in modules, which import the registry
to register themselves (a plugin package does the same through its entry point)."""


def test_no_two_modules_share_a_basename():
    names = Counter(p.name for p in PKG.rglob("*.py") if p.name not in ("__init__.py", "__main__.py"))
    assert [n for n, c in names.items() if c > 1] == []


def test_every_module_has_a_layer():
    g = _layout.graph()
    for m in g.modules:
        g.layer(m)  # raises KeyError naming the module


def test_no_cycle_but_a_registrys_own():
    bad = [c for c in _layout.graph().cycles() if {m.split(".")[0] for m in c} - set(REGISTRIES)]
    assert bad == [], "import cycles: " + "; ".join(" <-> ".join(c) for c in bad)


def test_at_most_two_upward_edges():
    up = _layout.graph().upward()
    assert len(up) <= 2, up


def test_lazy_imports_count(tmp_path):
    """The checker sees an import inside a function (a lazy import still couples two modules)."""
    pkg = tmp_path / "fuzzy_mujoco"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "errors.py").write_text("def f():\n    from fuzzy_mujoco.cli import x\n")
    (pkg / "cli.py").write_text("from fuzzy_mujoco.errors import f\n")
    g = _layout.graph(pkg)
    assert g.upward() == [("errors", "cli")]
    assert g.cycles() == [["cli", "errors"]]


def test_relative_imports_resolve(tmp_path):
    pkg = tmp_path / "fuzzy_mujoco"
    (pkg / "sim").mkdir(parents=True)
    for f in ("__init__.py", "sim/__init__.py", "sim/a.py"):
        (pkg / f).write_text("")
    (pkg / "sim" / "b.py").write_text("from .a import x\nfrom .. import errors\n")
    (pkg / "errors.py").write_text("")
    assert _layout.graph(pkg).edges["sim.b"] == {"sim.a", "errors"}


LONG_MODULES: dict[str, int] = {}
"""Modules over 400 lines at this commit (issue 18's limit), with their length: none may grow, none may join."""
WIDE_FUNCTIONS: dict[str, int] = {}
"""Functions over 10 parameters at this commit, with their count: none may widen, none may join."""


def test_no_module_over_400_lines_but_the_known_ones_and_none_grows():
    over = dict(_layout.long_modules(limit=400))
    assert {m: n for m, n in over.items() if n > LONG_MODULES.get(m, 400)} == {}


def test_no_function_over_10_parameters_but_the_known_ones():
    wide = dict(_layout.wide_functions(limit=10))
    assert {f: n for f, n in wide.items() if n > WIDE_FUNCTIONS.get(f, 10)} == {}


def test_the_size_checks_can_fail(tmp_path):
    pkg = tmp_path / "fuzzy_mujoco"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "big.py").write_text("x = 1\n" * 401 + "def f(a, b, c, d, e, f, g, h, i, j, k):\n    pass\n")
    assert _layout.long_modules(pkg) == [("big", 403)]
    assert _layout.wide_functions(pkg) == [("big.f", 11)]


def test_no_raw_timestep_read_outside_config_and_the_engine():
    """``sim.timestep`` has one home per run: the loader resolves it, the engine hands dt to the chain."""
    allowed = ("config/",)
    hits = []
    for path in PKG.rglob("*.py"):
        rel = path.relative_to(PKG).as_posix()
        if rel.startswith(allowed):
            continue
        hits += [f"{rel}:{i}" for i, line in enumerate(path.read_text(encoding="utf-8").splitlines(), 1)
                 if re.search(r"""\[["']sim["']\]\[["']timestep["']\]""", line)]
    assert len(hits) <= BASELINE_TIMESTEP_READS, hits


BASELINE_TIMESTEP_READS = 2
"""Raw reads of ``cfg["sim"]["timestep"]`` below config/ (issue 18 counted 26 in 13 files): the loader hands
every stage its typed parameters (``RunPlan.sim.timestep``); the 2 left are the benchmark's own raw trees,
which it composes for the loader (``study/conditions.py``; ``tests/test_one_reader.py`` allows them)."""


def test_the_module_map_in_the_docs_is_current():
    doc = (PKG.parent / "docs" / "architecture.md").read_text(encoding="utf-8")
    assert doc == _layout.markdown(), "run: python -m fuzzy_mujoco._layout --markdown > docs/architecture.md"
