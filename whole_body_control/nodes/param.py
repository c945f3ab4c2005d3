"""``param``: read or change a running node's parameter, where ``ros2 param`` is not installed.

    param get NODE NAME
    param set NODE NAME VALUE

What ``ros2 param get`` / ``ros2 param set`` do, for the project's ``.venv`` (the pip-installed
rclpy has no ``ros2`` command line).  VALUE is read as YAML, as in a params file: ``1.5``,
``true``, ``linear``, ``"[0.8, -0.4, 0.3]"``.  The node validates a new value as it validates
``ros2 param set``'s, and its answer is printed: a refused value prints the node's reason.

Exit codes: 0 done, 1 the node refused the value, has no such parameter or did not answer,
2 bad usage.
"""

from __future__ import annotations

import argparse
import os
import sys
from collections.abc import Sequence
from typing import Any

import rclpy
import yaml
from rcl_interfaces.msg import ParameterType
from rclpy.node import Node
from rclpy.parameter import Parameter, parameter_value_to_python
from rclpy.parameter_client import AsyncParameterClient

from whole_body_control.nodes.cli import split_arguments

__all__ = ["main"]

_EPILOG = """\
examples:
  param set /controller controller.kv 1.5
  param set /controller controller.law linear
  param set /goal_publisher goal.position "[0.8, -0.4, 0.3]"
  param get /controller controller.kp_bar
  param get /robot1/controller controller.kv --timeout 30   # a node in a namespace
"""


def _parse(argv: Sequence[str]) -> tuple[argparse.Namespace, list[str]]:
    argv, ros_args = split_arguments(["param", *argv])
    parser = argparse.ArgumentParser(
        prog="param", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_EPILOG)
    parser.add_argument("verb", choices=("get", "set"))
    parser.add_argument("node", help="the node's full name, e.g. /controller")
    parser.add_argument("name", help="the parameter, e.g. controller.kv")
    parser.add_argument("value", nargs="?", help="set: the new value, as YAML")
    parser.add_argument("--timeout", type=float, default=10.0,
                        help="seconds to wait for the node's parameter services (default 10)")
    args = parser.parse_args(argv)
    if args.verb == "set" and args.value is None:
        parser.error("set needs a VALUE")
    if args.verb == "get" and args.value is not None:
        parser.error("get takes no VALUE")
    if args.timeout <= 0:
        parser.error(f"--timeout must be > 0, got {args.timeout}")
    return args, ros_args


def _value(text: str) -> Any:
    try:
        value = yaml.safe_load(text)
    except yaml.YAMLError as exc:
        raise ValueError(f"VALUE {text!r} is not YAML ({getattr(exc, 'problem', exc)})") from None
    numbers = isinstance(value, list) and value and all(
        isinstance(v, (int, float)) and not isinstance(v, bool) for v in value)
    if numbers and any(isinstance(v, float) for v in value):
        value = [float(v) for v in value]  # [1, 0.5]: a double array, as in a params file
    return value


def _wait(node: Node, future: Any, timeout: float, what: str) -> Any:
    rclpy.spin_until_future_complete(node, future, timeout_sec=timeout)
    if not future.done():
        raise TimeoutError(f"{what} got no answer within {timeout:g} s")
    return future.result()


def _run(node: Node, args: argparse.Namespace) -> tuple[int, str]:
    client = AsyncParameterClient(node, args.node)
    if not client.wait_for_services(timeout_sec=args.timeout):
        return 1, (f"no node {args.node} answered within {args.timeout:g} s (is it running, "
                   "in this ROS_DOMAIN_ID, under that name?)")
    if args.verb == "get":
        reply = _wait(node, client.get_parameters([args.name]), args.timeout,
                      f"get {args.name}")
        value = reply.values[0] if reply.values else None
        if value is None or value.type == ParameterType.PARAMETER_NOT_SET:
            return 1, f"{args.node} has no parameter {args.name}"
        return 0, str(parameter_value_to_python(value))
    value = _value(args.value)
    try:
        parameter = Parameter(args.name, value=value)
    except TypeError:
        return 2, f"VALUE {args.value!r}: a parameter takes a number, bool, string or list of one"
    reply = _wait(node, client.set_parameters([parameter]), args.timeout, f"set {args.name}")
    result = reply.results[0]
    if not result.successful:
        return 1, f"{args.node} refused {args.name} = {args.value}: {result.reason}"
    return 0, f"{args.node}: {args.name} = {value}"


def main(argv: Sequence[str] | None = None) -> int:
    """The ``param`` executable; returns its exit code."""
    args, ros_args = _parse(sys.argv[1:] if argv is None else argv)
    rclpy.init(args=["param", *ros_args])
    node = rclpy.create_node(f"param_client_{os.getpid()}",
                             start_parameter_services=False)
    try:
        code, line = _run(node, args)
    except (ValueError, TimeoutError) as exc:
        code, line = (2 if isinstance(exc, ValueError) else 1), str(exc)
    except KeyboardInterrupt:
        code, line = 0, ""
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    if line:
        print(f"param: {line}" if code else line, file=sys.stderr if code else sys.stdout)
    return code


if __name__ == "__main__":
    sys.exit(main())
