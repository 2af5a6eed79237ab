"""The package's layout: no module imports another in a circle, and imports point one way.

The imports are read with `ast` from the source files, not from ``sys.modules``, so every import
counts: at module level, inside a function (imported on first use) and under ``TYPE_CHECKING``.
A circle among type-only imports is still a circle in the design, even though Python would run.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

import twowheel_mj

PACKAGE = "twowheel_mj"
ROOT = Path(twowheel_mj.__file__).resolve().parent

LAYERS = {
    "utils": 0,
    "analytic": 1,
    "physics": 2,
    "render": 3,
    "control": 4,
    "study": 4,
    "paper": 5,
    "commands": 6,
    "cli": 7,
    "__main__": 8,
}
"""Each top-level part of the package and its layer: a module may import its own layer's part
and parts of lower layers only. Control and study share a layer and import neither of each other
(peers); the package's own ``__init__`` (the public names) is above everything."""


def module_name(path: Path, root: Path = ROOT) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def imports_of(path: Path, modules: set[str], root: Path = ROOT) -> set[str]:
    """The package's modules that the file at ``path`` imports, anywhere in it.

    ``from a.b import c`` imports module ``a.b.c`` when that is a module, else the module ``a.b``.
    """
    name = module_name(path, root)
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), filename=str(path))):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package.split(".")[: len(package.split(".")) - node.level + 1]
                origin = ".".join(base + ([node.module] if node.module else []))
            else:
                origin = node.module or ""
            for alias in node.names:
                child = f"{origin}.{alias.name}"
                found.add(child if child in modules else origin)
    return {m for m in found if m in modules and m != name}


def import_graph(root: Path = ROOT) -> dict[str, set[str]]:
    """Module -> the package's modules it imports."""
    files = {module_name(p, root): p for p in root.rglob("*.py")}
    return {name: imports_of(path, set(files), root) for name, path in files.items()}


def circles(graph: dict[str, set[str]]) -> list[list[str]]:
    """The strongly connected components with more than one module (Tarjan's algorithm)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    on_stack: set[str] = set()
    found: list[list[str]] = []

    def visit(v: str) -> None:
        index[v] = low[v] = len(index)
        stack.append(v)
        on_stack.add(v)
        for w in sorted(graph[v]):
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                on_stack.discard(w)
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                found.append(sorted(component))

    for v in sorted(graph):
        if v not in index:
            visit(v)
    return found


def part_of(module: str) -> str | None:
    """The top-level part (subpackage or module) a module belongs to; None for the package."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else None


def upward_imports(graph: dict[str, set[str]]) -> list[str]:
    """Imports that point up the layers, or across between the peers control and study."""
    wrong = []
    for module, targets in graph.items():
        here = part_of(module)
        if here is None:
            continue  # the package's __init__: the public names, above every layer
        for target in targets:
            there = part_of(target)
            if there is None:
                wrong.append(f"{module} imports the package's __init__ ({target})")
            elif there != here and LAYERS[there] >= LAYERS[here]:
                wrong.append(f"{module} (layer {LAYERS[here]}) imports {target} ({LAYERS[there]})")
    return sorted(wrong)


def test_every_part_has_a_layer():
    parts = {part_of(m) for m in import_graph()} - {None}
    assert parts == set(LAYERS), "a new subpackage needs its layer in LAYERS (and the README)"


def test_no_import_circle():
    found = circles(import_graph())
    assert not found, "import circles: " + "; ".join(" <-> ".join(c) for c in found)


def test_imports_point_down_the_layers():
    wrong = upward_imports(import_graph())
    assert not wrong, "\n".join(wrong)


def test_every_subpackage_says_what_it_holds_and_may_import():
    for init in ROOT.glob("*/__init__.py"):
        doc = ast.get_docstring(ast.parse(init.read_text())) or ""
        assert "Holds" in doc or init.parent.name == "commands", f"{init}: say what it holds"
        assert "May import" in doc or init.parent.name == "commands", f"{init}: and its imports"


@pytest.fixture
def planted(tmp_path):
    """A copy of the package's layout in which one analytic module imports the physics back."""
    copy = tmp_path / PACKAGE
    for path in ROOT.rglob("*.py"):
        target = copy / path.relative_to(ROOT)
        target.parent.mkdir(parents=True, exist_ok=True)
        target.write_text(path.read_text())
    return copy


def test_a_planted_circle_is_found(planted):
    kinematics = planted / "analytic" / "kinematics.py"
    kinematics.write_text(kinematics.read_text() + "\n\ndef _late():\n"
                          "    from twowheel_mj.physics import sim  # noqa: F401\n")  # fmt: skip
    graph = import_graph(planted)
    assert any(
        "twowheel_mj.analytic.kinematics" in c and "twowheel_mj.physics.sim" in c
        for c in circles(graph)
    )
    assert "twowheel_mj.analytic.kinematics (layer 1) imports twowheel_mj.physics.sim (2)" in (
        upward_imports(graph)
    )


def test_a_planted_type_only_circle_is_found(planted):
    """A circle through ``TYPE_CHECKING`` (the kind issue 19 found twice) counts too."""
    store = planted / "study" / "sweep_store.py"
    planted_import = "    from twowheel_mj.study.sweep import run_sweep  # noqa: F401\n"
    store.write_text(store.read_text() + "\nfrom typing import TYPE_CHECKING\n\nif TYPE_CHECKING:\n"
                     + planted_import)  # fmt: skip
    assert any("twowheel_mj.study.sweep_store" in c for c in circles(import_graph(planted)))


def test_a_peer_import_is_refused(planted):
    env = planted / "control" / "env.py"
    env.write_text(env.read_text() + "\nfrom twowheel_mj.study import slip  # noqa: F401\n")
    assert "twowheel_mj.control.env (layer 4) imports twowheel_mj.study.slip (4)" in (
        upward_imports(import_graph(planted))
    )
