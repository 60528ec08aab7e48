"""The package's structure, read from its source: no import circle anywhere, recognition's
layers import only downwards, the library never reaches up into the command line, only viz
imports rerun, and no module is too long to read at once."""

from __future__ import annotations

import ast
from functools import cache
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "simgesture"
MAX_LINES = 500

# recognition's sub-packages, lowest first: a module may import its own layer and those below
LAYERS = ("data", "model", "deploy", "decisions", "evaluation", "training")


def module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


@cache
def modules() -> dict[str, Path]:
    return {module_name(p): p for p in PACKAGE.rglob("*.py")}


def imported(name: str) -> set[str]:
    """Every module ``name`` imports, at its top or inside a function: simgesture modules by
    their name, others by their top-level package."""
    path = modules()[name]
    package = name if path.name == "__init__.py" else name.rpartition(".")[0]
    found: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.Import):
            found |= {alias.name for alias in node.names}
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                anchor = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*anchor, *([node.module] if node.module else [])])
            found.add(base)
            found |= {f"{base}.{a.name}" for a in node.names if f"{base}.{a.name}" in modules()}
    return {
        m if m.startswith("simgesture") else m.partition(".")[0]
        for m in found
        if m and (not m.startswith("simgesture") or m in modules())
    }


def graph() -> dict[str, set[str]]:
    """simgesture's import graph; a module's import of its own parent package left out."""
    return {
        name: {m for m in imported(name) if m in modules() and not name.startswith(m + ".")}
        - {name}
        for name in modules()
    }


def circles(edges: dict[str, set[str]]) -> list[set[str]]:
    """The strongly connected components of more than one module (Tarjan)."""
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    found: list[set[str]] = []

    def visit(node: str) -> None:
        index[node] = low[node] = len(index)
        stack.append(node)
        for other in edges[node]:
            if other not in index:
                visit(other)
                low[node] = min(low[node], low[other])
            elif other in stack:
                low[node] = min(low[node], index[other])
        if low[node] == index[node]:
            component = set()
            while True:
                member = stack.pop()
                component.add(member)
                if member == node:
                    break
            if len(component) > 1:
                found.append(component)

    for node in edges:
        if node not in index:
            visit(node)
    return found


def test_no_import_circle_anywhere_in_the_package() -> None:
    assert circles(graph()) == []


def test_the_circle_finder_finds_a_circle() -> None:
    assert circles({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": {"a"}}) == [{"a", "b", "c"}]


def layer(name: str) -> int | None:
    parts = name.split(".")
    if len(parts) > 2 and parts[1] == "recognition" and parts[2] in LAYERS:
        return LAYERS.index(parts[2])
    return None


def test_recognition_layers_import_only_downwards() -> None:
    upward = [
        f"{name} -> {other}"
        for name, others in graph().items()
        if layer(name) is not None
        for other in others
        if layer(other) is not None and layer(other) > layer(name)
    ]
    assert upward == []


def test_the_library_never_imports_the_command_line() -> None:
    reaching_up = [
        f"{name} -> {other}"
        for name, others in graph().items()
        if not name.startswith("simgesture.cli")
        for other in others
        if other.startswith("simgesture.cli")
    ]
    assert reaching_up == []


def test_only_viz_imports_rerun() -> None:
    outside = sorted(
        name
        for name in modules()
        if "rerun" in imported(name) and not name.startswith("simgesture.viz")
    )
    assert outside == []
    assert any("rerun" in imported(name) for name in modules())  # the check can see it


def test_every_module_is_short_enough_to_read_at_once() -> None:
    lengths = {name: len(path.read_text().splitlines()) for name, path in modules().items()}
    too_long = {name: n for name, n in lengths.items() if n > MAX_LINES}
    assert too_long == {}, f"over {MAX_LINES} lines"
