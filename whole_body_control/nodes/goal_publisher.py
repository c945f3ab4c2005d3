"""``goal_publisher``: publishes end-effector goals (``goal_pose``, PoseStamped) from a file.

The goals file is YAML::

    frame_id: world
    goals:                       # one or more; each a configuration (its FK) or a pose
      - {position: [1.0, 0.5, 0.3], orientation: [1.0, 0.0, 0.0, 0.0]}   # w, x, y, z
      - {configuration: [0.9, 0.6, 0.5, 0.2, 0.3, -1.7, -1.1, 1.0]}
    moving:                      # optional: the last goal moves (tracking), from its pose
      kind: circle                 # line | circle | figure_eight | file
      speed: 0.1                   # m/s (figure_eight: the mean speed)
      direction: 0.0               # rad: the heading it sets off along, world frame
      radius: 0.5                  # m: circle (negative: turning right), figure_eight's loops
      file: path.csv               # kind file: rows t, x, y, z, qw, qx, qy, qz
    # or the older form: velocity: [vx, vy, vz] (m/s, world), yaw_rate: rad/s

With one goal it is held; with several, the next is sent once the controller's ``status``
reports ``converged`` for the current one (pick the cube, then the basket).  Goals are
republished at ``rate`` Hz so a controller that starts later gets them; with no file the
``goal.position`` / ``goal.orientation`` parameters give one fixed goal (settable at runtime);
with neither, nothing is published and the node says so (it never invents a goal).  A moving
goal is published with its exact velocity on ``goal_twist`` (TwistStamped, the goal frame's
origin in the world frame, same stamp), so the controller needs no estimate; its time runs on
the node's clock (sim time in lockstep experiments) from the first publication.
"""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import yaml
from diagnostic_msgs.msg import DiagnosticArray
from geometry_msgs.msg import PoseStamped, TwistStamped
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import QoSProfile, ReliabilityPolicy
from rclpy.time import Time

from whole_body_control.config import ConfigError
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.nodes.cli import NodeSpec, Param
from whole_body_control.nodes.conversions import pose_msg, twist_msg
from whole_body_control.nodes.lifecycle import run_node
from whole_body_control.nodes.params import (
    check_sets,
    declare,
    declare_robot_parameters,
    node_options,
)
from whole_body_control.planning import MOTIONS, GoalMotion, SampledMotion

__all__ = ["PARAMETERS", "SPEC", "GoalPublisherNode", "load_goals", "main", "motion_of"]


def load_goals(path: str | Path, model: WholeBody) -> tuple[list[np.ndarray], dict, str]:
    """``(goals, moving, frame_id)`` of a goals file; ConfigError with the reason if bad."""
    try:
        tree = yaml.safe_load(Path(path).read_text()) or {}
    except (OSError, yaml.YAMLError) as exc:
        raise ConfigError(f"cannot read goals file {path}: {exc}") from exc
    goals = []
    for i, g in enumerate(tree.get("goals", [])):
        if not isinstance(g, dict) or not ("configuration" in g or {"position",
                                                                    "orientation"} <= set(g)):
            keys = ", ".join(map(repr, g)) if isinstance(g, dict) else repr(g)
            raise ConfigError(f"{path}: goals[{i}] needs configuration, or position and "
                              f"orientation; it has {keys}")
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
    moving = tree.get("moving") or {}
    if not isinstance(moving, dict):
        raise ConfigError(f"{path}: moving must be a mapping, got {moving!r}")
    kind = moving.get("kind")
    if kind is not None and kind not in (*MOTIONS, "file"):
        raise ConfigError(f"{path}: moving.kind must be one of {', '.join((*MOTIONS, 'file'))}; "
                          f"got {kind!r}")
    return goals, moving, str(tree.get("frame_id", "world"))


def motion_of(moving: dict, x0: np.ndarray, base: Path | None = None
              ) -> GoalMotion | SampledMotion | None:
    """The motion a goals file's ``moving`` section describes, starting at pose ``x0``."""
    kind = moving.get("kind")
    if kind is None:
        return None
    try:
        if kind == "file":
            path = Path(moving["file"])
            if base is not None and not path.is_absolute():
                path = base / path
            return SampledMotion.from_csv(str(path))
        return GoalMotion(kind, x0, float(moving.get("speed", 0.1)),
                          float(moving.get("direction", 0.0)), float(moving.get("radius", 0.5)))
    except (KeyError, OSError, ValueError) as exc:
        raise ConfigError(f"moving: {exc}") from exc


def _position(value: list) -> str | None:
    return None if len(value) in (0, 3) else "needs 3 entries [x, y, z] in m (or none)"


def _orientation(value: list) -> str | None:
    if len(value) != 4:
        return "needs 4 entries [w, x, y, z]"
    norm = math.sqrt(sum(v * v for v in value))
    return None if abs(norm - 1.0) <= 1e-3 else (
        f"must be a unit quaternion [w, x, y, z] (its norm is {norm:.4g})")


PARAMETERS = (
    Param("goals_file", "", "YAML file of goals (see below); read at start", read_only=True),
    Param("goal.position", [], "m: one fixed goal when no goals_file is given; settable at "
          "runtime (the goal moves there)", type_name="double_array", check=_position),
    Param("goal.orientation", [1.0, 0.0, 0.0, 0.0], "w, x, y, z of that goal",
          check=_orientation),
    Param("frame_id", "world", "frame of goal_pose when no goals_file is given",
          read_only=True),
    Param("rate", 10.0, "Hz, republication rate", read_only=True, low=1e-3, high=1000.0),
    Param("wait_subscribers", 0, "publish nothing until goal_pose has this many subscribers "
          "(experiment: the controller and the recorder, so the bag has the first goal the "
          "controller used)", read_only=True, low=0),
)

SPEC = NodeSpec(
    name="goal_publisher",
    summary="Publishes end-effector goals on goal_pose: a goals file (one goal, a sequence "
            "advanced on the controller's 'converged', or a moving goal) or one goal from "
            "parameters.  With neither it publishes nothing and waits.",
    subscribes=(("status", "diagnostic_msgs/DiagnosticArray", "the controller's mode"),),
    publishes=(
        ("goal_pose", "geometry_msgs/PoseStamped", "the current goal, at `rate` Hz"),
        ("goal_twist", "geometry_msgs/TwistStamped", "a moving goal's velocity (world frame)"),
    ),
    parameters=PARAMETERS,
    config_groups=("robot",),
    notes=("goals file (YAML):", "  frame_id: world",
           "  goals:   # each a pose (w, x, y, z) or a configuration (its forward kinematics)",
           "    - {position: [1.0, 0.5, 0.3], orientation: [1.0, 0.0, 0.0, 0.0]}",
           "    - {configuration: [0.9, 0.6, 0.5, 0.2, 0.3, -1.7, -1.1, 1.0]}",
           "  moving: {kind: circle, speed: 0.1, direction: 0.0, radius: 0.5}  # optional: "
           "line | circle | figure_eight | file"),
    examples=(
        "goal_publisher --ros-args -p goals_file:=goals.yaml",
        "goal_publisher --ros-args -p \"goal.position:=[1.0, 0.5, 0.3]\"",
        "ros2 param set /goal_publisher goal.position \"[0.8, -0.4, 0.3]\"   # a new goal",
        "param set /goal_publisher goal.position \"[0.8, -0.4, 0.3]\"        # from the .venv",
    ),
)


class GoalPublisherNode(Node):
    """Publishes the end effector's goals: from a goals file in sequence, or ``goal.position``."""
    def __init__(self, **kwargs) -> None:
        super().__init__("goal_publisher", **node_options(kwargs))
        self.model = WholeBody(declare_robot_parameters(self))
        p = declare(self, PARAMETERS)
        self.p = p
        self.source = "none"
        if p["goals_file"]:
            self.goals, self.moving, self.frame_id = load_goals(p["goals_file"], self.model)
            self.source = f"goals_file {p['goals_file']}"
        elif p["goal.position"]:
            self.goals = [self._parameter_goal(p["goal.position"], p["goal.orientation"])]
            self.moving, self.frame_id = {}, p["frame_id"]
            self.source = "parameters goal.position and goal.orientation"
        else:  # never invent a goal: wait for one
            self.goals, self.moving, self.frame_id = [], {}, p["frame_id"]
        self.index = 0
        self._armed = False
        self._t0: Time | None = None
        base = Path(p["goals_file"]).parent if p["goals_file"] else None
        self.motion = motion_of(self.moving, self.goals[-1], base) if self.goals else None
        qos = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)
        self.pub = self.create_publisher(PoseStamped, "goal_pose", qos)
        self.pub_twist = self.create_publisher(TwistStamped, "goal_twist", qos)
        self.create_subscription(DiagnosticArray, "status", self._on_status, qos)
        # Republished on the wall clock: under sim time the clock stands still until the
        # controller has a goal, so a sim-time timer would never send the first one.  The goal's
        # stamp and a moving goal's time come from the node's clock.
        self.create_timer(1.0 / float(p["rate"]), self.publish_goal,
                          clock=Clock(clock_type=ClockType.STEADY_TIME))

        self.add_on_set_parameters_callback(self._on_set_parameters)

    @staticmethod
    def _parameter_goal(position: list, orientation: list) -> np.ndarray:
        return dq.dual_quaternion_from_pose(np.asarray(position, float),
                                            np.asarray(orientation, float), tol=1e-3)

    def _on_set_parameters(self, params):
        """``goal.position`` / ``goal.orientation`` set at runtime replace the goal."""
        result = check_sets(self, params)
        changes = {q.name: list(q.value) for q in params if q.name.startswith("goal.")}
        if not result.successful or not changes:
            return result
        if self.p["goals_file"]:
            result.successful = False
            result.reason = "goals come from goals_file; goal.* applies without one"
            return result
        self.p.update(changes)
        if self.p["goal.position"]:
            self.goals, self.index, self.motion, self._t0 = [
                self._parameter_goal(self.p["goal.position"], self.p["goal.orientation"])], 0, \
                None, None
            self.source = "parameters goal.position and goal.orientation"
            self.get_logger().info("new goal: " + self._describe_goal(self.goals[0]))
        return result

    def _describe_goal(self, x: np.ndarray) -> str:
        p = ", ".join(f"{v:.3f}" for v in dq.translation(x))
        r = ", ".join(f"{v:.3f}" for v in x[:4])
        return f"position [{p}] m, orientation [{r}] (w, x, y, z) in frame {self.frame_id!r}"

    def describe(self) -> list[str]:
        """The start-up lines: which goals, from where."""
        if not self.goals:
            return ["no goal configured: publishing nothing until goal.position is set "
                    "(ros2 param set /goal_publisher goal.position \"[x, y, z]\"; from the .venv: "
                    "param set ...) or the node is started with goals_file"]
        lines = [f"{len(self.goals)} goal(s) from {self.source}"
                 + (f", the last moving ({self.moving.get('kind', 'velocity')})"
                    if self.moving else "")]
        lines += [f"goal {i + 1}: {self._describe_goal(x)}" for i, x in enumerate(self.goals)]
        return lines

    def current(self, t: float) -> np.ndarray:
        """The goal at time ``t`` (s since the first publication)."""
        x = self.goals[self.index]
        if self.motion is not None and self.index == len(self.goals) - 1:
            return self.motion.reference(t).x_ref
        if self.moving and self.index == len(self.goals) - 1:
            v = np.asarray(self.moving.get("velocity", [0.0, 0.0, 0.0]), float)
            yaw = float(self.moving.get("yaw_rate", 0.0)) * t
            r = np.array([math.cos(0.5 * yaw), 0.0, 0.0, math.sin(0.5 * yaw)])
            p = dq.translation(x) + v * t
            x = dq.dual_quaternion_from_translation_rotation(p, dq.qmult(r, x[:4]))
        return x

    def publish_goal(self) -> None:
        """Publish the goal due now (nothing without one, or before ``wait_subscribers``
        subscribers have matched)."""
        if not self.goals:
            return
        if self.pub.get_subscription_count() < int(self.p["wait_subscribers"]):
            return
        now = self.get_clock().now()
        if self._t0 is None:
            self._t0 = now
        t = (now - self._t0).nanoseconds * 1e-9
        stamp = now.to_msg()
        if self.motion is not None and self.index == len(self.goals) - 1:
            ref = self.motion.reference(t)
            linear, angular = dq.velocity_from_body_twist(ref.x_ref, ref.twist)
            self.pub_twist.publish(twist_msg(linear, angular, stamp, self.frame_id))
            self.pub.publish(pose_msg(ref.x_ref, stamp, self.frame_id))
            return
        self.pub.publish(pose_msg(self.current(t), stamp, self.frame_id))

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
    """The ``goal_publisher`` executable; returns its exit code."""
    return run_node(GoalPublisherNode, args, spec=SPEC)


if __name__ == "__main__":
    sys.exit(main())
