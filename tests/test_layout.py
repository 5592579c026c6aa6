"""The package's layout: no import cycle, no module over the size limit."""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "gjmctl"
#: Lines per module at most (the style guide's "about 400").
MODULE_LINES = 400


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    """gjmctl modules ``path`` imports, anywhere in it (lazy imports too), type-checking-only
    imports excluded."""
    tree = ast.parse(path.read_text(encoding="utf-8"))
    skipped: set[int] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.If) and "TYPE_CHECKING" in ast.unparse(node.test):
            skipped.update(id(child) for child in ast.walk(node))
    found = set()
    for node in ast.walk(tree):
        if id(node) in skipped:
            continue
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
    return {name for name in found if name.startswith("gjmctl")}


def test_the_import_graph_has_no_cycle():
    modules = {_module_name(path): path for path in PACKAGE.rglob("*.py")}
    graph = {
        name: {other for other in _imports(path) if other in modules and other != name}
        for name, path in modules.items()
    }
    # A package's __init__ re-exports its modules: an edge into a package means its modules.
    done: set[str] = set()

    def visit(name: str, trail: list[str]) -> None:
        if name in trail:
            cycle = [*trail[trail.index(name) :], name]
            raise AssertionError("import cycle: " + " -> ".join(cycle))
        if name in done:
            return
        for other in graph[name]:
            if other == "gjmctl" or name.startswith(other + "."):
                continue  # a module importing its own package's __init__ is not a cycle
            visit(other, [*trail, name])
        done.add(name)

    for name in sorted(graph):
        visit(name, [])
    assert len(graph) > 40  # the scan found the package


def test_no_module_is_over_the_size_limit():
    sizes = {
        str(path.relative_to(PACKAGE.parent)): len(path.read_text(encoding="utf-8").splitlines())
        for path in PACKAGE.rglob("*.py")
    }
    assert {path: lines for path, lines in sizes.items() if lines > MODULE_LINES} == {}


def _package_of(module: str) -> str:
    """The subpackage (``gjmctl.design``), or the module itself for a top-level one."""
    return ".".join(module.split(".")[:2])


def _upward(name: str, other: str) -> bool:
    """``name`` importing ``other`` reaches above its layer (only the checks below)."""
    if other.startswith("gjmctl.cli"):  # the top: only it and ``python -m gjmctl`` use it
        return _package_of(name) not in ("gjmctl.cli", "gjmctl.__main__")
    return other.startswith("gjmctl.viz") and _package_of(name) in ("gjmctl.design", "gjmctl.sweep")


def test_the_command_line_is_the_top_layer():
    """Nothing imports the command line but ``python -m gjmctl``; design/ and sweep/ import
    nothing from viz/ (their figures are drawn by the command line or the user)."""
    modules = {_module_name(path): path for path in PACKAGE.rglob("*.py")}
    upward = {
        (name, other)
        for name, path in modules.items()
        for other in _imports(path)
        if _upward(name, other)
    }
    assert "gjmctl.cli.design" in modules and "gjmctl.design.suggest" in modules
    assert upward == set()
