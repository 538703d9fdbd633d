"""The layers of the tree: no module imports a layer above its own, and no modules import
each other in a cycle (imports under ``if TYPE_CHECKING:`` are for the type checker only).

From the bottom: the data layer (``gpat_env.data``), then the planners (``planner``) and the
robots (``robots``, which import no data), the simulation (``gpat_env.sim``), the evaluation
(``gpat_env.evaluation``) and the command line with the package's registration on top.
"""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
PACKAGES = ("gpat_env", "planner", "robots")

# layer of a module by its longest matching prefix, and the layers each may import
LAYERS = {
    "gpat_env.data": "data",
    "planner": "planners",
    "robots": "robots",
    "gpat_env.sim": "simulation",
    "gpat_env.evaluation": "evaluation",
    "gpat_env.cli": "top",
    "gpat_env": "top",  # the package's __init__: it registers the env
}
MAY_IMPORT = {
    "data": {"data"},
    "planners": {"data", "planners"},
    "robots": {"robots"},
    "simulation": {"data", "robots", "simulation"},
    "evaluation": {"data", "planners", "robots", "simulation", "evaluation"},
    "top": {"data", "planners", "robots", "simulation", "evaluation", "top"},
}


def layer_of(module: str) -> str:
    for prefix in sorted(LAYERS, key=len, reverse=True):
        if module == prefix or module.startswith(prefix + "."):
            return LAYERS[prefix]
    raise KeyError(module)


def module_name(path: Path) -> str:
    parts = path.relative_to(ROOT).with_suffix("").parts
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def _type_checking_only(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (
        isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING"
    )


def imports_of(path: Path, known: set[str]) -> set[str]:
    """The project modules ``path`` imports at run time (at its top or inside functions)."""
    found: set[str] = set()

    def visit(node: ast.AST) -> None:
        if isinstance(node, ast.If) and _type_checking_only(node):
            for child in node.orelse:
                visit(child)
            return
        if isinstance(node, ast.Import):
            found.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.add(node.module)
            found.update(f"{node.module}.{alias.name}" for alias in node.names)
        for child in ast.iter_child_nodes(node):
            visit(child)

    visit(ast.parse(path.read_text()))
    return {name for name in found if name in known}


def module_graph() -> dict[str, set[str]]:
    paths = [p for package in PACKAGES for p in (ROOT / package).rglob("*.py")]
    known = {module_name(p) for p in paths}
    return {module_name(p): imports_of(p, known) - {module_name(p)} for p in paths}


GRAPH = module_graph()


def test_every_module_has_a_layer() -> None:
    for module in GRAPH:
        assert layer_of(module) in MAY_IMPORT, module


@pytest.mark.parametrize("module", sorted(GRAPH))
def test_no_module_imports_a_layer_above_its_own(module: str) -> None:
    layer = layer_of(module)
    upward = sorted(d for d in GRAPH[module] if layer_of(d) not in MAY_IMPORT[layer])
    assert not upward, f"{module} ({layer}) imports {upward} from above its layer"


def test_no_import_cycle() -> None:
    """Depth-first search over the module graph (a package's ``__init__`` counts as the
    package module); a back edge is a cycle."""
    state: dict[str, int] = {}  # 1: on the stack, 2: done
    stack: list[str] = []

    def visit(module: str) -> None:
        state[module] = 1
        stack.append(module)
        for dependency in sorted(GRAPH[module]):
            if state.get(dependency) == 1:
                cycle = stack[stack.index(dependency):] + [dependency]
                pytest.fail("import cycle: " + " -> ".join(cycle))
            if dependency not in state:
                visit(dependency)
        stack.pop()
        state[module] = 2

    for module in sorted(GRAPH):
        if module not in state:
            visit(module)


def test_the_walk_sees_an_upward_import(tmp_path: Path) -> None:
    """The check itself: a data module importing the simulation is caught, a type-only import
    is not, and an import inside a function is."""
    source = tmp_path / "m.py"
    source.write_text(
        "from typing import TYPE_CHECKING\n"
        "if TYPE_CHECKING:\n    from gpat_env.sim.env import GPATAssemblyEnv\n"
        "def f():\n    from planner.plan import Plan\n"
    )
    found = imports_of(source, set(GRAPH) | {"gpat_env.sim.env.GPATAssemblyEnv"})
    assert found == {"planner.plan"}
    assert "planners" not in MAY_IMPORT[layer_of("gpat_env.data.sample")]
