"""The layout stays true (issue 16): the package's own imports, read with ``ast`` (function-
level ones included), form no circle between modules and never go from a lower stage up to
a higher one; the package root holds only ``__init__`` and ``__main__``.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "uavplan"
STAGES = ("core", "world", "planning", "mission", "link", "flight", "view", "bench", "cli")
ALLOWED_UP: set[tuple[str, str]] = set()  # (from stage, to stage) exceptions: none


def _modules() -> dict[str, Path]:
    found = {}
    for path in sorted(PACKAGE.rglob("*.py")):
        parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts = parts[:-1]
        found[".".join(parts)] = path
    return found


def _imports(name: str, path: Path, modules: dict[str, Path]) -> set[str]:
    """The package modules ``name`` imports (a ``from x import y`` of a module y counts y)."""
    package = name.split(".") if path.name == "__init__.py" else name.split(".")[:-1]
    found = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            targets = [alias.name for alias in node.names]
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                base = package[: len(package) - node.level + 1]
                module = ".".join(base + ([node.module] if node.module else []))
            else:
                module = node.module or ""
            targets = [module] + [f"{module}.{alias.name}" for alias in node.names]
        else:
            continue
        for target in targets:
            while target and target not in modules:
                target = target.rpartition(".")[0]
            if target.startswith("uavplan") and target != name:
                found.add(target)
    return found


def _graph() -> dict[str, set[str]]:
    modules = _modules()
    graph = {name: _imports(name, path, modules) for name, path in modules.items()}
    # a package's __init__ is imported on the way to any of its modules; only the root
    # package (lazy public names) and __main__ may reach down into everything
    return {name: {t for t in targets if t != "uavplan"} for name, targets in graph.items()}


def _stage(module: str) -> str | None:
    parts = module.split(".")
    return parts[1] if len(parts) > 1 and parts[1] in STAGES else None


def test_package_root_holds_only_init_and_main():
    assert sorted(p.name for p in PACKAGE.glob("*.py")) == ["__init__.py", "__main__.py"]
    stray = sorted(p.name for p in PACKAGE.iterdir() if p.is_dir() and p.name != "__pycache__"
                   and p.name not in STAGES)
    assert stray == []


def test_no_upward_import_between_stages():
    upward = []
    for module, targets in _graph().items():
        here = _stage(module)
        for target in targets:
            there = _stage(target)
            if (here and there and STAGES.index(there) > STAGES.index(here)
                    and (here, there) not in ALLOWED_UP):
                upward.append(f"{module} -> {target}")
    assert upward == []


def test_no_import_circle():
    graph = _graph()
    graph = {m: t for m, t in graph.items() if m not in ("uavplan", "uavplan.__main__")}
    circles, state = [], {}

    def visit(module: str, trail: list[str]) -> None:
        state[module] = "open"
        for target in sorted(graph.get(module, ())):
            if state.get(target) == "open":
                circles.append(" -> ".join(trail[trail.index(target):] + [module, target]
                                           if target in trail else [module, target]))
            elif target not in state:
                visit(target, trail + [module])
        state[module] = "done"

    for module in sorted(graph):
        if module not in state:
            visit(module, [])
    assert circles == []


def test_the_checker_sees_function_level_and_relative_imports(tmp_path):
    """The parser itself: a function-level relative import is an edge."""
    source = tmp_path / "m.py"
    source.write_text("def f():\n    from ..world import zones\n")
    modules = {"uavplan.world.zones": Path(), "uavplan.planning.m": source}
    assert _imports("uavplan.planning.m", source, modules) == {"uavplan.world.zones"}
