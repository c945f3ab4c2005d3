"""``recorder``: records topics to a rosbag2 bag with MCAP storage, like ``ros2 bag record``.

Raw subscriptions hand over the serialized CDR bytes, which are written untouched (no
deserialization on the hot path).  Timestamps come from the node's clock, so under
``use_sim_time`` the bag is in simulated time.  On SIGINT or SIGTERM the bag is closed with its
metadata.  ``custom_data`` (``key=value`` strings) goes into ``metadata.yaml``.

Dropped messages are reported (a warning while recording, the totals in the closing log line and
in ``metadata.yaml`` as ``custom_data.dropped_messages``).  By default (``sequence_check``) they
come from the publishers' sequence numbers (``MessageInfo.publication_sequence_number``: the
numbers spanned minus the messages received, on topics with a single publisher, where a gap
cannot be another publisher's).  Jazzy's events executor cannot pass MessageInfo to a callback,
so this runs the single-threaded executor, and each callback takes the rest of its topic's queue
itself (up to 100 messages): the executor's round trip per message, not the write, limited it to
about 6000 messages/s; drained, it records 30 000 messages/s without a loss
(``bench/recorder_throughput.py``).  ``sequence_check:=false`` uses the events executor and
counts DDS message-lost events only, which Fast DDS raises for best-effort gaps but not for a
reliable reader whose history overflowed: a weaker count, but less CPU per message when messages
come one at a time (``experiment`` records lockstep runs so, and verifies their bags instead).
"""

from __future__ import annotations

import importlib
import json
import sys
import time
from collections.abc import Callable
from pathlib import Path

from rclpy.event_handler import SubscriptionEventCallbacks
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

from whole_body_control import __version__
from whole_body_control.config import ConfigError
from whole_body_control.nodes.cli import NodeSpec, Param
from whole_body_control.nodes.lifecycle import run_node
from whole_body_control.nodes.params import declare, node_options
from whole_body_control.nodes.qos import RECORD_ALL
from whole_body_control.records.bag_io import SETTINGS_TOPIC, BagError, BagWriter

__all__ = ["DEFAULT_TOPICS", "PARAMETERS", "SPEC", "RecorderNode", "main"]

DEFAULT_TOPICS = {
    "base_pose": "geometry_msgs/msg/PoseStamped",
    "joint_states": "sensor_msgs/msg/JointState",
    "odom": "nav_msgs/msg/Odometry",
    "ground_truth": "geometry_msgs/msg/PoseStamped",
    "goal_pose": "geometry_msgs/msg/PoseStamped",
    "wheel_velocities": "std_msgs/msg/Float64MultiArray",
    "arm_joint_velocities": "std_msgs/msg/Float64MultiArray",
    "end_effector_pose": "geometry_msgs/msg/PoseStamped",
    "status": "diagnostic_msgs/msg/DiagnosticArray",
    "controller_state": "std_msgs/msg/Float64MultiArray",
    "goal_twist": "geometry_msgs/msg/TwistStamped",
    "planned_path": "nav_msgs/msg/Path",
    "planned_base_path": "nav_msgs/msg/Path",
    "obstacles": "visualization_msgs/msg/MarkerArray",
    "obstacle_markers": "visualization_msgs/msg/MarkerArray",
    "clearance_markers": "visualization_msgs/msg/MarkerArray",
    SETTINGS_TOPIC: "std_msgs/msg/String",
}
#: Published once per change and latched (transient local): read the same way, so that a
#: recorder that matched after the publication still gets the last one.
LATCHED_TOPICS = ("planned_path", "planned_base_path", "obstacle_markers", SETTINGS_TOPIC,
                  "/tf_static", "tf_static")
_LATCHED_QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE,
                          durability=DurabilityPolicy.TRANSIENT_LOCAL)


def _custom_entry(entry: str) -> str | None:
    return None if not entry or "=" in entry else f"entries are KEY=VALUE, got {entry!r}"


PARAMETERS = (
    Param("output", "", "bag directory to create (default: bags/run_<UTC time> in the "
                        "current directory); an existing one is refused", read_only=True),
    Param("topics", list(DEFAULT_TOPICS), "topics to record (relative names resolve in the "
                                          "node's namespace)", read_only=True),
    Param("custom_data", [""], "key=value entries for metadata.yaml custom_data",
          read_only=True, check=lambda v: next(filter(None, map(_custom_entry, v)), None)),
    Param("sequence_check", True, "count drops from the publishers' sequence numbers (false: "
                                  "from DDS message-lost events only)", read_only=True),
)

SPEC = NodeSpec(
    name="recorder",
    summary="Records topics to a rosbag2 bag with MCAP storage (like ros2 bag record); closes "
            "the bag with its metadata on SIGINT or SIGTERM.",
    subscribes=tuple((t, ty.replace("/msg/", "/"), "recorded") for t, ty in
                     DEFAULT_TOPICS.items()),
    parameters=PARAMETERS,
    examples=(
        "recorder --ros-args -p output:=bags/my_run",
        "recorder --ros-args -p output:=bags/my_run -p \"topics:=[base_pose, joint_states]\"",
        "recorder --ros-args -p output:=bags/my_run -p use_sim_time:=true   # lockstep runs",
    ),
)

# Messages taken per callback beyond the one the executor handed over, so that one busy topic
# cannot starve the others, the timers or a shutdown request.
_DRAIN_MAX = 100


def get_message(msgtype: str) -> type:
    """The Python class of ``pkg/msg/Type`` (rosidl_runtime_py is not on PyPI)."""
    package, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


class RecorderNode(Node):
    """Records the run's topics into an MCAP bag (rosbag2 layout) and counts lost messages."""
    def __init__(self, **kwargs) -> None:
        super().__init__("recorder", **node_options(kwargs))
        p = declare(self, PARAMETERS)
        self.sequence_check: bool = p["sequence_check"]
        output = p["output"] or f"bags/run_{time.strftime('%Y%m%dT%H%M%SZ', time.gmtime())}"
        custom = {"package_version": __version__}
        for entry in p["custom_data"]:
            if entry:
                key, _, value = entry.partition("=")
                custom[key] = value
        Path(output).parent.mkdir(parents=True, exist_ok=True)
        try:
            self.bag = BagWriter(output, custom_data=custom).__enter__()
        except BagError as exc:
            raise ConfigError(f"output: {exc}") from None
        self.output = output
        self._given = set(custom)  # custom_data the parameters gave: kept as given
        self._settings: str | None = None  # the controller's first settings message
        self._settings_changed = False
        self._pending = {}
        self.dropped: dict[str, int] = {}
        self._spans: dict[str, list[int]] = {}
        self.lost_events: dict[str, int] = {}
        self._single_publisher: dict[str, bool] = {}
        for topic in p["topics"]:
            resolved = self.resolve_topic_name(topic)
            msgtype = DEFAULT_TOPICS.get(topic)
            if msgtype is None:
                self._pending[topic] = resolved
            else:
                self._subscribe(topic, resolved, msgtype)
        if self._pending:
            self.create_timer(0.1, self._discover)
        if self.sequence_check:
            self.create_timer(1.0, self._count_publishers)
        self.get_logger().info(f"recording {len(p['topics'])} topics to {output}")

    def _subscribe(self, topic: str, resolved: str, msgtype: str) -> None:
        self.bag.add_topic(resolved, msgtype)
        self.dropped[resolved] = 0
        self._single_publisher[resolved] = False

        settings = topic == SETTINGS_TOPIC or resolved.endswith("/" + SETTINGS_TOPIC)

        def write(name: str, t: int, data: bytes) -> None:
            self.bag.write(name, t, data)
            if settings:
                self._take_settings(data)

        def on_message(data: bytes) -> None:
            write(resolved, self.get_clock().now().nanoseconds, data)

        def record_checked(data: bytes, info: dict) -> None:
            write(resolved, self.get_clock().now().nanoseconds, data)
            seq = info.get("publication_sequence_number")
            if seq is not None and self._single_publisher[resolved]:
                self._sequence(resolved, seq)

        def on_message_checked(data: bytes, info: dict) -> None:
            # The executor hands over one message per wake-up, and its wait-set round trip
            # costs far more than the write: take what else is queued here, in order.
            record_checked(data, info)
            handle = sub[0].handle
            with handle:
                for _ in range(_DRAIN_MAX):
                    taken = handle.take_message(msg_class, True)
                    if taken is None:
                        break
                    record_checked(*taken)

        def on_lost(status, name: str = resolved) -> None:
            # With the sequence check these are the same losses again: kept apart.
            count = int(status.total_count_change)
            self.lost_events[name] = self.lost_events.get(name, 0) + count
            if not self.sequence_check:
                self._drop(name, count)

        msg_class = get_message(msgtype)
        # With MessageInfo (sequence_check) rclpy calls back with (data, info).
        callback: Callable[..., None] = (on_message_checked if self.sequence_check
                                         else on_message)
        sub = [self.create_subscription(
            msg_class, topic, callback,
            _LATCHED_QOS if topic in LATCHED_TOPICS else RECORD_ALL, raw=True,
            event_callbacks=SubscriptionEventCallbacks(message_lost=on_lost))]

    def _take_settings(self, data: bytes) -> None:
        """The controller's settings go into ``custom_data`` too (where the parameters gave
        none), so that ``replay --verify`` can recompute a run recorded by hand; a change during
        the run is marked (``settings_changed``), and verify then refuses the bag."""
        from rclpy.serialization import deserialize_message
        from std_msgs.msg import String

        text = deserialize_message(data, String).data
        if self._settings is None:
            try:
                entries = json.loads(text)
            except ValueError:
                self.get_logger().warn(f"{SETTINGS_TOPIC}: not JSON, not kept in custom_data")
                return
            self._settings = text
            for key, value in entries.items():
                if key not in self._given:
                    self.bag.set_custom_data(str(key), str(value))
        elif text != self._settings and not self._settings_changed:
            first = json.loads(self._settings)
            new = json.loads(text) if text.startswith("{") else {}
            if new.get("obstacles_topic") and {**first, "obstacles_topic": "true"} == new:
                # Obstacles came on the topic: verify names that, not a change of settings.
                self.bag.set_custom_data("obstacles_topic", "true")
                return
            self._settings_changed = True
            self.bag.set_custom_data("settings_changed", "true")
            self.get_logger().warn("the controller's settings changed during the recording: "
                                   "replay --verify recomputes runs with one setting only")

    def _sequence(self, topic: str, seq: int) -> None:
        """Missing = the sequence numbers spanned so far minus the messages received.

        Counting each jump instead over-counted under load (by 28 % once): a sample repaired
        late arrives after a newer one and would open a second gap.
        """
        span = self._spans.get(topic)
        if span is None:
            self._spans[topic] = [seq, seq, 1, 0]  # first, highest, received, reported
            return
        span[1] = max(span[1], seq)
        span[2] += 1
        missing = span[1] - span[0] + 1 - span[2]
        if missing > span[3]:
            self._drop(topic, missing - span[3])
            span[3] = missing

    def _drop(self, topic: str, count: int) -> None:
        if count > 0:
            self.dropped[topic] += count
            self.get_logger().warn(f"dropped {count} message(s) on {topic} "
                                   f"({self.dropped[topic]} so far)", throttle_duration_sec=1.0)

    def _count_publishers(self) -> None:
        for topic in self._single_publisher:
            single = self.count_publishers(topic) == 1
            if not single:
                self._spans.pop(topic, None)  # sequence numbers of several writers mix
            self._single_publisher[topic] = single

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
        dropped = sum(self.dropped.values())
        self.bag.set_custom_data("dropped_messages", json.dumps(
            {"total": dropped, **{t: n for t, n in self.dropped.items() if n},
             "method": "sequence numbers" if self.sequence_check else "DDS lost events",
             "dds_lost_events": sum(self.lost_events.values())}))
        self.bag.close()
        self.get_logger().info(f"wrote {self.bag.count} messages to {self.output}, "
                               f"dropped {dropped}")


def main(args: list[str] | None = None) -> int:
    """The ``recorder`` executable; returns its exit code."""
    # The sequence check needs MessageInfo, which only the single-threaded executor passes.
    return run_node(RecorderNode, args, on_exit=RecorderNode.close, spec=SPEC,
                    executor_kind=lambda node: "single" if node.sequence_check else "events")


if __name__ == "__main__":
    sys.exit(main())
