"""The layout is the architecture: which room may import which, and no import cycle in src/."""

from __future__ import annotations

import ast
from pathlib import Path

from wpg_testing import ROOT

SRC = ROOT / "src"
PACKAGES = ("wpg_core", "wpg_msgs_py", "wpg_ros")
#: room -> the rooms it may import (itself included); the layout table of docs/design.md
ALLOWED = {
    "wpg_core": {"wpg_core"},
    "wpg_msgs_py": {"wpg_msgs_py", "wpg_core"},
    "wpg_ros.recording": {"wpg_ros.recording", "wpg_msgs_py", "wpg_core"},
    "wpg_ros.runtime": {"wpg_ros.runtime", "wpg_ros.recording", "wpg_msgs_py", "wpg_core"},
    "wpg_ros.hal": {"wpg_ros.hal", "wpg_ros.runtime", "wpg_msgs_py", "wpg_core"},
    "wpg_ros.nodes": {"wpg_ros.runtime", "wpg_ros.recording", "wpg_msgs_py", "wpg_core"},
    "wpg_ros.cli": {
        "wpg_ros.cli",
        "wpg_ros.nodes",
        "wpg_ros.hal",
        "wpg_ros.runtime",
        "wpg_ros.recording",
        "wpg_msgs_py",
        "wpg_core",
    },
}
#: ROS client libraries and message packages: never in wpg_core
ROS = (
    "rclpy",
    "rosidl",
    "builtin_interfaces",
    "std_msgs",
    "geometry_msgs",
    "sensor_msgs",
    "diagnostic_msgs",
    "trajectory_msgs",
    "visualization_msgs",
    "rosgraph_msgs",
    "rcl_interfaces",
    "mcap_ros2",
)


def module_name(path: Path) -> str:
    parts = list(path.relative_to(SRC).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _runtime_nodes(tree: ast.AST):
    """Every node of ``tree`` but those under ``if TYPE_CHECKING:`` (never imported at run
    time, so no cycle)."""
    todo = [tree]
    while todo:
        node = todo.pop()
        yield node
        for child in ast.iter_child_nodes(node):
            test = getattr(child, "test", None)
            if isinstance(child, ast.If) and "TYPE_CHECKING" in ast.unparse(test):
                todo.extend(child.orelse)
                continue
            todo.append(child)


def imports(path: Path) -> set[str]:
    """Every module ``path`` imports, anywhere in it (function-level imports too)."""
    me = module_name(path)
    package = me if path.name == "__init__.py" else me.rpartition(".")[0]
    out = set()
    for node in _runtime_nodes(ast.parse(path.read_text(encoding="utf-8"))):
        if isinstance(node, ast.Import):
            out.update(a.name for a in node.names)
        elif isinstance(node, ast.ImportFrom):
            base = node.module or ""
            if node.level:
                up = package.split(".")[: len(package.split(".")) - node.level + 1]
                base = ".".join([*up, base] if base else up)
            out.add(base)
            out.update(f"{base}.{a.name}" for a in node.names)  # `from pkg import module`
    return out


def room(module: str) -> str | None:
    for r in sorted(ALLOWED, key=len, reverse=True):
        if module == r or module.startswith(r + "."):
            return r
    return None


MODULES = {module_name(p): p for pkg in PACKAGES for p in (SRC / pkg).rglob("*.py")}


def test_every_module_is_in_a_room():
    homeless = [m for m in MODULES if room(m) is None and m != "wpg_ros"]
    assert homeless == []


def test_rooms_import_only_what_the_layout_allows():
    bad = []
    for m, path in MODULES.items():
        r = room(m)
        for imp in imports(path):
            target = room(imp)
            if r is not None and target is not None and target not in ALLOWED[r]:
                bad.append(f"{m} imports {imp}")
            if r == "wpg_core" and imp.split(".")[0] in ROS:
                bad.append(f"{m} imports {imp} (wpg_core has no ROS)")
    assert bad == []


def test_no_import_cycle_in_src():
    graph = {m: {i for i in imports(p) if i in MODULES and i != m} for m, p in MODULES.items()}
    # a package's __init__ is imported with each of its modules: not an edge back to it
    for m in graph:
        graph[m] = {i for i in graph[m] if not m.startswith(i + ".")}
    index: dict[str, int] = {}
    low: dict[str, int] = {}
    stack: list[str] = []
    cycles = []

    def visit(v: str) -> None:  # Tarjan's strongly connected components
        index[v] = low[v] = len(index)
        stack.append(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            component = []
            while True:
                w = stack.pop()
                component.append(w)
                if w == v:
                    break
            if len(component) > 1:
                cycles.append(sorted(component))

    for v in graph:
        if v not in index:
            visit(v)
    assert cycles == []


def test_the_checks_see_a_violation():
    """The import parser finds a room's imports (so the tests above can fail)."""
    found = imports(SRC / "wpg_ros" / "nodes" / "preview_controller.py")
    assert "wpg_ros.runtime.node_base" in found and "wpg_core.online" in found
