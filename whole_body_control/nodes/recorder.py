"""``recorder``: records topics to a rosbag2 bag with MCAP storage, like ``ros2 bag record``.

Raw subscriptions hand over the serialized CDR bytes, which are written untouched (no
deserialization on the hot path).  Timestamps come from the node's clock, so under
``use_sim_time`` the bag is in simulated time.  On SIGINT or SIGTERM the bag is closed with its
metadata.  ``custom_data`` (``key=value`` strings) goes into ``metadata.yaml``.
"""

from __future__ import annotations

import importlib
import sys
import time
from pathlib import Path

from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from whole_body_control import __version__
from whole_body_control.bag_io import BagWriter
from whole_body_control.nodes.lifecycle import run_node

__all__ = ["DEFAULT_TOPICS", "RecorderNode", "main"]

DEFAULT_TOPICS = {
    "base_pose": "geometry_msgs/msg/PoseStamped",
    "joint_states": "sensor_msgs/msg/JointState",
    "goal_pose": "geometry_msgs/msg/PoseStamped",
    "wheel_velocities": "std_msgs/msg/Float64MultiArray",
    "arm_joint_velocities": "std_msgs/msg/Float64MultiArray",
    "end_effector_pose": "geometry_msgs/msg/PoseStamped",
    "status": "diagnostic_msgs/msg/DiagnosticArray",
    "controller_state": "std_msgs/msg/Float64MultiArray",
}

QOS = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)


def get_message(msgtype: str) -> type:
    """The Python class of ``pkg/msg/Type`` (rosidl_runtime_py is not on PyPI)."""
    package, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


class RecorderNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("recorder", **kwargs)
        p = {}
        for name, default, text in (
            ("output", "", "bag directory to create (default: bags/run_<UTC time>)"),
            ("topics", list(DEFAULT_TOPICS), "topics to record (relative names resolve in "
                                             "the node's namespace)"),
            ("custom_data", [""], "key=value entries for metadata.yaml custom_data"),
        ):
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
            p[name] = self.get_parameter(name).value
        output = p["output"] or f"bags/run_{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}"
        custom = {"package_version": __version__}
        for entry in p["custom_data"]:
            if entry:
                key, _, value = entry.partition("=")
                custom[key] = value
        Path(output).parent.mkdir(parents=True, exist_ok=True)
        self.bag = BagWriter(output, custom_data=custom).__enter__()
        self.output = output
        self._pending = {}
        for topic in p["topics"]:
            resolved = self.resolve_topic_name(topic)
            msgtype = DEFAULT_TOPICS.get(topic)
            if msgtype is None:
                self._pending[topic] = resolved
            else:
                self._subscribe(topic, resolved, msgtype)
        if self._pending:
            self.create_timer(0.1, self._discover)
        self.get_logger().info(f"recording {len(p['topics'])} topics to {output}")

    def _subscribe(self, topic: str, resolved: str, msgtype: str) -> None:
        self.bag.add_topic(resolved, msgtype)

        def on_message(data: bytes, name: str = resolved) -> None:
            self.bag.write(name, self.get_clock().now().nanoseconds, data)

        self.create_subscription(get_message(msgtype), topic, on_message, QOS, raw=True)

    def _discover(self) -> None:
        """Subscribe to topics whose type was not known once a publisher shows it."""
        types = dict(self.get_topic_names_and_types())
        for topic, resolved in list(self._pending.items()):
            if resolved in types:
                self._subscribe(topic, resolved, types[resolved][0])
                del self._pending[topic]

    def close(self) -> None:
        """Take what is still queued off the wire, then close the bag with its metadata."""
        import rclpy

        if rclpy.ok():
            while True:
                before = self.bag.count
                rclpy.spin_once(self, timeout_sec=0.3)
                if self.bag.count == before:
                    break
        self.bag.close()
        self.get_logger().info(f"wrote {self.bag.count} messages to {self.output}")


def main(args: list[str] | None = None) -> int:
    return run_node(RecorderNode, args, on_exit=RecorderNode.close)


if __name__ == "__main__":
    sys.exit(main())
