"""The layout's rules (docs/README.md): commands on top, nothing imports upward, no import cycle.

Read from the source's own import statements (every one, also those inside functions), so a
lazy import cannot slip an upward arrow past the rule."""

from __future__ import annotations

import ast
from pathlib import Path

from conftest import REPO_ROOT

SRC = REPO_ROOT / "src"
DOMAIN_PACKAGES = ("lc_ros", "vehicle_sim", "rsu_planner", "mpc_tracker")
# paretolane's rooms, lowest first: a room imports only rooms of a lower level
LEVELS = {
    "config": 0, "recording": 0, "report": 0, "peers": 0,
    "offline": 1,
    "experiments": 2, "graph": 2,
    "demo": 3, "bench": 3,
    "cli": 4,
}  # fmt: skip


def module_name(path: Path) -> str:
    parts = path.relative_to(SRC).with_suffix("").parts[1:]  # src/<package>/<package>/...
    return ".".join(parts[:-1] if parts[-1] == "__init__" else parts)


def imports_of(path: Path) -> list[tuple[int, str]]:
    found = []
    for node in ast.walk(ast.parse(path.read_text())):
        if isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            found.append((node.lineno, node.module))
            found += [(node.lineno, f"{node.module}.{alias.name}") for alias in node.names]
        elif isinstance(node, ast.Import):
            found += [(node.lineno, alias.name) for alias in node.names]
    return found


def project_modules() -> dict[str, Path]:
    return {module_name(path): path for path in SRC.glob("*/*/**/*.py") if "build" not in path.parts}


def test_the_domain_packages_never_import_paretolane():
    upward = [
        f"{path.relative_to(REPO_ROOT)}:{line}: {name}"
        for package in DOMAIN_PACKAGES
        for path in (SRC / package / package).rglob("*.py")
        for line, name in imports_of(path)
        if name == "paretolane" or name.startswith("paretolane.")
    ]
    assert upward == []


def test_only_the_commands_import_paretolane_cli():
    outside = [
        f"{path.relative_to(REPO_ROOT)}:{line}: {name}"
        for path in (SRC / "paretolane" / "paretolane").rglob("*.py")
        if "cli" not in path.relative_to(SRC / "paretolane" / "paretolane").parts
        for line, name in imports_of(path)
        if name == "paretolane.cli" or name.startswith("paretolane.cli.")
    ]
    assert outside == []


def test_every_room_of_paretolane_imports_only_lower_rooms():
    root = SRC / "paretolane" / "paretolane"
    rooms = {path.name for path in root.iterdir() if (path / "__init__.py").exists()}
    assert rooms == set(LEVELS), "a room was added or removed: give it its level here and in docs/README.md"
    assert [path.name for path in root.glob("*.py")] == ["__init__.py"], "a module outside every room"
    upward = []
    for path in root.rglob("*.py"):
        room = path.relative_to(root).parts[0]
        for line, name in imports_of(path):
            parts = name.split(".")
            target = parts[1] if parts[0] == "paretolane" and len(parts) > 1 else None
            if target in LEVELS and target != room and LEVELS[target] >= LEVELS[room]:
                upward.append(f"{path.relative_to(REPO_ROOT)}:{line}: {room} -> {parts[1]}")
    assert upward == []


def test_no_import_cycle_between_modules():
    modules = project_modules()
    graph = {
        name: {target for _, target in imports_of(path) if target in modules and target != name}
        for name, path in modules.items()
    }
    # a package's __init__ is imported with each of its modules: not an arrow of its own
    state, cycles = {}, []

    def visit(node: str, stack: list[str]) -> None:
        state[node] = "open"
        for target in sorted(graph[node]):
            if state.get(target) == "open":
                cycles.append(" -> ".join([*stack[stack.index(target) :], target]))
            elif target not in state:
                visit(target, [*stack, target])
        state[node] = "done"

    for name in sorted(graph):
        if name not in state:
            visit(name, [name])
    assert cycles == []
