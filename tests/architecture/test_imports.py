"""The import graph of ``src/cinecam`` runs one way: from the commands down to the geometry.

Every ``import cinecam...`` in the package, at module level or inside a function, is an edge;
each top-level module or sub-package sits on a layer, and an edge may only point to a lower
layer or stay within its own package. The graph of modules has no cycle.
"""

from __future__ import annotations

import ast
from pathlib import Path

import cinecam

PACKAGE = Path(cinecam.__file__).parent

#: Lowest first. A module may import from its own package and from lower layers only.
LAYERS = [
    {"errors", "atomic", "structured_files"},
    {"geometry"},
    {"data"},
    {"text", "diffusion"},
    {"model"},
    {"train", "pipeline"},
    {"eval", "export"},
    {"sequence", "viz"},
    {"commands"},
    {"cli", "__init__"},
]
LAYER = {name: k for k, names in enumerate(LAYERS) for name in names}


def _module_name(path: Path) -> str:
    parts = path.relative_to(PACKAGE.parent).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _imports(path: Path) -> set[str]:
    found = set()
    for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
        elif isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        else:
            continue
        found.update(n for n in names if n == "cinecam" or n.startswith("cinecam."))
    return found


def _graph() -> dict[str, set[str]]:
    return {_module_name(p): _imports(p) for p in PACKAGE.rglob("*.py")}


def _part(module: str) -> str:
    """The layer key of a module: its top-level module or sub-package under cinecam."""
    parts = module.split(".")
    return parts[1] if len(parts) > 1 else "__init__"


def test_every_part_of_the_package_has_a_layer():
    parts = {_part(m) for m in _graph()}
    assert parts <= set(LAYER), f"modules with no layer: {sorted(parts - set(LAYER))}"


def test_no_import_points_up_a_layer():
    upward = sorted(
        f"{a} -> {b}"
        for a, bs in _graph().items()
        for b in bs
        if _part(a) != _part(b) and LAYER[_part(b)] > LAYER[_part(a)]
    )
    assert not upward, "imports against the data flow:\n" + "\n".join(upward)


def test_the_module_graph_has_no_cycle():
    graph = _graph()
    modules = set(graph)

    def resolve(name: str) -> str | None:  # "cinecam.a.b.c" may name an object in cinecam.a.b
        while name and name not in modules:
            name = name.rpartition(".")[0]
        return name or None

    edges = {a: {r for b in bs if (r := resolve(b)) and r != a} for a, bs in graph.items()}
    # a package's __init__ re-exports its modules: an edge from a package to its own module and
    # back from that module to a sibling through the package is not a cycle of the code
    edges = {
        a: {b for b in bs if not b.startswith(a + ".")} if a in modules else bs
        for a, bs in edges.items()
    }
    state: dict[str, int] = {}
    stack: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        stack.append(node)
        for nxt in sorted(edges.get(node, ())):
            if state.get(nxt) == 1:
                return stack[stack.index(nxt) :] + [nxt]
            if nxt not in state and (cycle := visit(nxt)):
                return cycle
        stack.pop()
        state[node] = 2
        return None

    for node in sorted(edges):
        if node not in state and (cycle := visit(node)):
            raise AssertionError("import cycle: " + " -> ".join(cycle))


def test_argument_parsing_lives_under_commands():
    users = sorted(
        _module_name(p)
        for p in PACKAGE.rglob("*.py")
        if "argparse"
        in {
            a.name
            for n in ast.walk(ast.parse(p.read_text()))
            if isinstance(n, ast.Import)
            for a in n.names
        }
        and not _module_name(p).startswith(("cinecam.commands", "cinecam.cli"))
    )
    assert not users, f"argparse outside cinecam.commands: {users}"
