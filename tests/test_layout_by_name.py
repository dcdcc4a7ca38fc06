"""The layout checker also counts a module imported by name: ``importlib.import_module("fuzzy_mujoco.x")``
and a registry's built-ins module (``Registry(kind, "fuzzy_mujoco.x", ...)``), so the registry's own cycle
stays visible."""

from __future__ import annotations

from fuzzy_mujoco import _layout


def test_a_module_imported_by_name_is_an_edge(tmp_path):
    pkg = tmp_path / "fuzzy_mujoco"
    pkg.mkdir()
    (pkg / "__init__.py").write_text("")
    (pkg / "errors.py").write_text(
        "import importlib\n\ndef f():\n    return importlib.import_module('fuzzy_mujoco.cli')\n"
        "\nname = 'cli'\ng = importlib.import_module(f'fuzzy_mujoco.{name}')  # computed: not seen\n"
    )
    (pkg / "keys.py").write_text("R = Registry('controller', 'fuzzy_mujoco.cli', check=None)\n")
    (pkg / "cli.py").write_text("")
    g = _layout.graph(pkg)
    assert g.edges["errors"] == {"cli"} and g.edges["keys"] == {"cli"}
    assert g.upward() == [("errors", "cli"), ("keys", "cli")]


def test_the_registries_own_cycles_are_seen_in_the_package():
    cycles = _layout.graph().cycles()
    ctrl = next(c for c in cycles if "controllers.controller" in c)
    assert {"controllers.builtin", "controllers.direct"} <= set(ctrl)
    assert any("plants.plant" in c and "plants.builtin_plants" in c for c in cycles)
    assert all({m.split(".")[0] for m in c} <= {"controllers", "plants"} for c in cycles)
