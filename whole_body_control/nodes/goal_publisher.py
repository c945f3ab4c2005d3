"""``goal_publisher``: publishes end-effector goals (``goal_pose``, PoseStamped) from a file.

The goals file is YAML::

    frame_id: world
    goals:                       # one or more; each a configuration (its FK) or a pose
      - {position: [1.0, 0.5, 0.3], orientation: [1.0, 0.0, 0.0, 0.0]}   # w, x, y, z
      - {configuration: [0.9, 0.6, 0.5, 0.2, 0.3, -1.7, -1.1, 1.0]}
    moving:                      # optional: the last goal moves (tracking)
      velocity: [0.05, 0.0, 0.0]   # m/s, in the world frame
      yaw_rate: 0.0                # rad/s about the world z axis through the goal

With one goal it is held; with several, the next is sent once the controller's ``status``
reports ``converged`` for the current one (pick the cube, then the basket).  Goals are
republished at ``rate`` Hz so a controller that starts later gets them; with no file the
``goal.position`` / ``goal.orientation`` parameters give one fixed goal.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped
from rcl_interfaces.msg import ParameterDescriptor
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy

from whole_body_control import dual_quaternion as dq
from whole_body_control.config import ConfigError
from whole_body_control.kinematics.whole_body import WholeBody
from whole_body_control.nodes.conversions import pose_msg
from whole_body_control.nodes.lifecycle import run_node
from whole_body_control.nodes.params import declare_robot_parameters

__all__ = ["GoalPublisherNode", "load_goals", "main"]


def load_goals(path: str | Path, model: WholeBody) -> tuple[list[np.ndarray], dict, str]:
    """``(goals, moving, frame_id)`` of a goals file; ConfigError with the reason if bad."""
    try:
        tree = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"cannot read goals file {path}: {exc}") from exc
    goals = []
    for i, g in enumerate(tree.get("goals", [])):
        try:
            if "configuration" in g:
                goals.append(model.fkm(model.check_q(g["configuration"])))
            else:
                goals.append(dq.dual_quaternion_from_pose(np.asarray(g["position"], float),
                                                          np.asarray(g["orientation"], float),
                                                          tol=1e-3))
        except (KeyError, TypeError, ValueError) as exc:
            raise ConfigError(f"{path}: goals[{i}]: {exc}") from exc
    if not goals:
        raise ConfigError(f"{path}: no goals")
    return goals, tree.get("moving") or {}, str(tree.get("frame_id", "world"))


class GoalPublisherNode(Node):
    def __init__(self, **kwargs) -> None:
        super().__init__("goal_publisher", **kwargs)
        self.model = WholeBody(declare_robot_parameters(self))
        p = {}
        for name, default, text in (
            ("goals_file", "", "YAML file of goals (see the module docs)"),
            ("goal.position", [1.0, 0.5, 0.3], "m, used when no goals_file is given"),
            ("goal.orientation", [1.0, 0.0, 0.0, 0.0], "w, x, y, z"),
            ("frame_id", "world", "frame of goal_pose when no goals_file is given"),
            ("rate", 10.0, "Hz, republication rate"),
        ):
            self.declare_parameter(name, default, ParameterDescriptor(description=text))
            p[name] = self.get_parameter(name).value
        if p["goals_file"]:
            self.goals, self.moving, self.frame_id = load_goals(p["goals_file"], self.model)
        else:
            self.goals = [dq.dual_quaternion_from_pose(np.asarray(p["goal.position"], float),
                                                       np.asarray(p["goal.orientation"], float),
                                                       tol=1e-3)]
            self.moving, self.frame_id = {}, p["frame_id"]
        self.index = 0
        self._armed = False
        self._t0 = None
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(PoseStamped, "goal_pose", qos)
        self.create_subscription(DiagnosticArray, "status", self._on_status, qos)
        self.create_timer(1.0 / float(p["rate"]), self.publish_goal)

    def current(self, t: float) -> np.ndarray:
        """The goal at time ``t`` (s since the first publication)."""
        x = self.goals[self.index]
        if self.moving and self.index == len(self.goals) - 1:
            v = np.asarray(self.moving.get("velocity", [0.0, 0.0, 0.0]), float)
            yaw = float(self.moving.get("yaw_rate", 0.0)) * t
            r = np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])
            p = dq.translation(x) + v * t
            x = dq.dual_quaternion_from_translation_rotation(p, dq.qmult(r, x[:4]))
        return x

    def publish_goal(self) -> None:
        now = self.get_clock().now()
        if self._t0 is None:
            self._t0 = now
        t = (now - self._t0).nanoseconds * 1e-9
        self.pub.publish(pose_msg(self.current(t), now.to_msg(), self.frame_id))

    def _on_status(self, msg: DiagnosticArray) -> None:
        if not msg.status or self.index >= len(self.goals) - 1:
            return
        converged = msg.status[0].message.startswith("converged")
        if not converged:
            self._armed = True  # the controller has left the last goal's "converged"
        elif self._armed:
            self._armed = False
            self.index += 1
            self.get_logger().info(f"goal {self.index} of {len(self.goals) - 1} reached; next")
            self.publish_goal()


def main(args: list[str] | None = None) -> int:
    try:
        return run_node(GoalPublisherNode, args)
    except ConfigError as exc:
        print(f"goal_publisher: {exc}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
