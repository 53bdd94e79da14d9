"""The packages import downwards only: groups → search → tsvdag → render (README "Layout").

Every import counts, also those inside functions, read from the source with ``ast``.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("groups", "search", "tsvdag", "render")
# What each package may import from the others. The command line (tsvdag/cli*.py) is the one
# part of tsvdag above render until it moves out of the core package.
ALLOWED = {
    "groups": set(),
    "search": {"groups"},
    "tsvdag": {"groups", "search"},
    "render": {"groups", "search", "tsvdag"},
}
COMMAND_LINE = {"tsvdag/cli.py", "tsvdag/cli_render.py"}


def _imports(path: Path) -> set[str]:
    """Top-level project packages that the module at ``path`` imports, anywhere in it."""
    out = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        else:
            continue
        out |= {n.split(".")[0] for n in names} & set(PACKAGES)
    return out


def _modules(package: str) -> list[Path]:
    return sorted((ROOT / package).glob("*.py"))


@pytest.mark.parametrize("package", PACKAGES)
def test_packages_import_downwards_only(package):
    bad = {}
    for path in _modules(package):
        rel = str(path.relative_to(ROOT))
        allowed = ALLOWED[package] | {package} | ({"render"} if rel in COMMAND_LINE else set())
        if extra := _imports(path) - allowed:
            bad[rel] = sorted(extra)
    assert not bad, f"imports against the layering: {bad}"


def test_the_checker_sees_imports_inside_functions(tmp_path):
    module = tmp_path / "m.py"
    module.write_text("def f():\n    from render.traverse import trace\n    import search.canonical\n")
    assert _imports(module) == {"render", "search"}


def _module_graph() -> dict[str, set[str]]:
    """Module -> project modules it imports (``from pkg import mod`` names the submodule)."""
    paths = {(f"{pkg}.{p.stem}" if p.stem != "__init__" else pkg): p for pkg in PACKAGES for p in _modules(pkg)}
    graph = {}
    for name, path in paths.items():
        deps = set()
        for node in ast.walk(ast.parse(path.read_text(), str(path))):
            if isinstance(node, ast.Import):
                deps |= {a.name for a in node.names}
            elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                for a in node.names:
                    full = f"{node.module}.{a.name}"
                    deps.add(full if full in paths else node.module)
        graph[name] = {d for d in deps if d in paths and d != name}
    return graph


def _cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One import cycle of ``graph`` (depth-first search), or None."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(v: str) -> list[str] | None:
        state[v] = 1
        path.append(v)
        for w in sorted(graph[v]):
            if state.get(w) == 1:
                return path[path.index(w) :] + [w]
            if w not in state and (found := visit(w)):
                return found
        state[v] = 2
        path.pop()
        return None

    for v in sorted(graph):
        if v not in state and (found := visit(v)):
            return found
    return None


def test_no_import_cycle_between_modules():
    assert _cycle(_module_graph()) is None, " -> ".join(_cycle(_module_graph()))


def test_the_cycle_finder_finds_a_cycle():
    assert _cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert _cycle({"a": {"b"}, "b": set()}) is None
