"""ROS parameters: one declaration per config field, with descriptions, ranges and coercion.

The robot.* and controller.* defaults come from the package's ``config/robot.yaml`` and
``config/controller.yaml`` (their comments are the parameters' descriptions), so ``ros2 run``
with no arguments runs the default robot and ``--ros-args --params-file`` overrides any of them.
Geometry is read-only at runtime; controller parameters can change at runtime and go through
the same validation as the YAML (a bad value is refused with the reason).  Each node's own
parameters are :class:`~whole_body_control.nodes.cli.Param` lists declared by :func:`declare`.
"""

from __future__ import annotations

import dataclasses
import functools
import re
import weakref
from collections.abc import Iterable
from pathlib import Path
from typing import Any

from rcl_interfaces.msg import (
    FloatingPointRange,
    IntegerRange,
    ParameterDescriptor,
    SetParametersResult,
)
from rclpy.exceptions import ParameterUninitializedException
from rclpy.node import Node
from rclpy.parameter import Parameter

from whole_body_control.config import (
    BOUNDS,
    Bound,
    ConfigError,
    ControllerConfig,
    RobotConfig,
    controller_config_from_flat,
    default_config_dir,
    flatten,
    load_yaml,
    robot_config_from_flat,
)
from whole_body_control.nodes.cli import Param, coerce

__all__ = ["check_sets", "config_parameters", "declare", "declare_controller_parameters",
           "declare_robot_parameters", "parameter_overrides", "validate_controller_change"]

#: The Param specs each node declared through :func:`declare` (by node, not kept alive here).
_SPECS: weakref.WeakKeyDictionary[Node, dict[str, Param]] = weakref.WeakKeyDictionary()
_TYPES = {"bool": Parameter.Type.BOOL, "int": Parameter.Type.INTEGER,
          "double": Parameter.Type.DOUBLE, "string": Parameter.Type.STRING,
          "bool_array": Parameter.Type.BOOL_ARRAY, "int_array": Parameter.Type.INTEGER_ARRAY,
          "double_array": Parameter.Type.DOUBLE_ARRAY,
          "string_array": Parameter.Type.STRING_ARRAY}


def yaml_comments(path: Path) -> dict[str, str]:
    """``{dotted name: its trailing comment}`` of a YAML config file (and the comment lines
    that continue it at the same column)."""
    out: dict[str, str] = {}
    stack: list[tuple[int, str]] = []
    last: tuple[str, int] | None = None
    for line in path.read_text().splitlines():
        m = re.match(r"^(\s*)([A-Za-z_][\w]*):(.*)$", line)
        if m is None:
            c = re.match(r"^(\s*)#\s?(.*)$", line)
            if c and last is not None and len(c.group(1)) == last[1]:
                out[last[0]] += " " + c.group(2).strip()
            else:
                last = None
            continue
        indent, key, rest = len(m.group(1)), m.group(2), m.group(3)
        while stack and stack[-1][0] >= indent:
            stack.pop()
        name = ".".join([*(k for _, k in stack), key])
        value, _, comment = rest.partition(" #")
        if not value.strip():
            stack.append((indent, key))
            last = None
            continue
        if comment.strip():
            out[name] = comment.strip().lstrip("#").strip()
            last = (name, line.index(" #") + 1)
        else:
            last = None
    return out


@functools.cache
def config_parameters(group: str) -> tuple[Param, ...]:
    """The ``robot.*`` (read-only) or ``controller.*`` parameters with the package defaults."""
    if group == "robot":
        path = default_config_dir() / "robot.yaml"
        defaults = load_yaml(path)
    elif group == "controller":
        path = default_config_dir() / "controller.yaml"
        defaults = flatten({"controller": dataclasses.asdict(ControllerConfig())})
    else:
        raise ValueError(group)
    text = yaml_comments(path)
    out = []
    for name, value in defaults.items():
        if isinstance(value, tuple):
            value = list(value)
        if isinstance(value, list) and value and all(
                isinstance(v, (int, float)) and not isinstance(v, bool) for v in value):
            value = [float(v) for v in value]
        bound = BOUNDS.get(name, Bound())
        out.append(Param(name, value, text.get(name, ""), read_only=group == "robot",
                         low=bound.low, high=bound.high, low_open=bound.low_open))
    return tuple(out)


def parameter_overrides(node: Node) -> dict[str, Parameter]:
    """The values the command line and params files give the node, declared or not."""
    # rclpy keeps them here; there is no public accessor before a parameter is declared.
    return node._parameter_overrides


def declare(node: Node, specs: Iterable[Param]) -> dict[str, Any]:
    """Declare ``specs`` on ``node``; return their values.

    A value given on the command line or in a params file is coerced and validated first
    (:meth:`Param.validate`): ConfigError with the reason, before rclpy would raise.  Runtime
    sets are coerced the same way (a pre-set callback; the node's own callback validates).
    """
    specs = list(specs)
    overrides = parameter_overrides(node)
    for spec in specs:
        if spec.name in overrides:
            value = spec.validate(overrides[spec.name].value)
            overrides[spec.name] = Parameter(spec.name, _TYPES[spec.kind()], value)
        desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only,
                                   type=_TYPES[spec.kind()].value)
        if spec.kind() == "double" and spec.low is not None and spec.high is not None:
            desc.floating_point_range = [FloatingPointRange(from_value=spec.low,
                                                            to_value=spec.high)]
        elif spec.kind() == "int" and spec.low is not None and spec.high is not None:
            desc.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high),
                                               step=1)]
        default = spec.default
        if isinstance(default, list) and not default:
            default = _TYPES[spec.kind()]  # declared without a value: "not set"
        node.declare_parameter(spec.name, default, desc)
    if node not in _SPECS:
        _SPECS[node] = {}
        node.add_pre_set_parameters_callback(lambda params: _coerce_sets(node, params))
    _SPECS[node].update({s.name: s for s in specs})
    return {s.name: _value(node, s.name) for s in specs}


def _value(node: Node, name: str) -> Any:
    try:
        value = node.get_parameter(name).value
    except ParameterUninitializedException:  # declared without a value: an empty list
        return []
    return value.tolist() if hasattr(value, "tolist") else list(value) if isinstance(
        value, tuple) else value


def _coerce_sets(node: Node, params: list[Parameter]) -> list[Parameter]:
    """Runtime sets: ``kv 1`` becomes ``1.0`` and ``threshold 0.04`` ``[0.04]`` before rclpy's
    type check (a value that cannot be coerced goes on and is refused with rclpy's reason)."""
    out = []
    specs = _SPECS[node]
    for p in params:
        spec = specs.get(p.name)
        if spec is not None and p.type_ != Parameter.Type.NOT_SET:
            try:
                p = Parameter(p.name, _TYPES[spec.kind()], coerce(spec.name, p.value,
                                                                   spec.kind()))
            except ConfigError:
                pass
        out.append(p)
    return out


def check_sets(node: Node, params: list[Parameter]) -> SetParametersResult:
    """Validate runtime sets of a node's own parameters (:meth:`Param.validate`)."""
    specs = _SPECS.get(node, {})
    for p in params:
        spec = specs.get(p.name)
        if spec is None or spec.name.startswith(("robot.", "controller.")):
            continue
        try:
            spec.validate(p.value)
        except ConfigError as exc:
            return SetParametersResult(successful=False, reason=str(exc))
    return SetParametersResult(successful=True)


def declare_robot_parameters(node: Node) -> RobotConfig:
    """Declare ``robot.*`` (read-only) with the package defaults; return the validated config."""
    return robot_config_from_flat(declare(node, config_parameters("robot")))


def declare_controller_parameters(node: Node) -> ControllerConfig:
    """Declare ``controller.*`` with the package defaults; return the validated config."""
    return controller_config_from_flat(declare(node, config_parameters("controller")))


def validate_controller_change(current: ControllerConfig, params: list[Parameter]
                               ) -> tuple[ControllerConfig | None, SetParametersResult]:
    """The config ``params`` would give, or None and a refusal naming the bad value."""
    changes = {p.name: p.value for p in params if p.name.startswith("controller.")}
    if not changes:
        return current, SetParametersResult(successful=True)
    try:
        new = controller_config_from_flat(changes, current)
    except (ConfigError, TypeError) as exc:
        return None, SetParametersResult(successful=False, reason=str(exc))
    return new, SetParametersResult(successful=True)
