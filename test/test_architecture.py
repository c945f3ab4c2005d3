"""Dependencies point one way: only whole_body_control/nodes/ may import rclpy or messages."""

from __future__ import annotations

import ast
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


def test_core_never_imports_ros():
    offenders = {}
    files = [p for p in PACKAGE.rglob("*.py") if "nodes" not in p.relative_to(PACKAGE).parts]
    assert len(files) > 10
    for path in files:
        bad = imported_roots(path) & ROS_MODULES
        if bad:
            offenders[str(path.relative_to(PACKAGE))] = sorted(bad)
    assert not offenders, f"ROS imports outside nodes/: {offenders}"


def test_the_scan_would_catch_an_offender(tmp_path):
    path = tmp_path / "x.py"
    path.write_text("import numpy\nfrom rclpy.node import Node\n")
    assert imported_roots(path) & ROS_MODULES == {"rclpy"}
