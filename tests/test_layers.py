"""The package's layers (docs/architecture.md, "Layers"): every import, lazy ones included, goes to the same layer or
a lower one, and no modules import one another in a cycle."""

from __future__ import annotations

import ast
from pathlib import Path

import human2locoman

PACKAGE = Path(human2locoman.__file__).parent
LAYERS: tuple[tuple[str, ...], ...] = (
    ("__init__", "errors", "config", "registry", "contract", "geometry", "atomic", "outdir", "embodiments", "configs"),
    ("data",),
    ("control",),
    ("sim",),
    ("teleop",),
    ("tasks",),
    ("policy",),
    ("training",),
    ("deploy",),
    ("evaluation",),
    ("experiment",),
    ("demo", "cli"),
)
"""Lowest first: each top-level module or package of ``human2locoman`` in its layer (``__init__`` holds the version
only, ``configs`` the bundled YAML files)."""
LAYER = {name: level for level, names in enumerate(LAYERS) for name in names}


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports() -> dict[str, set[str]]:
    """``{module: the package's modules it imports}`` over every ``import`` statement, at any depth."""
    modules = {module_name(path): path for path in PACKAGE.rglob("*.py")}
    graph: dict[str, set[str]] = {}
    for name, path in modules.items():
        found: set[str] = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                submodules = {f"{node.module}.{alias.name}" for alias in node.names} & set(modules)
                found.update(submodules or {node.module})
            elif isinstance(node, ast.Import):
                found.update(alias.name for alias in node.names)
        found &= set(modules) - {name}
        graph[name] = found
    return graph


def top(module: str) -> str:
    """The top-level module or package of ``human2locoman.<top>...`` (``__init__`` for the package itself)."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_every_top_level_module_has_a_layer() -> None:
    names = {top(module_name(path)) for path in PACKAGE.rglob("*.py")}
    assert sorted(names - set(LAYER)) == []


def test_no_import_goes_up_a_layer() -> None:
    upward = [
        f"{module} (layer {LAYER[top(module)]}) imports {target} (layer {LAYER[top(target)]})"
        for module, targets in sorted(imports().items())
        for target in sorted(targets)
        if LAYER[top(target)] > LAYER[top(module)]
    ]
    assert not upward, "upward imports:\n" + "\n".join(upward)


def test_no_import_cycles() -> None:
    graph = imports()
    cycles: list[list[str]] = []
    state: dict[str, int] = {}

    def visit(module: str, path: list[str]) -> None:
        state[module] = 1
        for target in sorted(graph[module]):
            if state.get(target) == 1:
                cycles.append([*path[path.index(target) :], target])
            elif target not in state:
                visit(target, [*path, target])
        state[module] = 2

    for module in sorted(graph):
        if module not in state:
            visit(module, [module])
    assert not cycles, "import cycles:\n" + "\n".join(" -> ".join(cycle) for cycle in cycles)
