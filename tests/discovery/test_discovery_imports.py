"""Discovery's modules import one way: no cycle among them, counting imports inside functions too, and no
private name imported from another module."""
from __future__ import annotations

import ast
import importlib
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[2] / "discovery"


def _module_name(path: Path, root: Path) -> str:
    parts = list(path.relative_to(root.parent).with_suffix("").parts)
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def import_graph(sources: dict[str, str], packages: set[str]) -> tuple[dict[str, set[str]], list[str]]:
    """Edges module -> discovery modules it imports anywhere in its body, and every private name imported.

    `sources` maps module names to their text; `packages` are the names that are packages (an
    `__init__.py`), against which relative imports resolve to themselves instead of their parent.
    """
    graph: dict[str, set[str]] = {name: set() for name in sources}
    private = []
    for name, text in sources.items():
        here = name if name in packages else name.rsplit(".", 1)[0]
        for node in ast.walk(ast.parse(text)):
            if isinstance(node, ast.Import):
                targets = [(a.name, None) for a in node.names]
            elif isinstance(node, ast.ImportFrom):
                base = here
                for _ in range(node.level - 1):
                    base = base.rsplit(".", 1)[0]
                mod = (f"{base}.{node.module}" if node.module else base) if node.level else node.module
                targets = [(f"{mod}.{a.name}", a.name) if f"{mod}.{a.name}" in sources else (mod, a.name)
                           for a in node.names]
            else:
                continue
            for target, imported in targets:
                if target in sources and target != name:
                    graph[name].add(target)
                    if imported and imported.startswith("_") and not target.endswith(f".{imported}"):
                        private.append(f"{name} imports {imported} from {target}")
    return graph, private


def cycles(graph: dict[str, set[str]]) -> list[list[str]]:
    """Every cycle found by a depth-first search (each reported once, from where it was entered)."""
    found, state = [], {}

    def visit(node: str, path: list[str]) -> None:
        state[node] = "open"
        for nxt in sorted(graph[node]):
            if state.get(nxt) == "open":
                found.append(path[path.index(nxt):] + [nxt])
            elif nxt not in state:
                visit(nxt, path + [nxt])
        state[node] = "done"

    for node in sorted(graph):
        if node not in state:
            visit(node, [node])
    return found


def _discovery_sources() -> tuple[dict[str, str], set[str]]:
    files = sorted(PACKAGE.rglob("*.py"))
    sources = {_module_name(p, PACKAGE): p.read_text(encoding="utf-8") for p in files}
    packages = {_module_name(p, PACKAGE) for p in files if p.name == "__init__.py"}
    return sources, packages


@pytest.mark.parametrize("module", sorted(_discovery_sources()[0]))
def test_every_discovery_module_imports(module):
    importlib.import_module(module)


def test_discovery_import_graph_has_no_cycle_and_no_private_import():
    graph, private = import_graph(*_discovery_sources())
    assert "discovery.extend" in graph["discovery.discover"]  # the graph sees the package's own imports
    assert cycles(graph) == []
    assert private == []


def test_a_cycle_hidden_in_a_function_is_found():
    """The check itself: a function-local import that closes a cycle, and a private name, are caught."""
    sources = {"pkg": "", "pkg.a": "from .b import g\n",
               "pkg.b": "def g():\n    from . import c\n", "pkg.c": "from .a import _f\n"}
    graph, private = import_graph(sources, {"pkg"})
    assert cycles(graph) == [["pkg.a", "pkg.b", "pkg.c", "pkg.a"]]
    assert private == ["pkg.c imports _f from pkg.a"]
