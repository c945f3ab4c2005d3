"""``python -m whole_body_control.tools.parameters``: the files made from the parameter schema.

``config/parameters.yaml`` (:data:`~whole_body_control.config.SCHEMA`) is the one place a
robot.* or controller.* parameter is described; each node's own parameters are its
``PARAMETERS``.  From them come ``config/controller.yaml`` (the controller's defaults, with each
parameter's description as its comment) and docs/parameters.md (every node's parameters in
tables).  ``--write`` writes both, ``--check`` exits 1 naming a file that differs from what the
schema gives (the test suite runs it).
"""

from __future__ import annotations

import argparse
import sys
import textwrap
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from whole_body_control.config import SCHEMA, default_config_dir

__all__ = ["controller_yaml", "main", "parameters_markdown"]

REPO = Path(__file__).resolve().parents[2]
_COMMENT_COLUMN = 34
_WIDTH = 99


def _yaml_value(value: Any) -> str:
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        text = repr(value)
        return text if "e" not in text else f"{value:.1e}"
    return str(value)


def controller_yaml() -> str:
    """``config/controller.yaml``: the controller's defaults and, as comments, the schema."""
    lines = ["# Control-law parameters (whole_body_control.config.ControllerConfig), generated "
             "from", "# config/parameters.yaml by `python -m whole_body_control.tools.parameters "
             "--write`:", "# edit the schema, not this file.  Dotted names match the controller "
             "node's ROS", "# parameters (controller.kv, ...).  SI units, radians.",
             "controller:"]
    for name, spec in SCHEMA.items():
        if not name.startswith("controller."):
            continue
        if spec.note:
            lines += textwrap.wrap(spec.note, _WIDTH, initial_indent="  # ",
                                   subsequent_indent="  # ")
        head = f"  {name.split('.', 1)[1]}: {_yaml_value(spec.default)}"
        pad = " " * max(1, _COMMENT_COLUMN - len(head))
        first = _WIDTH - len(head) - len(pad) - 2
        words = textwrap.wrap(spec.text, first)
        rest = textwrap.wrap(" ".join(words[1:]), _WIDTH - _COMMENT_COLUMN - 2) if words else []
        lines.append(f"{head}{pad}# {words[0]}" if words else head)
        lines += [" " * _COMMENT_COLUMN + "# " + w for w in rest]
    return "\n".join(lines) + "\n"


def _cell(text: str) -> str:
    return text.replace("|", "\\|")


def _table(rows: Iterable[tuple[str, Any, str, str, str, bool]]) -> list[str]:
    out = ["| name | default | unit | range / choices | description |", "|---|---|---|---|---|"]
    for name, default, unit, allowed, text, read_only in rows:
        flag = " (read-only)" if read_only else ""
        shown = "" if default is None else f"`{_yaml_value(default)}`"
        out.append(f"| `{name}`{flag} | {_cell(shown)} | {unit} | {_cell(allowed)} | "
                   f"{_cell(text)} |")
    return out


def _allowed(spec: Any) -> str:
    if getattr(spec, "choices", None):
        return " | ".join(spec.choices)
    bound = getattr(spec, "bound", None)
    if bound is None or (bound.low is None and bound.high is None):
        return ""
    low = "" if bound.low is None else f"{'>' if bound.low_open else '≥'} {bound.low:g}"
    high = "" if bound.high is None else f"≤ {bound.high:g}"
    return ", ".join(p for p in (low, high) if p)


def parameters_markdown() -> str:
    """docs/parameters.md: the schema's parameters and every node's own, in tables."""
    from whole_body_control.nodes import (
        controller,
        goal_publisher,
        kinematic_robot,
        mujoco_robot,
        recorder,
        visualizer,
    )
    from whole_body_control.nodes.params import config_parameters

    robot_defaults = {p.name: p.default for p in config_parameters("robot")}
    lines = ["# Parameters", "",
             "Generated from `config/parameters.yaml` (the robot.* and controller.* schema) and "
             "each node's", "`PARAMETERS` by `python -m whole_body_control.tools.parameters "
             "--write`; the test suite", "checks it is current.  Every node prints the same with "
             "`--help`.  A runtime change", "(`ros2 param set`; in the `.venv`, which has no "
             "`ros2` command, `param set NODE NAME VALUE`;", "or `Node.set_parameters` from "
             "Python) goes through the same validation as a params file;", "read-only ones are "
             "fixed at start.", ""]
    for group, title in (("controller", "Control law: `controller.*`"),
                         ("robot", "Robot: `robot.*` (defaults: the default robot, "
                                   "`config/robot.yaml`)")):
        specs = [s for n, s in SCHEMA.items() if n.startswith(group + ".")]
        lines += [f"## {title}", ""]
        lines += _table((s.name, s.default if group == "controller" else robot_defaults[s.name],
                         s.unit, _allowed(s), s.description, s.read_only) for s in specs)
        lines.append("")
    for module in (controller, kinematic_robot, mujoco_robot, goal_publisher, recorder,
                   visualizer):
        spec = module.SPEC
        lines += [f"## `{spec.name}`'s own parameters", ""]
        lines += _table((p.name, p.default, "", _param_allowed(p), p.description, p.read_only)
                        for p in spec.parameters)
        lines.append("")
    return "\n".join(lines)


def _param_allowed(p: Any) -> str:
    if p.choices:
        return " | ".join(p.choices)
    return "" if p.low is None and p.high is None else p.allowed()


def _files() -> dict[Path, str]:
    return {default_config_dir() / "controller.yaml": controller_yaml(),
            REPO / "docs" / "parameters.md": parameters_markdown()}


def main(argv: list[str] | None = None) -> int:
    """Write (``--write``) or check (``--check``) the generated files."""
    parser = argparse.ArgumentParser(prog="parameters", description=__doc__.split("\n\n")[0])
    mode = parser.add_mutually_exclusive_group(required=True)
    mode.add_argument("--write", action="store_true", help="write the generated files")
    mode.add_argument("--check", action="store_true",
                      help="exit 1 if a generated file is not what the schema gives")
    args = parser.parse_args(argv)
    stale = []
    for path, text in _files().items():
        if args.write:
            path.write_text(text)
            print(path)
        elif not path.is_file() or path.read_text() != text:
            stale.append(path)
    for path in stale:
        print(f"parameters: {path} is not what config/parameters.yaml gives: run "
              "`python -m whole_body_control.tools.parameters --write`", file=sys.stderr)
    return 1 if stale else 0


if __name__ == "__main__":
    sys.exit(main())
