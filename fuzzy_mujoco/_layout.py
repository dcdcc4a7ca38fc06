"""The package's import graph, lazy imports included: layers, upward edges and cycles.

The package is layered, from the bottom up, as :data:`LAYERS` says. A module may import any module of its
own layer or below; an import of a higher layer is an *upward edge*. Every import counts, the ones inside
functions too (a lazy import still couples two modules; it only hides the coupling from a reader and from
a check that reads top-level imports). ``tests/test_layout.py`` holds the package to it and
``python -m fuzzy_mujoco._layout`` prints the figures.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass, field
from pathlib import Path

PKG = Path(__file__).resolve().parent

LAYERS: tuple[tuple[str, ...], ...] = (
    (
        "errors",
        "keys",
        "jit",
        "jit_codegen",
        "cfuncs",
        "plugin_origin",
        "registry",
        "process_exit",
        "isolated_child",
        "_layout",
    ),
    ("paper",),
    ("io",),
    ("plants", "controllers"),
    ("sim",),
    ("config",),
    ("viz",),
    ("api", "study"),
    ("cli", "__init__", "__main__"),
)
"""Top-level modules and subpackages, bottom first. ``io`` (metrics, series, the sign report) sits below the
plants and the engine that feed it; ``config`` sits above ``sim``: the loader builds the stages' typed
parameters, so it knows the stages, not the other way round."""


WHY_NINE = """\
Issue 18 counted 13 layers for the 15 top-level modules and packages of the time; `fuzzy_mujoco._layout.LAYERS` declares
9, and the checks hold every module to them (every import counts: lazy ones, and modules imported by name
through `importlib.import_module` or a registry's built-ins module). Layers were merged where a boundary
carried no rule, and kept where it does:

- **Merged.** Layer 0 holds every leaf that imports nothing but `errors` and its neighbours (`errors`,
  `keys`, `jit`, `cfuncs`, `plugin_origin`, `registry`, `_layout`): one layer each would order
  modules that do not depend on one another and forbid nothing that matters. `plants` and `controllers`
  share a layer: both are plugins on the same footing, and the model-based baselines read eq. 76 / 79 from
  the plant modules (never the other way). `api` and `study` share one: `fm.sweep` is the study's
  driver seen through the API, and the study reads the API's config and catalog helpers; they are one
  public surface. `cli`, `__init__` and `__main__` share the top.
- **Kept.** `paper` (the maths) imports no MuJoCo and no config, so it is testable alone against the
  paper. `io` (metrics, series, the sign report) sits below the plants and the chain that feed it.
  `sim` sits below `config`: the loader builds the stages' typed parameters, so it knows the stages,
  not the other way round (the raw-dict coupling issue 18 removes). `viz` reads resolved configs, so it
  sits above `config`; the API, the studies and the CLI are on top. Merging any two of these would let
  an edge the design forbids (`sim` → `config.loader`, say) pass the check unseen.

The remaining upward edges are listed under Figures (at most 2 allowed); the only cycles allowed are a
registry's own (its built-ins module imports the built-in classes, which register themselves)."""
"""Why :data:`LAYERS` has 9 layers (issue 18 asked): printed in docs/architecture.md."""


@dataclass
class Graph:
    """Module-level import edges of the package (``a -> b``: module a imports module b)."""

    modules: dict[str, Path]
    edges: dict[str, set[str]] = field(default_factory=dict)

    def top(self, module: str) -> str:
        """The top-level module or subpackage of a dotted module name (``sim.chain`` -> ``sim``)."""
        return module.split(".", 1)[0] if module else "__init__"

    def layer(self, module: str) -> int:
        top = self.top(module)
        for i, names in enumerate(LAYERS):
            if top in names:
                return i
        raise KeyError(f"{module}: not in _layout.LAYERS")

    def upward(self) -> list[tuple[str, str]]:
        """Edges from a module to a module of a higher layer."""
        return sorted((a, b) for a, bs in self.edges.items() for b in bs if self.layer(b) > self.layer(a))

    def cycles(self) -> list[list[str]]:
        """Strongly connected components with more than one module (Tarjan), each sorted."""
        index: dict[str, int] = {}
        low: dict[str, int] = {}
        stack: list[str] = []
        on: set[str] = set()
        out: list[list[str]] = []
        counter = [0]

        def visit(v: str) -> None:
            index[v] = low[v] = counter[0]
            counter[0] += 1
            stack.append(v)
            on.add(v)
            for w in sorted(self.edges.get(v, ())):
                if w not in index:
                    visit(w)
                    low[v] = min(low[v], low[w])
                elif w in on:
                    low[v] = min(low[v], index[w])
            if low[v] == index[v]:
                comp = []
                while True:
                    w = stack.pop()
                    on.discard(w)
                    comp.append(w)
                    if w == v:
                        break
                if len(comp) > 1:
                    out.append(sorted(comp))

        sys.setrecursionlimit(max(sys.getrecursionlimit(), 10_000))
        for v in sorted(self.modules):
            if v not in index:
                visit(v)
        return sorted(out)


def modules(pkg: Path = PKG) -> dict[str, Path]:
    """Dotted names below the package (``sim.chain``; ``""`` for the package's ``__init__``) to their files."""
    out = {}
    for path in sorted(pkg.rglob("*.py")):
        parts = list(path.relative_to(pkg).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        out[".".join(parts)] = path
    return out


def _resolve(node: ast.ImportFrom, here: str, is_pkg: bool) -> str | None:
    """The absolute dotted name (below the package) an ``import from`` names, or None outside it."""
    if node.level == 0:
        mod = node.module or ""
        if mod == PKG.name:
            return ""
        return mod[len(PKG.name) + 1 :] if mod.startswith(PKG.name + ".") else None
    base = here.split(".") if here else []
    if not is_pkg:
        base = base[:-1]
    base = base[: len(base) - (node.level - 1)] if node.level > 1 else base
    return ".".join([*base, *([node.module] if node.module else [])])


def imports_of(path: Path, here: str, mods: dict[str, Path]) -> set[str]:
    """Modules of the package that ``path`` imports anywhere (functions included; TYPE_CHECKING blocks not),
    by an import statement or by name (:data:`BY_NAME`)."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skip: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skip.update(id(n) for b in node.body for n in ast.walk(b))
    found: set[str] = set()
    is_pkg = path.name == "__init__.py"
    for node in ast.walk(tree):
        if id(node) in skip:
            continue
        names: list[str] = []
        if isinstance(node, ast.Import):
            names = [a.name[len(PKG.name) + 1 :] for a in node.names if a.name.startswith(PKG.name + ".")]
        elif isinstance(node, ast.ImportFrom):
            base = _resolve(node, here, is_pkg)
            if base is not None:
                names = [base] + [f"{base}.{a.name}" if base else a.name for a in node.names]
        elif isinstance(node, ast.Call) and _call_name(node) in BY_NAME:
            names = [
                a.value[len(PKG.name) + 1 :]
                for a in node.args
                if isinstance(a, ast.Constant) and isinstance(a.value, str) and a.value.startswith(PKG.name + ".")
            ]
        for n in names:
            if n in mods:
                found.add(n)
    return found


BY_NAME = ("import_module", "Registry")
"""Calls whose string arguments import a module by name: ``importlib.import_module("fuzzy_mujoco.x")`` and a
:class:`~fuzzy_mujoco.registry.Registry`'s built-ins module. They count as imports (the registry's own cycle
would otherwise hide in a string); a name computed at run time cannot be seen and is not counted."""


def _call_name(node: ast.Call) -> str:
    f = node.func
    return f.attr if isinstance(f, ast.Attribute) else (f.id if isinstance(f, ast.Name) else "")


def graph(pkg: Path = PKG) -> Graph:
    """The import graph; an edge to one's own parent packages is left out (Python runs them first anyway)."""
    mods = modules(pkg)
    g = Graph(mods)
    for m, p in mods.items():
        parents = {".".join(m.split(".")[:i]) for i in range(len(m.split(".")))} if m else set()
        g.edges[m] = imports_of(p, m, mods) - parents - {m}
    return g


def long_modules(pkg: Path = PKG, limit: int = 400) -> list[tuple[str, int]]:
    """Modules over ``limit`` lines."""
    out = []
    for m, p in modules(pkg).items():
        n = len(p.read_text(encoding="utf-8").splitlines())
        if n > limit:
            out.append((m or "__init__", n))
    return out


def wide_functions(pkg: Path = PKG, limit: int = 10) -> list[tuple[str, int]]:
    """Functions taking more than ``limit`` parameters (``self``/``cls`` not counted)."""
    out = []
    for m, p in modules(pkg).items():
        for node in ast.walk(ast.parse(p.read_text(encoding="utf-8"))):
            if isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                a = node.args
                names = [x.arg for x in a.posonlyargs + a.args + a.kwonlyargs]
                n = len([x for x in names if x not in ("self", "cls")]) + bool(a.vararg) + bool(a.kwarg)
                if n > limit:
                    out.append((f"{m}.{node.name}", n))
    return out


PIPE = "\\|"  # a literal | inside a Markdown table cell


def first_line(path: Path) -> str:
    """The first line of a module's docstring ('' without one)."""
    doc = ast.get_docstring(ast.parse(path.read_text(encoding="utf-8"))) or ""
    return doc.strip().splitlines()[0] if doc.strip() else ""


def markdown(pkg: Path = PKG) -> str:
    """docs/architecture.md's module map: each layer, bottom first, its modules and their docstrings' first
    lines, and the figures of :func:`main` (``python -m fuzzy_mujoco._layout --markdown``)."""
    g = graph(pkg)
    out = [
        "# Architecture: the module map and the import layers",
        "",
        "Generated by `python -m fuzzy_mujoco._layout --markdown > docs/architecture.md` (a test checks it is",
        "current). Layers bottom first: a module may import its own layer and those below it; every import",
        "counts, the ones inside functions too.",
        "",
    ]
    for i, names in enumerate(LAYERS):
        out += [f"## Layer {i}: {', '.join(names)}", "", "| module | what it is |", "| --- | --- |"]
        for m in sorted(g.modules):
            if g.top(m) in names:
                name = f"fuzzy_mujoco.{m}" if m else "fuzzy_mujoco"
                doc = first_line(g.modules[m]).replace("|", PIPE)
                out.append(f"| `{name}` | {doc} |")
        out.append("")
    out += ["## Why 9 layers", "", WHY_NINE, ""]
    n_edges = sum(len(v) for v in g.edges.values())
    out += ["## Figures", "", f"- {len(g.modules)} modules in {len(LAYERS)} layers, {n_edges} import edges."]
    out.append(
        f"- Upward edges ({len(g.upward())}): " + ("; ".join(f"`{a}` → `{b}`" for a, b in g.upward()) or "none") + "."
    )
    cyc = g.cycles()
    out.append(f"- Cycles ({len(cyc)}): " + ("; ".join(" ↔ ".join(f"`{m}`" for m in c) for c in cyc) or "none") + ".")
    return "\n".join(out) + "\n"


def main() -> int:
    if "--markdown" in sys.argv[1:]:
        sys.stdout.write(markdown())
        return 0
    g = graph()
    n_edges = sum(len(v) for v in g.edges.values())
    print(f"{len(g.modules)} modules in {len(LAYERS)} layers, {n_edges} import edges")
    up = g.upward()
    print(f"{len(up)} upward edges:")
    for a, b in up:
        print(f"  {a} -> {b}")
    cyc = g.cycles()
    print(f"{len(cyc)} cycles:")
    for c in cyc:
        print(f"  {len(c)} modules: {', '.join(c)}")
    print("modules over 400 lines:", long_modules() or "none")
    print("functions over 10 parameters:", wide_functions() or "none")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
