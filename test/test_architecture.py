"""Rooms and floors: what each subpackage of whole_body_control may import.

Every module's imports are checked against an allow-list of its room -- the rooms of the package
below it and the libraries named here, besides the standard library -- so an import that runs
back up a floor, or a ROS package where none belongs, fails here.  Only ``nodes/`` imports
rclpy or message packages.  docs/architecture.md draws the same table.
"""

from __future__ import annotations

import ast
import sys
from pathlib import Path

import pytest

PACKAGE = Path(__file__).resolve().parents[1] / "whole_body_control"
ROS = {"rclpy", "std_msgs", "geometry_msgs", "sensor_msgs", "rosgraph_msgs", "diagnostic_msgs",
       "builtin_interfaces", "rcl_interfaces", "nav_msgs", "visualization_msgs", "tf2_msgs"}

#: Floors, bottom up: a room may import the rooms on its own floor's list (its own included).
ROOMS: dict[str, set[str]] = {
    "jit": set(),
    "description": set(),
    "config": {"description"},
    "model": {"config", "description", "jit"},
    "control": {"config", "description", "jit", "model"},
    "planning": {"config", "description", "jit", "model", "control"},
    "sim": {"config", "description", "jit", "model", "control", "planning"},
    "records": {"config", "description", "jit", "model", "control", "planning", "sim"},
    "report": {"config", "description", "jit", "model", "control", "planning", "sim"},
    "nodes": {"config", "description", "jit", "model", "control", "planning", "sim",
              "records"},
    "tools": {"config", "description", "jit", "model", "control", "planning", "sim",
              "records", "report", "nodes"},
    "kinematics": {"model"},  # the deprecated alias of model/
}
#: Libraries each room may import (besides the standard library).
LIBRARIES: dict[str, set[str]] = {
    "jit": {"numba", "numpy", "llvmlite"},  # llvmlite: numba's linker (jit.c_function)
    # URDF by the standard library's XML parser; MJCF compiled by MuJoCo (on use only).
    "description": {"numpy", "scipy", "mujoco"},
    "config": {"numpy", "yaml"},
    "model": {"numpy"},
    "control": {"numpy", "daqp"},
    "planning": {"numpy", "scipy", "ruckig"},
    "sim": {"numpy", "mujoco"},
    "records": {"numpy", "yaml", "rosbags", "mcap"},
    "report": {"numpy", "matplotlib", "mpl_toolkits", "PIL"},
    "nodes": {"numpy", "yaml", "rosbags"} | ROS,
    "tools": {"numpy", "scipy", "yaml", "matplotlib", "tqdm", "distributed"},
    "kinematics": set(),
}


def room_of(path: Path) -> str:
    rel = path.relative_to(PACKAGE)
    return rel.parts[0] if len(rel.parts) > 1 else rel.stem


def imports(path: Path) -> tuple[set[str], set[str]]:
    """(rooms of the package, top-level libraries) that ``path`` imports."""
    rooms, libraries = set(), set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        names = []
        if isinstance(node, ast.Import):
            names = [a.name for a in node.names]
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            names = [node.module]
            if node.module == "whole_body_control":  # from whole_body_control import dq...
                names = [f"whole_body_control.{a.name}" for a in node.names]
        for name in names:
            parts = name.split(".")
            if parts[0] == "whole_body_control":
                if len(parts) > 1 and not parts[1].startswith("__"):
                    rooms.add(parts[1])
            elif parts[0] not in sys.stdlib_module_names:
                libraries.add(parts[0])
    return rooms, libraries


def modules() -> list[Path]:
    return sorted(p for p in PACKAGE.rglob("*.py") if p != PACKAGE / "__init__.py")


def test_every_room_is_named():
    assert {room_of(p) for p in modules()} == set(ROOMS) == set(LIBRARIES)


@pytest.mark.parametrize("room", sorted(ROOMS))
def test_a_room_imports_only_what_is_below_it(room):
    offenders = {}
    for path in (p for p in modules() if room_of(p) == room):
        rooms, libraries = imports(path)
        bad = sorted(rooms - ROOMS[room] - {room}) + sorted(libraries - LIBRARIES[room])
        if bad:
            offenders[str(path.relative_to(PACKAGE))] = bad
    assert not offenders, f"imports outside {room}'s allow-list: {offenders}"


def test_only_nodes_may_import_ros():
    assert all(not (libs & ROS) for room, libs in LIBRARIES.items() if room != "nodes")


def test_the_floors_have_no_circle():
    """The allow-lists themselves form no circle, so no two rooms can import each other."""
    done: set[str] = set()
    while len(done) < len(ROOMS):
        ready = {r for r in ROOMS if r not in done and ROOMS[r] <= done}
        assert ready, f"a circle among {sorted(set(ROOMS) - done)}"
        done |= ready


def test_the_scan_catches_an_upward_import_and_a_ros_package(tmp_path):
    path = tmp_path / "x.py"
    path.write_text("import numpy\nfrom rclpy.node import Node\nimport visualization_msgs.msg\n"
                    "from whole_body_control.sim.batch import simulate\n"
                    "from whole_body_control import config\n")
    assert imports(path) == ({"sim", "config"}, {"numpy", "rclpy", "visualization_msgs"})


def test_the_package_root_holds_its_face_and_few_modules():
    """The root: ``__init__`` (the public API), config.py and jit.py (used by every room), and
    description.py (the robot's description files, which its configuration is read from)."""
    root = sorted(p.name for p in PACKAGE.glob("*.py"))
    assert root == ["__init__.py", "config.py", "description.py", "jit.py"]


def test_the_readme_layout_names_every_module():
    """README's Layout section matches the tree: every subpackage, module and tool."""
    readme = (PACKAGE.parent / "README.md").read_text()
    layout = readme.split("## Layout", 1)[1].split("```text", 1)[1].split("```", 1)[0]
    missing = [f"{p.name}/" for p in PACKAGE.iterdir() if p.is_dir()
               and (p / "__init__.py").exists() and f"{p.name}/" not in layout]
    missing += [str(p.relative_to(PACKAGE)) for p in modules()
                if p.stem != "__init__" and p.stem not in layout]
    assert not missing, f"README's layout does not name: {missing}"


def _api_section() -> str:
    readme = (PACKAGE.parent / "README.md").read_text()
    return readme.split("### The library API", 1)[1].split("\n## ", 1)[0]


def test_the_public_api_is_the_readmes_list_and_imports_from_the_top_level():
    import importlib
    import re

    import whole_body_control

    rows = [line.split("|")[1] for line in _api_section().splitlines()
            if line.startswith("| `")]
    listed = {name for cell in rows for name in re.findall(r"`(\w+)`", cell)}
    assert listed == set(whole_body_control.__all__) - {"__version__"}
    for name in sorted(listed):
        value = getattr(importlib.import_module("whole_body_control"), name)
        assert value is not None, name
    assert whole_body_control.dual_quaternion.mult is not None  # a module, as listed
    with pytest.raises(AttributeError, match="no attribute 'simulate'"):
        _ = whole_body_control.simulate


def test_the_readmes_example_runs():
    code = _api_section().split("```python", 1)[1].split("```", 1)[0]
    scope: dict = {}
    exec(compile(code, "README.md", "exec"), scope)
    assert scope["step"].u_f.shape == (7,)
    assert scope["metrics"](scope["run"])["final_error"] < 1e-3


def test_the_old_kinematics_path_still_works_with_a_warning():
    import importlib
    import sys

    sys.modules.pop("whole_body_control.kinematics", None)
    with pytest.warns(DeprecationWarning, match="whole_body_control.kinematics is deprecated"):
        old = importlib.import_module("whole_body_control.kinematics")
    from whole_body_control import WholeBody

    assert old.WholeBody is WholeBody
