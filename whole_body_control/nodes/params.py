"""ROS parameters for the robot and controller configs: one declaration per config field.

The defaults come from the package's ``config/robot.yaml`` and ``config/controller.yaml``, so
``ros2 run`` with no arguments runs the default robot, and ``--ros-args --params-file`` overrides
any of them.  Geometry is read-only at runtime; controller parameters can change at runtime and
go through the same validation as the YAML (a bad value is refused with the reason).
"""

from __future__ import annotations

import dataclasses
from typing import Any

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor, SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter

from whole_body_control.config import (
    ConfigError,
    ControllerConfig,
    RobotConfig,
    controller_config_from_flat,
    default_config_dir,
    flatten,
    load_yaml,
    robot_config_from_flat,
)

__all__ = ["declare_controller_parameters", "declare_robot_parameters", "parameter_values"]

_RANGES = {
    "controller.kv": (1e-6, 100.0),
    "controller.kp_bar": (1e-6, 100.0),
    "controller.linear_gain": (1e-6, 100.0),
    "controller.damping": (0.0, 1.0),
    "controller.period": (1e-4, 1.0),
}


def _declare(node: Node, flat: dict[str, Any], *, read_only: bool,
             descriptions: dict[str, str] | None = None) -> None:
    for name, value in flat.items():
        if isinstance(value, tuple):
            value = list(value)
        if isinstance(value, list) and value and all(isinstance(v, (int, float)) for v in value) \
                and not all(isinstance(v, bool) for v in value):
            value = [float(v) for v in value]
        desc = ParameterDescriptor(read_only=read_only,
                                   description=(descriptions or {}).get(name, ""))
        if name in _RANGES:
            lo, hi = _RANGES[name]
            desc.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi)]
        node.declare_parameter(name, value, desc)


def parameter_values(node: Node, prefix: str) -> dict[str, Any]:
    """All declared parameters under ``prefix`` as plain Python values."""
    out = {}
    for name, param in node.get_parameters_by_prefix(prefix.rstrip(".")).items():
        value = param.value
        if hasattr(value, "tolist"):
            value = value.tolist()
        out[f"{prefix.rstrip('.')}.{name}"] = value
    return out


def declare_robot_parameters(node: Node) -> RobotConfig:
    """Declare ``robot.*`` (read-only) with the package defaults; return the validated config."""
    defaults = load_yaml(default_config_dir() / "robot.yaml")
    _declare(node, defaults, read_only=True)
    return robot_config_from_flat(parameter_values(node, "robot"))


def declare_controller_parameters(node: Node) -> ControllerConfig:
    """Declare ``controller.*`` with the package defaults; return the validated config."""
    defaults = flatten({"controller": dataclasses.asdict(ControllerConfig())})
    _declare(node, defaults, read_only=False)
    return controller_config_from_flat(parameter_values(node, "controller"))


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
