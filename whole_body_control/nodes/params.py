"""ROS parameters: one declaration per config field, with descriptions, ranges and coercion.

The robot.* and controller.* parameters are declared from their schema (``config/parameters.yaml``,
:data:`~whole_body_control.config.SCHEMA`: description, unit, range, choices, read-only), with the
controller's defaults from it and the robot's from the default robot, ``config/robot.yaml``: so
``ros2 run`` with no arguments runs the default robot and ``--ros-args --params-file`` overrides
any of them.
Geometry is read-only at runtime; controller parameters can change at runtime and go through
the same validation as the YAML (a bad value is refused with the reason).  Each node's own
parameters are :class:`~whole_body_control.nodes.cli.Param` lists declared by :func:`declare`.
"""

from __future__ import annotations

import weakref
from collections.abc import Iterable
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
    ConfigError,
    ControllerConfig,
    RobotConfig,
    controller_config_from_flat,
    robot_config_from_flat,
)
from whole_body_control.nodes.cli import Param, coerce, config_parameters

__all__ = ["check_sets", "declare", "declare_controller_parameters", "declare_robot_parameters",
           "node_options", "overridden_parameters", "unknown_parameters",
           "validate_controller_change"]

#: The Param specs each node declared through :func:`declare`, and the values it was given at
#: start (by node, not kept alive here).
_SPECS: weakref.WeakKeyDictionary[Node, dict[str, Param]] = weakref.WeakKeyDictionary()
_GIVEN: weakref.WeakKeyDictionary[Node, dict[str, Any]] = weakref.WeakKeyDictionary()
_TYPES = {"bool": Parameter.Type.BOOL, "int": Parameter.Type.INTEGER,
          "double": Parameter.Type.DOUBLE, "string": Parameter.Type.STRING,
          "bool_array": Parameter.Type.BOOL_ARRAY, "int_array": Parameter.Type.INTEGER_ARRAY,
          "double_array": Parameter.Type.DOUBLE_ARRAY,
          "string_array": Parameter.Type.STRING_ARRAY}


def node_options(kwargs: dict[str, Any]) -> dict[str, Any]:
    """``Node`` keyword arguments for a node of this package: ``kwargs`` (a test's context and
    overrides) with the overrides declared as given, so that :func:`declare` can read, coerce
    and validate them through rclpy's public API before declaring each with its type."""
    return {"automatically_declare_parameters_from_overrides": True, **kwargs}


#: Parameters every rclpy node declares itself.
_BUILTIN = frozenset({"use_sim_time", "start_type_description_service"})


def overridden_parameters(node: Node) -> dict[str, Any]:
    """``{name: value}`` the command line, params files and constructor gave ``node``, read
    once (at the first :func:`declare`), declared or not."""
    if node not in _GIVEN:
        names = [n for n in node.list_parameters([], 0).names if n not in _BUILTIN]
        _GIVEN[node] = {n: node.get_parameter(n).value for n in names}
    return _GIVEN[node]


def unknown_parameters(node: Node) -> list[str]:
    """The parameters ``node`` was given that none of its :func:`declare` calls declared
    (rcl ignores such names: a user is warned of them); undeclared again, so that, as rcl's
    own, they do not stay on the node."""
    specs = _SPECS.get(node, {})
    unknown = [n for n in overridden_parameters(node) if n not in specs
               and not n.startswith("qos_overrides.")]
    for name in unknown:
        if node.has_parameter(name):
            node.undeclare_parameter(name)
    return unknown


def declare(node: Node, specs: Iterable[Param]) -> dict[str, Any]:
    """Declare ``specs`` on ``node`` (made with :func:`node_options`); return their values.

    A value given on the command line or in a params file is coerced and validated first
    (:meth:`Param.validate`): ConfigError with the reason, before rclpy would raise.  Runtime
    sets are coerced the same way (a pre-set callback; the node's own callback validates).
    """
    specs = list(specs)
    given = overridden_parameters(node)
    for spec in specs:
        desc = ParameterDescriptor(description=spec.description, read_only=spec.read_only,
                                   type=_TYPES[spec.kind()].value)
        if spec.kind() == "double" and spec.low is not None and spec.high is not None:
            desc.floating_point_range = [FloatingPointRange(from_value=spec.low,
                                                            to_value=spec.high)]
        elif spec.kind() == "int" and spec.low is not None and spec.high is not None:
            desc.integer_range = [IntegerRange(from_value=int(spec.low), to_value=int(spec.high),
                                               step=1)]
        value = spec.default
        if spec.name in given:
            value = spec.validate(given[spec.name])
            node.undeclare_parameter(spec.name)  # declared as given: now with its type
        if isinstance(value, list) and not value:
            value = _TYPES[spec.kind()]  # declared without a value: "not set"
        node.declare_parameter(spec.name, value, desc, ignore_override=True)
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
    """Declare ``robot.*`` (read-only) with the package defaults; return the validated config.

    With ``robot.description`` set, the default robot's values do not apply: only what was
    given is (the description gives the rest), and ``robot.locked_joints.<joint>`` (doubles)
    are declared as given."""
    values = declare(node, config_parameters("robot"))
    if not values["robot.description"]:
        return robot_config_from_flat(values)
    given = overridden_parameters(node)
    locked = [Param(name, 0.0, "value the joint is locked at (m or rad)", read_only=True)
              for name in given if name.startswith("robot.locked_joints.")]
    values.update(declare(node, locked))
    flat = {k: v for k, v in values.items() if k in given and v not in ("", [])}
    return robot_config_from_flat(flat)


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
