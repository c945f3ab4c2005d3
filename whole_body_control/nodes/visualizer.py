"""``visualizer``: the robot, its goal and its paths as ``robot_markers`` (MarkerArray).

RViz and Foxglove draw MarkerArrays without TF or a URDF, so this shows the robot wherever
``base_pose`` (or ``odom``) and ``joint_states`` come from -- the kinematic robot, a bag being
replayed, the real robot.  At ``rate`` Hz (bounded: markers are for eyes, not for control) it
publishes, in ``frame_id``: the base (a disc), the arm's links (a line through every DH frame's
origin, from :func:`whole_body_control.model.tf_tree.frame_poses`: where the controller's
kinematics puts them) and joints (spheres), the end effector and the goal (arrows along their x
axes), the planned end-effector and base paths (``planned_path``, ``planned_base_path``) and the
driven ones (the last ``trail`` points).
"""

from __future__ import annotations

import functools
import sys
from collections import deque

import numpy as np
from geometry_msgs.msg import Point, PoseStamped
from nav_msgs.msg import Odometry, Path
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA
from visualization_msgs.msg import Marker, MarkerArray

from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.tf_tree import frame_poses
from whole_body_control.model.urdf import ARM_BASE_FRAME, EFFECTOR_FRAME, arm_frames
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.nodes.cli import BASE_POSE_SOURCES, NodeSpec, Param
from whole_body_control.nodes.conversions import (
    InputError,
    base_pose_from_msg,
    base_pose_from_odometry,
    joint_positions_from_msg,
    pose_from_msg,
)
from whole_body_control.nodes.lifecycle import run_node
from whole_body_control.nodes.params import (
    check_sets,
    declare,
    declare_robot_parameters,
    node_options,
)
from whole_body_control.nodes.qos import RELIABLE_DEEP

__all__ = ["PARAMETERS", "SPEC", "VisualizerNode", "arm_points", "main"]

PARAMETERS = (
    Param("rate", 10.0, "Hz: robot_markers published at most this often", low=0.1, high=60.0),
    Param("frame_id", "world", "frame of the markers (the frame of base_pose and goal_pose)",
          read_only=True),
    Param("base_pose_source", "base_pose", "base_pose | odom", read_only=True,
          choices=BASE_POSE_SOURCES),
    Param("trail", 2000, "points kept of the driven paths", low=2, high=100000),
)

SPEC = NodeSpec(
    name="visualizer",
    summary="Publishes the robot, its goal and its paths as visualization_msgs/MarkerArray "
            "(robot_markers), for RViz and Foxglove without TF or a URDF.",
    subscribes=(
        ("base_pose", "geometry_msgs/PoseStamped", "the base (or odom, base_pose_source)"),
        ("joint_states", "sensor_msgs/JointState", "the arm joints"),
        ("goal_pose", "geometry_msgs/PoseStamped", "the goal"),
        ("planned_path", "nav_msgs/Path", "the controller's plan (end effector)"),
        ("planned_base_path", "nav_msgs/Path", "... and the base's"),
    ),
    publishes=(("robot_markers", "visualization_msgs/MarkerArray", "at most `rate` Hz"),),
    parameters=PARAMETERS,
    config_groups=("robot",),
    examples=("visualizer", "visualizer --ros-args -p rate:=5.0 -r __ns:=/robot1"),
)

_COLORS = {"base": (0.3, 0.3, 0.35, 1.0), "links": (0.9, 0.5, 0.1, 1.0),
           "joints": (0.2, 0.2, 0.2, 1.0), "end_effector": (0.1, 0.6, 0.9, 1.0),
           "goal": (0.1, 0.8, 0.2, 1.0), "planned_path": (0.6, 0.6, 0.6, 0.6),
           "planned_base_path": (0.6, 0.6, 0.6, 0.4), "driven_path": (0.1, 0.6, 0.9, 0.8),
           "driven_base_path": (0.3, 0.3, 0.35, 0.6)}


def arm_points(model: WholeBody, q: np.ndarray) -> list[np.ndarray]:
    """World positions the links' line goes through: the arm's base, each DH frame, the tool."""
    poses = frame_poses(model, q)
    names = [ARM_BASE_FRAME, *arm_frames(model.config), EFFECTOR_FRAME]
    return [dq.translation(poses[n]) for n in names]


def _point(p) -> Point:
    return Point(x=float(p[0]), y=float(p[1]), z=float(p[2]))


class VisualizerNode(Node):
    """Publishes the robot, its goal and its paths as markers for RViz and Foxglove."""
    def __init__(self, **kwargs) -> None:
        super().__init__("visualizer", **node_options(kwargs))
        self.model = WholeBody(declare_robot_parameters(self))
        self.p = declare(self, PARAMETERS)
        self._base: np.ndarray | None = None
        self._arm: np.ndarray | None = None
        self._stamp = None
        self._goal: np.ndarray | None = None
        self._paths: dict[str, list] = {"planned_path": [], "planned_base_path": []}
        self._trail: deque = deque(maxlen=int(self.p["trail"]))
        self._base_trail: deque = deque(maxlen=int(self.p["trail"]))
        self.published = 0
        if self.p["base_pose_source"] == "odom":
            self.create_subscription(Odometry, "odom", lambda m: self._on_base(
                m, base_pose_from_odometry), RELIABLE_DEEP)
        else:
            self.create_subscription(PoseStamped, "base_pose", lambda m: self._on_base(
                m, base_pose_from_msg), RELIABLE_DEEP)
        self.create_subscription(JointState, "joint_states", self._on_joints, RELIABLE_DEEP)
        self.create_subscription(PoseStamped, "goal_pose", self._on_goal, RELIABLE_DEEP)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        for topic in self._paths:
            self.create_subscription(Path, topic, functools.partial(self._on_path, topic),
                                     latched)
        self.pub = self.create_publisher(MarkerArray, "robot_markers", 10)
        self.timer = self.create_timer(1.0 / float(self.p["rate"]), self.publish)
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def _on_set_parameters(self, params):
        result = check_sets(self, params)
        for p in params if result.successful else ():
            if p.name == "rate":
                self.timer.timer_period_ns = int(1e9 / float(p.value))
            elif p.name == "trail":
                self._trail = deque(self._trail, maxlen=int(p.value))
                self._base_trail = deque(self._base_trail, maxlen=int(p.value))
        return result

    def _parsed(self, what: str, parse, msg):
        """``parse(msg)``, or None and a throttled warning naming what was ignored."""
        try:
            return parse(msg)
        except InputError as exc:
            self.get_logger().warn(f"ignoring {what}: {exc}", throttle_duration_sec=1.0)
            return None

    def _on_base(self, msg, parse) -> None:
        base = self._parsed("base pose", parse, msg)
        if base is not None:
            self._base = base

    def _on_joints(self, msg: JointState) -> None:
        names = self.model.config.arm.joint_names
        arm = self._parsed("joint_states", lambda m: joint_positions_from_msg(m, names), msg)
        if arm is not None:
            self._arm, self._stamp = arm, msg.header.stamp

    def _on_goal(self, msg: PoseStamped) -> None:
        goal = self._parsed("goal_pose", pose_from_msg, msg)
        if goal is not None:
            self._goal = goal

    def _on_path(self, topic: str, msg: Path) -> None:
        self._paths[topic] = [(p.pose.position.x, p.pose.position.y, p.pose.position.z)
                              for p in msg.poses]

    def markers(self) -> MarkerArray:
        """The current markers (empty until a base pose and joint states have arrived)."""
        out = MarkerArray()
        if self._base is None or self._arm is None:
            return out
        q = np.concatenate((self._base, self._arm))
        stamp = self._stamp if self._stamp is not None else self.get_clock().now().to_msg()
        points = arm_points(self.model, q)
        ee = self.model.fkm(q)
        self._trail.append(dq.translation(ee))
        self._base_trail.append(np.array([q[0], q[1], 0.0]))

        def marker(ns: str, kind: int, **fields) -> Marker:
            m = Marker(ns=ns, id=0, type=kind, action=Marker.ADD, **fields)
            m.header.stamp, m.header.frame_id = stamp, self.p["frame_id"]
            m.pose.orientation.w = 1.0
            r, g, b, a = _COLORS[ns]
            m.color = ColorRGBA(r=r, g=g, b=b, a=a)
            return m

        base = marker("base", Marker.CYLINDER)
        base.pose.position.x, base.pose.position.y, base.pose.position.z = (
            float(q[0]), float(q[1]), 0.045)
        base.pose.orientation.w, base.pose.orientation.z = (float(np.cos(0.5 * q[2])),
                                                            float(np.sin(0.5 * q[2])))
        base.scale.x = base.scale.y = 0.34
        base.scale.z = 0.07
        links = marker("links", Marker.LINE_STRIP, points=[_point(p) for p in points])
        links.scale.x = 0.03
        joints = marker("joints", Marker.SPHERE_LIST, points=[_point(p) for p in points[:-1]])
        joints.scale.x = joints.scale.y = joints.scale.z = 0.04
        out.markers += [base, links, joints, self._arrow("end_effector", ee, marker)]
        if self._goal is not None:
            out.markers.append(self._arrow("goal", self._goal, marker))
        for ns, pts in (*self._paths.items(), ("driven_path", self._trail),
                        ("driven_base_path", self._base_trail)):
            if len(pts) >= 2:
                line = marker(ns, Marker.LINE_STRIP, points=[_point(p) for p in pts])
                line.scale.x = 0.01
                out.markers.append(line)
        return out

    @staticmethod
    def _arrow(ns: str, x: np.ndarray, marker) -> Marker:
        m = marker(ns, Marker.ARROW)
        xs = dq.shortest(x)
        p = dq.translation(xs)
        m.pose.position.x, m.pose.position.y, m.pose.position.z = (float(v) for v in p)
        o = m.pose.orientation
        o.w, o.x, o.y, o.z = (float(v) for v in xs[:4])
        m.scale.x, m.scale.y, m.scale.z = 0.12, 0.015, 0.015
        return m

    def publish(self) -> None:
        """Publish the markers of the latest state (nothing before the first)."""
        out = self.markers()
        if out.markers:
            self.pub.publish(out)
            self.published += 1


def main(args: list[str] | None = None) -> int:
    """The ``visualizer`` executable; returns its exit code."""
    return run_node(VisualizerNode, args, spec=SPEC)


if __name__ == "__main__":
    sys.exit(main())
