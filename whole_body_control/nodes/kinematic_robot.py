"""``kinematic_robot``: closes the loop in place of the real robot.

Subscribes ``wheel_velocities`` ([right, left], rad/s) and ``arm_joint_velocities`` (rad/s, in
the configured joint order), integrates them with :class:`whole_body_control.sim.plant.
KinematicPlant` (hard joint and speed limits) and publishes ``base_pose`` (PoseStamped, world
frame, as the ceiling tracker would), ``odom`` (nav_msgs/Odometry: the true pose in ``odom``,
the last step's twist in the body frame ``base_link``, covariances set, every step, at the same
stamps), ``joint_states`` (arm and wheel joints) and ``ground_truth`` (the true base pose in
``frame_id``, every step, without the tracker's noise, delay and dropouts).

* Real time (default): a timer at ``1 / period`` on the wall clock, each step integrating the
  wall time since the last (at most 5 periods: a late timer does not slow the robot down
  against the clock); commands older than
  ``command_timeout`` count as zero (the robot stops); optional measurement noise, delay,
  dropouts and a frame rate (``base_pose_rate``) on ``base_pose`` stand in for the tracker
  (stamped at capture time, as a tracker stamps its frames).
* ``lockstep``: this node owns ``/clock``.  It publishes the state of tick k at t = k T and
  waits for the controller's commands for that tick before integrating and advancing, so the loop
  runs as fast as the processes allow and is repeatable.  It starts once ``base_pose`` (or
  ``odom``) and ``joint_states`` have ``lockstep.subscribers`` subscribers each, and republishes
  the current tick if nothing answers within ``lockstep.resend`` s (a late joiner).
"""

from __future__ import annotations

import collections
import dataclasses
import sys
from typing import Any

import numpy as np
from geometry_msgs.msg import PoseStamped
from nav_msgs.msg import Odometry
from rclpy.clock import Clock, ClockType
from rclpy.node import Node
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rosgraph_msgs.msg import Clock as ClockMsg
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from whole_body_control.config import ConfigError
from whole_body_control.model.tf_tree import dynamic_transforms, static_transforms
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.nodes.cli import NodeSpec, Param
from whole_body_control.nodes.conversions import (
    base_pose_msg,
    joint_state_msg,
    odometry_msg,
    seconds_to_stamp,
    transform_msgs,
)
from whole_body_control.nodes.lifecycle import ACK_WINDOW, AckWindow, run_node
from whole_body_control.nodes.params import (
    check_sets,
    declare,
    declare_robot_parameters,
    node_options,
)
from whole_body_control.nodes.qos import stream_qos, writer_qos
from whole_body_control.sim.plant import KinematicPlant

try:  # a ROS install has it; `make venv` builds it (interfaces/build.sh)
    from tf2_msgs.msg import TFMessage
except ImportError:
    TFMessage = None

__all__ = ["DEFAULT_Q", "PARAMETERS", "SPEC", "KinematicRobotNode", "main"]

#: Real time: the longest step (in periods) a late timer integrates at once.
MAX_STEP_PERIODS = 5

#: [x, y, phi, theta_1..theta_5] at start for the default 5-joint arm (the thesis's start).
DEFAULT_Q = [0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]

PARAMETERS = (
    Param("initial_configuration", [], "[x, y, phi, q_1..n] at start (m, rad); default "
          f"{DEFAULT_Q} for a 5-joint DH arm, the joints mid-range for a described robot, "
          "zeros otherwise", read_only=True,
          type_name="double_array"),
    Param("period", 0.01, "s, integration step (and tick of lockstep time)", read_only=True,
          low=1e-4, high=1.0),
    Param("frame_id", "world", "frame of base_pose"),
    Param("odom_frame_id", "odom", "frame of odom's pose (REP 105)", read_only=True),
    Param("base_frame_id", "base_link", "odom's child frame: its twist is in this frame",
          read_only=True),
    Param("command_timeout", 0.5, "s: older commands count as zero (real time)", low=0.0),
    Param("lockstep", False, "own /clock and advance only when commands arrive",
          read_only=True),
    Param("lockstep.subscribers", 1, "start once base_pose (or odom) and joint_states have "
          "this many",
          read_only=True, low=0),
    Param("lockstep.max_ticks", 0, "stop advancing after this many ticks (0: never)", low=0),
    Param("lockstep.resend", 0.2, "s (wall): republish the tick if no command came", low=0.0),
    ACK_WINDOW,
    Param("noise.position_std", 0.0, "m, Gaussian noise on base_pose position (real time)",
          low=0.0),
    Param("noise.heading_std", 0.0, "rad, Gaussian noise on base_pose heading (real time)",
          low=0.0),
    Param("delay", 0.0, "s, base_pose measurement delay (real time)", low=0.0),
    Param("base_pose_rate", 0.0, "Hz: publish base_pose at this rate, as a ceiling tracker "
                                 "(about 30 Hz) does (real time; 0: every step)", low=0.0),
    Param("dropout", 0.0, "probability that a base_pose message is not sent (real time)",
          low=0.0, high=1.0),
    Param("seed", 0, "seed of the noise and dropouts", read_only=True),
    Param("reliable_commands", False, "reliable command readers in real time too (default "
                                      "best effort; lockstep is always reliable)",
          read_only=True),
)

SPEC = NodeSpec(
    name="kinematic_robot",
    summary="A kinematic stand-in for the robot: integrates the controller's wheel and joint "
            "velocities (with joint and speed limits) and publishes the base pose and joint "
            "states.",
    subscribes=(
        ("wheel_velocities", "std_msgs/Float64MultiArray", "rad/s, [right, left]"),
        ("arm_joint_velocities", "std_msgs/Float64MultiArray", "rad/s, joint order"),
    ),
    publishes=(
        ("base_pose", "geometry_msgs/PoseStamped", "as a ceiling tracker would (frame_id)"),
        ("odom", "nav_msgs/Odometry", "wheel odometry: odom -> base_link, body twist"),
        ("joint_states", "sensor_msgs/JointState", "arm and wheel joints"),
        ("ground_truth", "geometry_msgs/PoseStamped", "the true base pose, every step, "
                                                      "no noise, delay or slip (frame_id)"),
        ("/clock", "rosgraph_msgs/Clock", "lockstep only: the simulated time"),
    ),
    parameters=PARAMETERS,
    config_groups=("robot",),
    examples=(
        "kinematic_robot",
        "kinematic_robot --ros-args -p base_pose_rate:=30.0 -p delay:=0.05",
        "kinematic_robot --ros-args -p initial_configuration:=\"[0.0, 0.0, 1.57, 0.0, 0.1, "
        "-1.5, -1.3, 1.3]\"",
    ),
)


class KinematicRobotNode(Node):
    """A kinematic mobile manipulator that executes velocity commands.

    A subclass with another plant (:mod:`whole_body_control.nodes.mujoco_robot`) sets
    :attr:`NODE_NAME` and :attr:`PARAMETERS` and overrides :meth:`make_plant` and
    :meth:`odometry`."""

    NODE_NAME = "kinematic_robot"
    PARAMETERS: tuple[Param, ...] = PARAMETERS

    def __init__(self, **kwargs) -> None:
        super().__init__(self.NODE_NAME, **node_options(kwargs))
        self.model = WholeBody(declare_robot_parameters(self))
        n = self.model.n_arm
        if self.model.config.description:  # a described robot: its joints mid-range
            default_q = self.model.rest_configuration().tolist()
        else:
            default_q = DEFAULT_Q if n == 5 else [0.0] * (3 + n)
        p = declare(self, [dataclasses.replace(s, default=default_q)
                           if s.name == "initial_configuration" else s
                           for s in self.PARAMETERS])
        self.p = p
        q0 = p["initial_configuration"]
        try:
            self.model.check_q(q0)
        except ValueError:
            raise ConfigError(f"initial_configuration: {q0!r} is not allowed: needs {3 + n} "
                              f"entries [x, y, phi, q_1..q_{n}] (m, rad), all finite"
                              ) from None
        self.plant = self.make_plant(np.asarray(q0, dtype=float))
        self.period = float(p["period"])
        #: s the plant was last stepped by (real time: the wall time that passed)
        self.last_dt = self.period
        self._last_step: Any = None
        self.lockstep = bool(p["lockstep"])
        self.acks = AckWindow(self, int(p["lockstep.ack_window"]))
        self.rng = np.random.default_rng(int(p["seed"]))
        self._delayed: collections.deque = collections.deque()
        self.tick = 0
        self.t = 0.0
        self.malformed = 0
        self._wheels = np.zeros(2)
        self._arm = np.zeros(n)
        self._wheels_seen = 0
        self._arm_seen = 0
        self._wall = Clock(clock_type=ClockType.STEADY_TIME)
        self._last_command = self._wall.now()
        self._last_publish = self._wall.now()
        self._started = False
        self._next_frame: float | None = None

        out = writer_qos(lockstep=self.lockstep)
        self.pub_pose = self.create_publisher(PoseStamped, "base_pose", out)
        self.pub_odom = self.create_publisher(Odometry, "odom", out)
        # The truth beside what a tracker or the encoders report, as a simulator's ground-truth
        # plugin gives it: the report and animation draw it beside the controller's view.
        self.pub_truth = self.create_publisher(PoseStamped, "ground_truth", out)
        # /tf live where tf2_msgs imports: a ROS install, or a venv that `make venv` built it
        # into (interfaces/build.sh; the PyPI packages have none).
        self.pub_tf = self.pub_tf_static = None
        if TFMessage is not None:
            self.pub_tf = self.create_publisher(TFMessage, "/tf", out)
            self.pub_tf_static = self.create_publisher(TFMessage, "/tf_static", QoSProfile(
                depth=1, reliability=ReliabilityPolicy.RELIABLE,
                durability=DurabilityPolicy.TRANSIENT_LOCAL))
            self.pub_tf_static.publish(TFMessage(transforms=transform_msgs(
                static_transforms(self.model), self.get_clock().now().to_msg())))
        self.pub_joints = self.create_publisher(JointState, "joint_states", out)
        self.pub_clock = (self.create_publisher(ClockMsg, "/clock", out)
                          if self.lockstep else None)
        cmd_qos = stream_qos(lockstep=self.lockstep, reliable=bool(p["reliable_commands"]))
        self.create_subscription(Float64MultiArray, "wheel_velocities", self._on_wheels, cmd_qos)
        self.create_subscription(Float64MultiArray, "arm_joint_velocities", self._on_arm, cmd_qos)
        self._names = list(self.model.config.arm.joint_names) + list(
            self.model.config.base.wheel_joint_names)
        if self.lockstep:
            self.create_timer(0.02, self._lockstep_watchdog, clock=self._wall)
        else:
            self.create_timer(self.period, self._realtime_step, clock=self._wall)
        self.add_on_set_parameters_callback(self._on_set_parameters)

    def make_plant(self, q0: np.ndarray) -> Any:
        """The plant the node drives, at ``q0``: the kinematic plant."""
        return KinematicPlant(self.model, q0)

    def odometry(self) -> tuple[np.ndarray, float, float]:
        """What ``odom`` reports: the planar pose ``[x, y, phi]`` and the body speeds ``(v,
        w)``; the kinematic plant's wheels never slip, so its odometry is its true pose."""
        v, w = self.plant.body_speeds
        return self.plant.q[:3], v, w

    def _on_set_parameters(self, params):
        """Runtime changes of the noise, delay, rate, timeouts and frame take effect at once;
        the others are read-only (rclpy refuses them with that reason)."""
        result = check_sets(self, params)
        if result.successful:
            self.p.update({q.name: q.value for q in params if q.name in self.p})
        return result

    def describe(self) -> list[str]:
        """The start-up lines: clock, period, start configuration, frame."""
        q = ", ".join(f"{v:.3g}" for v in self.plant.q)
        return [f"{'lockstep (owns /clock)' if self.lockstep else 'real time'}, period "
                f"{self.period:g} s, starting at q = [{q}], base_pose in frame "
                f"{self.p['frame_id']!r}"]

    # ----------------------------------------------------------------------------- commands
    def _valid(self, msg: Float64MultiArray, size: int, topic: str) -> np.ndarray | None:
        data = np.asarray(msg.data, dtype=float)
        if data.shape != (size,) or not np.all(np.isfinite(data)):
            self.malformed += 1
            self.get_logger().warn(f"ignoring malformed {topic}: {list(msg.data)[:8]}",
                                   throttle_duration_sec=1.0)
            return None
        return data

    def _on_wheels(self, msg: Float64MultiArray) -> None:
        data = self._valid(msg, 2, "wheel_velocities")
        if data is not None:
            self._wheels, self._wheels_seen = data, self._wheels_seen + 1
            self._last_command = self._wall.now()
            self._maybe_advance()

    def _on_arm(self, msg: Float64MultiArray) -> None:
        data = self._valid(msg, self.model.n_arm, "arm_joint_velocities")
        if data is not None:
            self._arm, self._arm_seen = data, self._arm_seen + 1
            self._last_command = self._wall.now()
            self._maybe_advance()

    # ----------------------------------------------------------------------------- lockstep
    def _lockstep_watchdog(self) -> None:
        if not self._started:
            need = int(self.p["lockstep.subscribers"])
            # The base pose goes to a controller as base_pose or, with its
            # base_pose_source: odom, as odom: either counts.
            base = max(self.pub_pose.get_subscription_count(),
                       self.pub_odom.get_subscription_count())
            if base >= need and self.pub_joints.get_subscription_count() >= need:
                self._started = True
                self._publish_state()
            return
        max_ticks = int(self.p["lockstep.max_ticks"])
        if max_ticks and self.tick >= max_ticks:
            return
        waited = (self._wall.now() - self._last_publish).nanoseconds * 1e-9
        if waited > float(self.p["lockstep.resend"]):
            self._publish_state()

    def _maybe_advance(self) -> None:
        if not self.lockstep or not self._started:
            return
        if self._wheels_seen > self.tick and self._arm_seen > self.tick:
            max_ticks = int(self.p["lockstep.max_ticks"])
            if max_ticks and self.tick >= max_ticks:
                return
            self.plant.step(np.concatenate((self._wheels, self._arm)), self.period)
            self.acks.tick()  # a recorder behind by a window: wait for it
            self.tick += 1
            self.t = self.tick * self.period
            self._publish_state()

    # ----------------------------------------------------------------------------- real time
    def _realtime_step(self) -> None:
        age = (self._wall.now() - self._last_command).nanoseconds * 1e-9
        u = np.concatenate((self._wheels, self._arm))
        if age > float(self.p["command_timeout"]):
            u = np.zeros_like(u)  # stale commands: stop
        # The time that really passed: a late timer on a busy machine must not slow the robot
        # down against the wall clock (a fixed step made it lag, and a moving goal ran away
        # from it); capped, so a stalled process does not leap.
        now = self._wall.now()
        elapsed = self.period if self._last_step is None else (
            now - self._last_step).nanoseconds * 1e-9
        self._last_step = now
        self.last_dt = min(max(elapsed, 0.0), MAX_STEP_PERIODS * self.period)
        self.plant.step(u, self.last_dt)
        self.tick += 1
        self._publish_state()

    # ----------------------------------------------------------------------------- state
    def _publish_state(self) -> None:
        self._last_publish = self._wall.now()
        if self.lockstep:
            stamp = seconds_to_stamp(self.t)
        else:
            stamp = self.get_clock().now().to_msg()
        q = self.plant.q
        joints = joint_state_msg(self._names, np.concatenate((q[3:], self.plant.wheel_positions)),
                                 np.concatenate((self._arm, self._wheels)), stamp)
        self.pub_truth.publish(base_pose_msg(q[:3], stamp, self.p["frame_id"]))
        pose = q[:3].copy()
        if not self.lockstep:
            pose[:2] += self.rng.normal(0.0, float(self.p["noise.position_std"]), 2)
            pose[2] += self.rng.normal(0.0, float(self.p["noise.heading_std"]))
        pose_msg = base_pose_msg(pose, stamp, self.p["frame_id"])
        # Wheel odometry (no tracker noise or delay), every step, twist in the body frame: the
        # last step's.
        odom_pose, v, w = self.odometry()
        self.pub_odom.publish(odometry_msg(odom_pose, v, w, stamp, self.p["odom_frame_id"],
                                           self.p["base_frame_id"]))
        self.pub_joints.publish(joints)
        if self.pub_tf is not None:
            self.pub_tf.publish(TFMessage(transforms=transform_msgs(
                dynamic_transforms(self.model, q, self.plant.wheel_positions), stamp)))
        if self.pub_clock is not None:  # lockstep
            self.pub_pose.publish(pose_msg)
            # The controller ticks on the stamps of the two messages above; /clock follows them
            # so that the controller starts computing before it is sent.
            self.pub_clock.publish(ClockMsg(clock=stamp))
            return
        measure = True
        rate = float(self.p["base_pose_rate"])
        if rate > 0.0:  # a tracker's frame rate: measure on its frames only
            now = self._wall.now().nanoseconds * 1e-9
            measure = self._next_frame is None or now >= self._next_frame
            if measure:
                # Frames on the tracker's own schedule, every 1/rate s: counted from the tick
                # that took the last one, 10 ms ticks stretched 33 ms frames to 40 (25 Hz).
                period = 1.0 / rate
                nxt = (now if self._next_frame is None else self._next_frame) + period
                self._next_frame = nxt if nxt > now else now + period
        if measure and self.rng.random() >= float(self.p["dropout"]):
            delay = float(self.p["delay"])
            self._delayed.append((self._wall.now().nanoseconds + int(delay * 1e9), pose_msg))
        while self._delayed and self._delayed[0][0] <= self._wall.now().nanoseconds:
            self.pub_pose.publish(self._delayed.popleft()[1])


def main(args: list[str] | None = None) -> int:
    """The ``kinematic_robot`` executable; returns its exit code."""
    return run_node(KinematicRobotNode, args, spec=SPEC)


if __name__ == "__main__":
    sys.exit(main())
