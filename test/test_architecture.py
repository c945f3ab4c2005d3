"""Dependencies point one way: only whole_body_control/nodes/ may import rclpy or messages.

The core's imports are checked against an allow-list (the standard library and the libraries
named here), so a ROS package missing from a deny-list cannot slip in.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

PACKAGE = Path(__file__).resolve().parents[1] / "whole_body_control"
ROS_MODULES = {"rclpy", "std_msgs", "geometry_msgs", "sensor_msgs", "rosgraph_msgs",
               "diagnostic_msgs", "builtin_interfaces", "rcl_interfaces", "nav_msgs"}


def imported_roots(path: Path) -> set[str]:
    roots = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            roots |= {a.name.split(".")[0] for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            roots.add(node.module.split(".")[0])
    return roots


#: What the core may import besides the standard library: no ROS package, no rclpy.
CORE_ALLOWED = {"whole_body_control", "numpy", "scipy", "yaml", "numba", "ruckig", "rosbags",
                "mcap", "matplotlib", "mpl_toolkits", "PIL", "tqdm",
                "distributed"}  # study and tune on a Dask cluster (optional)


def test_core_never_imports_ros():
    offenders = {}
    files = [p for p in PACKAGE.rglob("*.py") if "nodes" not in p.relative_to(PACKAGE).parts]
    assert len(files) > 10
    for path in files:
        bad = imported_roots(path) - CORE_ALLOWED - set(sys.stdlib_module_names)
        if bad:
            offenders[str(path.relative_to(PACKAGE))] = sorted(bad)
    assert not offenders, f"imports outside the core's allow-list: {offenders}"
    assert not CORE_ALLOWED & ROS_MODULES


def test_the_scan_would_catch_an_offender(tmp_path):
    path = tmp_path / "x.py"
    path.write_text("import numpy\nfrom rclpy.node import Node\nimport visualization_msgs.msg\n")
    roots = imported_roots(path) - CORE_ALLOWED - set(sys.stdlib_module_names)
    assert roots == {"rclpy", "visualization_msgs"}


def imported_modules(path: Path) -> set[str]:
    mods = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            mods |= {a.name for a in node.names}
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            mods |= {node.module, *(f"{node.module}.{a.name}" for a in node.names)}
    return mods


def test_layers_point_down_core_then_nodes_then_applications():
    """The core imports neither nodes nor applications; nodes import no application; only
    nodes/ and the applications in tools/ import nodes."""
    offenders = {}
    for path in PACKAGE.rglob("*.py"):
        layer = path.relative_to(PACKAGE).parts[0]
        above = {"nodes": ("whole_body_control.tools",),
                 "tools": ()}.get(layer, ("whole_body_control.nodes", "whole_body_control.tools"))
        bad = sorted(m for m in imported_modules(path) if m.startswith(above))
        if bad:
            offenders[str(path.relative_to(PACKAGE))] = bad
    assert not offenders, f"imports against the layering: {offenders}"


def test_the_readme_layout_names_every_module():
    """README's Layout section matches the tree: every module of the package and every tool."""
    readme = (PACKAGE.parent / "README.md").read_text()
    layout = readme.split("## Layout", 1)[1].split("```text", 1)[1].split("```", 1)[0]
    missing = [p.name for p in PACKAGE.glob("*.py") if p.name != "__init__.py"
               and p.name not in layout]
    missing += [f"{p.name}/" for p in PACKAGE.iterdir() if p.is_dir()
                and (p / "__init__.py").exists() and f"{p.name}/" not in layout]
    missing += [f"tools/{p.stem}" for p in (PACKAGE / "tools").glob("*.py")
                if p.stem != "__init__" and p.stem not in layout]
    assert not missing, f"README's layout does not name: {missing}"
