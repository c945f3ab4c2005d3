"""``controller``: the whole-body controller node (a thin adapter around the pure control laws).

Subscribes ``base_pose`` (PoseStamped), ``goal_pose`` (PoseStamped), ``joint_states``
(JointState) and, optionally, ``goal_twist`` (TwistStamped: the goal's velocity, world frame);
publishes ``wheel_velocities`` and ``arm_joint_velocities`` (Float64MultiArray,
rad/s; wheels [right, left]), ``end_effector_pose`` (PoseStamped), ``status``
(diagnostic_msgs/DiagnosticArray: mode and reason, error, Lyapunov terms, kp, clamped joints,
saturation), ``controller_state`` (Float64MultiArray with labelled entries, for plots and
analysis), ``planned_path`` and ``planned_base_path`` (nav_msgs/Path of the end effector and
the base, once per plan, transient local) and, when ``publish_cmd_vel`` is set, ``cmd_vel``
(TwistStamped) for robots driven by diff_drive_controller.

Obstacles (``controller.solver: qp``): those of ``obstacles_file`` (a YAML file with the
scenario's ``obstacles:`` list) and those the ``obstacles`` topic shows (visualization_msgs/
MarkerArray: SPHERE, CYLINDER and CUBE markers by namespace and id; DELETE and DELETEALL; a
marker's lifetime; an obstacle that moves has its velocity estimated from its markers' stamps).
The QP keeps every part of the robot ``safety_distance`` from them, plans go around them, a goal
inside one is refused; ``obstacle_markers`` shows what the controller keeps clear of.

Goals go through :class:`~whole_body_control.planning.ReferenceGenerator`: with
``controller.reference: planned`` a fixed goal is reached along a planned whole-body reference;
a moving goal (a ``goal_twist`` received within ``goal_twist.timeout``, or a twist estimated from
successive ``goal_pose`` stamps) is tracked with feed-forward, its pose extrapolated to each tick.

In real time a new goal is planned in a worker process (:mod:`whole_body_control.planning.
worker`) while the loop keeps ticking on the plan it follows, or holds still; the plan is taken
up at the first tick after it is ready, timed from the motion of the plan it takes over, and
one over ``planning_budget`` is given up (the goal refused).  In real time each tick reads the
newest ``base_pose``, ``joint_states`` and ``goal_pose`` that came since the last (their
callbacks only keep the serialized message), so inputs at motion-capture rates (kHz) do not
starve the loop.  Lockstep takes every message and plans inside the tick (deterministic runs).

Modes: ``waiting`` (no goal or no inputs yet), ``moving``, ``converged`` (the stop criterion
holds), ``halted`` (stale or invalid input, or an error in the law; zero velocities are sent).
In ``lockstep`` mode (experiments on sim time) a tick is computed when base pose and joint states
with a new, common stamp have arrived, so the loop runs as fast as the processes allow and two
runs are identical; otherwise a timer ticks at ``1 / controller.period`` on the node's clock.
"""

from __future__ import annotations

import json
import sys
import time
from collections.abc import Callable, Iterator
from functools import partial
from pathlib import Path as FilePath

import numpy as np
import rclpy
import yaml
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus, KeyValue
from geometry_msgs.msg import PoseStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
from rcl_interfaces.msg import SetParametersResult
from rclpy.node import Node
from rclpy.parameter import Parameter
from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray, String
from visualization_msgs.msg import Marker, MarkerArray

from whole_body_control.config import ConfigError, ControllerConfig
from whole_body_control.control import Reference, StepResult, make_controller, warm_up
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import (
    VELOCITY,
    ObstacleError,
    closest_points,
    obstacle_rows,
)
from whole_body_control.model.obstacle_map import ObstacleMap
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.nodes.cli import BASE_POSE_SOURCES, NodeSpec, Param
from whole_body_control.nodes.conversions import (
    InputError,
    array_msg,
    base_pose_from_msg,
    base_pose_from_odometry,
    clearance_markers,
    joint_positions_from_msg,
    obstacle_from_marker,
    obstacle_markers,
    path_msg,
    pose_from_msg,
    pose_msg,
    seconds_to_stamp,
    stamp_to_seconds,
    velocity_from_twist_msg,
)
from whole_body_control.nodes.lifecycle import ACK_WINDOW, AckWindow, run_node
from whole_body_control.nodes.lockstep import LockstepGate
from whole_body_control.nodes.params import (
    check_sets,
    declare,
    declare_controller_parameters,
    declare_robot_parameters,
    node_options,
    validate_controller_change,
)
from whole_body_control.nodes.qos import RELIABLE_DEEP, goal_qos, stream_qos, writer_qos
from whole_body_control.nodes.supervision import (
    GoalSequence,
    InputFreshness,
    ModeStatus,
    ProgressWatch,
)
from whole_body_control.nodes.timing import LoopStats
from whole_body_control.planning import GoalTwistEstimator, ReferenceGenerator
from whole_body_control.planning import warm_up as warm_up_planner
from whole_body_control.records.bag_io import SETTINGS_TOPIC, settings_custom_data
from whole_body_control.records.state_layout import state_labels, state_vector
from whole_body_control.sim.runner import STUCK_TIME, StopCriterion
from whole_body_control.sim.sensing import BasePosePredictor

#: s of warm-up after which the controller says it is compiling.
WARM_UP_NOTICE = 2.0

__all__ = ["PARAMETERS", "SPEC", "ControllerNode", "main"]


def _entries(check: Callable[[str], str | None]) -> Callable[[list], str | None]:
    return lambda values: next((p for p in map(check, values) if p), None)


def _non_empty(values: list) -> str | None:
    return None if values else "needs at least one entry"


def load_obstacles(path: str) -> np.ndarray:
    """The obstacle rows of an ``obstacles_file`` (a YAML file with an ``obstacles:`` list in
    the scenario's format; '' for none); ConfigError naming what is wrong."""
    if not path:
        return obstacle_rows([])
    try:
        tree = yaml.safe_load(FilePath(path).read_text())
    except OSError as exc:
        raise ConfigError(f"obstacles_file {path}: cannot be read ({exc.strerror})") from exc
    except yaml.YAMLError as exc:
        raise ConfigError(f"obstacles_file {path}: not YAML ({exc})") from exc
    if not isinstance(tree, dict) or set(tree) != {"obstacles"} or not isinstance(
            tree["obstacles"], list):
        raise ConfigError(f"obstacles_file {path}: must hold one key, obstacles: a list of "
                          "sphere, cylinder, box and plane entries (docs/constraints.md)")
    try:
        return obstacle_rows(tree["obstacles"], f"obstacles_file {FilePath(path).name}: obstacles")
    except ObstacleError as exc:
        raise ConfigError(str(exc)) from exc


def _wait_entry(entry: str) -> str | None:
    if not entry:
        return None
    topic, sep, count = entry.partition("=")
    return None if sep and topic.strip() and count.strip().isdigit() else (
        f"entries are TOPIC=COUNT (e.g. wheel_velocities=1), got {entry!r}")


PARAMETERS = (
    Param("frame_id", "world", "frame of base_pose, goal_pose and end_effector_pose",
          read_only=True),
    Param("lockstep", False, "tick on each new (base_pose, joint_states) stamp, for sim time",
          read_only=True),
    Param("base_pose_source", "base_pose", "base_pose (PoseStamped: a ceiling tracker) | odom "
          "(nav_msgs/Odometry: wheel odometry; goals then in its frame, set frame_id)",
          read_only=True, choices=BASE_POSE_SOURCES),
    Param("hold_when_converged", False, "stop publishing commands once converged (lockstep "
                                        "experiments: the robot's clock then stops)"),
    Param("timeouts.base_pose", 0.5, "s without base_pose before halting (0: never)", low=0.0),
    Param("timeouts.joint_states", 0.5, "s without joint_states before halting (0: never)",
          low=0.0),
    Param("stop.threshold", [1e-4], "converged when ||vec8(1 - x~)|| (or ||u_f||) is below; "
                                    "one entry per goal of a sequence, the last repeats",
          low=0.0, check=_non_empty),
    Param("stop.hold_ticks", [50], "... for this many consecutive ticks (per goal)", low=1,
          check=_non_empty),
    Param("stop.measure", ["error"], "error | command (per goal)",
          check=lambda v: _non_empty(v) or _entries(
              lambda m: None if m in ("error", "command") else "entries are error or command")(
              v)),
    Param("lockstep.wait_subscribers", [""], "topic=count entries: compute no tick (in real "
                                             "time: stand still) before these publishers have "
                                             "that many matched subscribers (a recorder that "
                                             "joined)",
          read_only=True, check=_entries(_wait_entry)),
    ACK_WINDOW,
    Param("max_goal_distance", 20.0, "m: goals farther from the base are rejected", low=0.0),
    Param("unreachable", "refuse", "a goal the inverse kinematics cannot reach within the joint "
          "limits: refuse (the robot stays still until another goal) | nearest (go to the "
          "nearest pose and stop there)", choices=("refuse", "nearest")),
    Param("unreachable_tolerance", 1e-3, "||vec8(1 - x~)|| the nearest pose may miss a goal by "
          "before the goal counts as unreachable", low=0.0),
    Param("planning_budget", 1.0, "s of the planner's CPU time a new goal's plan may take in "
          "real time (or ten times that on the wall clock: a busy machine stretches a plan's "
          "wall time, not its CPU time); it is made beside the loop, which keeps ticking on the "
          "current plan (or holds still), and a slower one is abandoned and the goal refused "
          "(0: no limit; lockstep plans inside the tick and always waits)", low=0.0),
    Param("stuck_time", STUCK_TIME, "s: once a plan has ended, an error that has not fallen by "
          "a tenth for this long is reported (status reason 'stuck', a warning; 0: never)",
          low=0.0),
    Param("stuck_action", "continue", "once stuck: continue (keep trying) | stop (hold still "
          "until another goal)", choices=("continue", "stop")),
    Param("executor", "events", "real time: events (rclpy's events executor: callbacks in "
          "arrival order, least overhead) | single (the single-threaded executor: a due tick "
          "runs before the messages waiting; tracking a moving goal was 1000x less accurate "
          "with it in a test); lockstep always uses events",
          read_only=True, choices=("events", "single")),
    Param("obstacles_file", "", "YAML file with an obstacles: list (the scenario's format: "
          "sphere, cylinder, box, plane, each with an optional velocity) the controller keeps "
          "clear of, with controller.solver: qp; the obstacles topic adds more", read_only=True),
    Param("publish_cmd_vel", False, "also publish the base command as TwistStamped cmd_vel",
          read_only=True),
    Param("reliable_inputs", False, "reliable base_pose/joint_states readers in real time too "
                                    "(default best effort: a lost sample then does not hold the "
                                    "newer ones back; lockstep is always reliable)",
          read_only=True),
    Param("status_period", 0.1, "s between status messages (node clock); a change of mode or a "
                                "rejected input is published at once; 0: every tick", low=0.0),
    Param("goal_twist.timeout", 0.5, "s: a goal_twist this old no longer applies", low=0.0),
    Param("goal_twist.estimate", True, "estimate a goal's twist from successive goal_pose "
                                       "stamps when no goal_twist comes"),
    Param("goal_twist.window", 0.5, "s of goal_pose samples the estimate fits a line to",
          low=1e-3),
    Param("goal_twist.min_speed", 0.02, "m/s: a slower estimated goal counts as fixed", low=0.0),
    Param("goal_twist.min_rate", 0.05, "rad/s: ... and a slower-turning one", low=0.0),
    Param("latency_compensation", True, "carry base_pose from its stamp (capture time) to the "
                                        "tick with the commands sent since (real time)"),
    Param("latency_compensation.horizon", 0.25, "s: the longest such prediction", low=0.0),
)

SPEC = NodeSpec(
    name="controller",
    summary="The whole-body controller: drives the end effector to goal_pose (or along a "
            "moving goal) with wheel and arm joint velocities.",
    subscribes=(
        ("base_pose", "geometry_msgs/PoseStamped", "base pose in frame_id (x, y, yaw used)"),
        ("odom", "nav_msgs/Odometry", "instead, with base_pose_source: odom"),
        ("joint_states", "sensor_msgs/JointState", "arm joint positions, by name"),
        ("goal_pose", "geometry_msgs/PoseStamped", "end-effector goal in frame_id"),
        ("goal_twist", "geometry_msgs/TwistStamped", "optional: the goal's velocity (world)"),
        ("obstacles", "visualization_msgs/MarkerArray", "SPHERE, CYLINDER, CUBE markers to keep "
                                                        "clear of (solver: qp)"),
    ),
    publishes=(
        ("wheel_velocities", "std_msgs/Float64MultiArray", "rad/s, [right, left]"),
        ("arm_joint_velocities", "std_msgs/Float64MultiArray", "rad/s, joint order"),
        ("end_effector_pose", "geometry_msgs/PoseStamped", "forward kinematics"),
        ("status", "diagnostic_msgs/DiagnosticArray", "mode: waiting|moving|converged|halted"),
        ("controller_state", "std_msgs/Float64MultiArray", "every tick, labelled entries"),
        ("planned_path", "nav_msgs/Path", "end-effector plan (latched)"),
        ("planned_base_path", "nav_msgs/Path", "base plan (latched)"),
        (SETTINGS_TOPIC, "std_msgs/String", "the settings as JSON, for replay --verify "
                                            "(latched, again on each change)"),
        ("clearance_markers", "visualization_msgs/MarkerArray", "the closest points between "
                                                                "robot and obstacles (lines "
                                                                "within obstacle_influence), "
                                                                "every status_period"),
        ("obstacle_markers", "visualization_msgs/MarkerArray", "the obstacles kept clear of "
                                                               "(on a change, latched)"),
        ("cmd_vel", "geometry_msgs/TwistStamped", "with publish_cmd_vel only"),
    ),
    parameters=PARAMETERS,
    config_groups=("controller", "robot"),
    examples=(
        "controller --ros-args -p controller.law:=linear",
        "controller --ros-args --params-file my_robot.yaml -r __ns:=/robot1",
        "ros2 param set /controller controller.kv 1.5   # at runtime, validated",
        "param set /controller controller.kv 1.5        # the same from the .venv (no ros2 CLI)",
    ),
)


class ControllerNode(Node):
    """Whole-body controller; all math in :mod:`whole_body_control.control`."""

    def __init__(self, **kwargs) -> None:
        super().__init__("controller", **node_options(kwargs))
        self.model = WholeBody(declare_robot_parameters(self))
        self.config: ControllerConfig = declare_controller_parameters(self)
        p = declare(self, PARAMETERS)
        self.frame_id: str = p["frame_id"]
        self._warned_frameless_goal = False
        self._last_goal_key: tuple | None = None
        self.lockstep: bool = p["lockstep"]
        self.acks = AckWindow(self, p["lockstep.ack_window"])
        self.gate = LockstepGate.from_entries(p["lockstep.wait_subscribers"])
        self.status = ModeStatus(p["status_period"])
        self.progress = ProgressWatch(p["stuck_time"])
        self.goals = GoalSequence([])
        self.inputs = InputFreshness({"base_pose": 0.0, "joint_states": 0.0})
        #: per input, when (node clock) and why its last message was refused
        self._refused: dict[str, tuple[float, str]] = {}
        self.p: dict = {}
        self.predictor: BasePosePredictor | None = None
        self._apply(p)
        self.law = make_controller(self.model, self.config)
        # Real time plans beside the loop, lockstep inside the tick (deterministic runs).
        self.generator = ReferenceGenerator(self.model, self.config,
                                            background=not self.lockstep,
                                            budget=p["planning_budget"])
        self.generator.unreachable_tolerance = p["unreachable_tolerance"]
        self._goal_twist: tuple[np.ndarray, np.ndarray, float] | None = None  # lin, ang, recv
        self.obstacles = ObstacleMap(load_obstacles(p["obstacles_file"]))
        if self.lockstep:  # the file's obstacles move from sim time 0, as in a scenario's run
            self.obstacles.origin = 0.0
        if len(self.obstacles) and self.config.solver != "qp":
            raise ConfigError(f"obstacles_file {p['obstacles_file']}: obstacles need "
                              f"controller.solver: qp (got {self.config.solver})")
        # the map's samples, its size and the tick when its markers were last sent
        self._obstacles_shown: tuple[int, int, float] = (-1, -1, -np.inf)
        self._warm_up()
        # In lockstep the ticks follow the robot, not a timer: only the latency is meaningful.
        self.loop = LoopStats(None if self.lockstep else self.config.period)
        self.add_on_set_parameters_callback(self._check_parameters)
        self.add_post_set_parameters_callback(self._take_parameters)

        self._q_base: np.ndarray | None = None
        self._q_arm: np.ndarray | None = None
        self._base_stamp: float | None = None
        self._joints_stamp: float | None = None
        self._reference: Reference | None = None  # the last tick's
        self._plan_outputs: Iterator[bool] | None = None  # the plan's messages still to send
        self.ticks = 0

        qos = stream_qos(lockstep=self.lockstep, reliable=p["reliable_inputs"])
        self.base_pose_source: str = p["base_pose_source"]
        goals = goal_qos(lockstep=self.lockstep)
        #: In real time the newest message of each stream, as received (bytes) and not yet
        #: read: the tick reads it (below).
        self._newest: dict[str, bytes] = {}
        # In the order a tick reads them: the goal's distance check needs the base pose.
        self._streams = (
            ("odom", Odometry, self._on_odom, qos) if self.base_pose_source == "odom"
            else ("base_pose", PoseStamped, self._on_base_pose, qos),
            ("joint_states", JointState, self._on_joint_states, qos),
            ("goal_pose", PoseStamped, self._on_goal, goals))
        for topic, msg_type, on_message, topic_qos in self._streams:
            if self.lockstep:  # every message, at once: each stamp is a tick
                self.create_subscription(msg_type, topic, on_message, topic_qos)
            else:
                # Real time: a callback keeps the serialized message, the tick reads the
                # newest -- inputs at motion-capture rates (kHz) cost a callback each that does
                # no more than that, and a sample superseded before a tick is never read.
                self.create_subscription(msg_type, topic, partial(self._keep, topic),
                                         topic_qos, raw=True)
        self.create_subscription(TwistStamped, "goal_twist", self._on_goal_twist, goals)
        # Every array (each may carry other obstacles): not only the newest, as for goals.
        self.create_subscription(MarkerArray, "obstacles", self._on_obstacles, RELIABLE_DEEP)
        out = writer_qos(lockstep=self.lockstep)
        self.pub_wheels = self.create_publisher(Float64MultiArray, "wheel_velocities", out)
        self.pub_arm = self.create_publisher(Float64MultiArray, "arm_joint_velocities", out)
        self.pub_ee = self.create_publisher(PoseStamped, "end_effector_pose", out)
        self.pub_status = self.create_publisher(DiagnosticArray, "status", out)
        self.pub_state = self.create_publisher(Float64MultiArray, "controller_state", out)
        self.pub_cmd_vel = (self.create_publisher(TwistStamped, "cmd_vel", out)
                            if p["publish_cmd_vel"] else None)
        latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                             durability=DurabilityPolicy.TRANSIENT_LOCAL)
        self.pub_path = self.create_publisher(Path, "planned_path", latched)
        self.pub_base_path = self.create_publisher(Path, "planned_base_path", latched)
        self.pub_settings = self.create_publisher(String, SETTINGS_TOPIC, latched)
        self.pub_obstacles = self.create_publisher(MarkerArray, "obstacle_markers", latched)
        self.pub_clearance = self.create_publisher(MarkerArray, "clearance_markers", out)
        self._clearance_shown = (-np.inf, False)  # when, and whether any pair was shown
        if len(self.obstacles.fixed):  # the file's, before the first tick
            self.pub_obstacles.publish(MarkerArray(markers=obstacle_markers(
                self.obstacles.fixed, self.get_clock().now().to_msg(), self.frame_id)))
        self._publish_settings()
        self._state_labels = state_labels(self.model.config.arm.joint_names)
        self.timer = None if self.lockstep else self.create_timer(self.config.period,
                                                                 self._on_timer)

    # ----------------------------------------------------------------------------- parameters
    def _warm_up(self) -> None:
        """Compile (or load) the kernels and the planner's libraries before the first tick; on
        a cold cache, which takes tens of seconds, say so rather than stay silent."""
        import threading

        started = time.perf_counter()
        notice = threading.Timer(WARM_UP_NOTICE, lambda: self.get_logger().info(
            "compiling the control kernels (the first start after an install or an update "
            "takes up to a minute; later starts load them from the cache in under a second)"))
        notice.daemon = True
        notice.start()
        try:
            warm_up(self.model, self.config)  # compiled kernels ready before the first tick
            if not self.model.config.base.fixed:
                warm_up_planner(self.model, self.config)  # and the planner's libraries
        finally:
            notice.cancel()
        took = time.perf_counter() - started
        if took > WARM_UP_NOTICE:
            self.get_logger().info(f"control kernels ready after {took:.1f} s (cached now)")

    def _check_parameters(self, params: list[Parameter]) -> SetParametersResult:
        """Validate a runtime change (the on-set callback: it can refuse, and changes nothing)."""
        result = check_sets(self, params)
        if result.successful:
            result = validate_controller_change(self.config, params)[1]
        return result

    def _take_parameters(self, params: list[Parameter]) -> None:
        """Apply an accepted change (the post-set callback: rclpy has stored the values)."""
        new, _ = validate_controller_change(self.config, params)
        assert new is not None  # validated by _check_parameters
        own = {p.name: p.value for p in params if not p.name.startswith(("controller.",
                                                                          "robot."))}
        if own:
            self._apply({k: (v.tolist() if hasattr(v, "tolist") else v) for k, v in own.items()})
        if new == self.config:
            return
        if new.law != self.config.law or new.period != self.config.period:
            law = make_controller(self.model, new)
            law.solver.continue_from(self.law.solver)  # the last command, not rest
            self.law = law
            if self.timer is not None and new.period != self.config.period:
                self.timer.timer_period_ns = round(new.period * 1e9)
                self.loop.reset(new.period)
        else:
            self.law.reconfigure(new)
        self.generator.reconfigure(new)
        self.config = new
        self._publish_settings()

    def _publish_settings(self) -> None:
        """The settings a run was computed with (latched: a recorder started later gets them
        too, and with them ``replay --verify`` recomputes the run)."""
        self.pub_settings.publish(String(data=json.dumps(settings_custom_data(
            self.config, self.model.config, lockstep=self.lockstep,
            base_pose_source=self.base_pose_source, obstacles=self.obstacles.fixed,
            obstacles_topic=self.obstacles.samples > 0), sort_keys=True)))

    def _apply(self, changes: dict) -> None:
        """Take the node's own parameters (at start and on every accepted runtime change)."""
        self.p.update(changes)
        p = self.p
        self.goals.hold_when_converged = p["hold_when_converged"]
        self.inputs.timeouts = {"base_pose": p["timeouts.base_pose"],
                                "joint_states": p["timeouts.joint_states"]}
        self.goals.stops = StopCriterion.per_goal(p["stop.threshold"], p["stop.hold_ticks"],
                                                  p["stop.measure"])
        self.max_goal_distance = p["max_goal_distance"]
        self.refuse_unreachable = p["unreachable"] == "refuse"
        self.stop_when_stuck = p["stuck_action"] == "stop"
        if hasattr(self, "generator"):
            self.generator.unreachable_tolerance = p["unreachable_tolerance"]
            self.generator.budget = p["planning_budget"]
        if hasattr(self, "progress"):  # a runtime change of stuck_time applies at once
            self.progress.period = p["stuck_time"]
        self.status.status_period = p["status_period"]
        self.goal_twist_timeout = p["goal_twist.timeout"]
        if any(k.startswith("goal_twist.") for k in changes):  # all of them at start
            self.estimator = GoalTwistEstimator(p["goal_twist.window"],
                                                p["goal_twist.min_speed"],
                                                p["goal_twist.min_rate"])
        self._estimate_twist = p["goal_twist.estimate"]
        # In lockstep the inputs carry the tick's own stamp: nothing to predict.
        predictor = self.predictor
        if p["latency_compensation"] and not self.lockstep:
            if predictor is None:
                predictor = BasePosePredictor(p["latency_compensation.horizon"])
            predictor.horizon = p["latency_compensation.horizon"]
        else:
            predictor = None
        self.predictor = predictor

    def describe(self) -> list[str]:
        """The effective configuration, logged at start."""
        c = self.config
        gains = (f"kv {c.kv:g}, kp_bar {c.kp_bar:g}" if c.law == "nonlinear"
                 else f"linear_gain {c.linear_gain:g}")
        return [f"law {c.law} ({gains}), reference {c.reference}, clamping {c.clamping}, "
                f"period {c.period:g} s, {'lockstep' if self.lockstep else 'real time'}, "
                f"frame {self.frame_id!r}; waiting for base_pose, joint_states and a goal"]

    # ----------------------------------------------------------------------------- inputs
    def _now(self) -> float:
        return self.get_clock().now().nanoseconds * 1e-9

    def _reject(self, topic: str, reason: str) -> None:
        self.status.reject(topic, reason, time.monotonic())
        self._refused[topic] = (self._now(), reason)
        self.get_logger().warn(f"rejected {topic}: {reason}", throttle_duration_sec=1.0)

    def _parse(self, topic: str, msg, last_stamp: float | None, parse):
        """``(value, stamp)`` of a stamped input, or None after counting the rejection."""
        stamp = stamp_to_seconds(msg.header.stamp)
        try:
            if last_stamp is not None and stamp < last_stamp:
                raise InputError(f"stamp {stamp:.6f} is older than the last ({last_stamp:.6f})")
            return parse(msg), stamp
        except InputError as exc:
            self._reject(topic, str(exc))
            return None

    def _keep(self, topic: str, data: bytes) -> None:
        self._newest[topic] = data

    def _read_inputs(self) -> None:
        """Real time, at each tick: read the newest message of each stream that came since
        the last (checked and refused as ever; the older ones were superseded unread)."""
        if not self._newest:
            return
        newest, self._newest = self._newest, {}
        for topic, msg_type, on_message, _qos in self._streams:
            data = newest.get(topic)
            if data is not None:
                on_message(deserialize_message(data, msg_type))

    def _on_base_pose(self, msg: PoseStamped) -> None:
        self._take_base_pose(msg, base_pose_from_msg)

    def _on_odom(self, msg: Odometry) -> None:
        """The base pose from wheel odometry (``base_pose_source: odom``), checked and buffered
        like ``base_pose`` (reported under that name: it is the same input)."""
        self._take_base_pose(msg, base_pose_from_odometry)

    def _take_base_pose(self, msg, parse) -> None:
        parsed = self._parse("base_pose", msg, self._base_stamp, parse)
        if parsed is not None:
            self._q_base, self._base_stamp = parsed
            self.inputs.mark("base_pose", self._now())
            if self.lockstep:
                self.gate.inputs.add_base(self._base_stamp, self._q_base)
                self._maybe_lockstep_tick()

    def _on_joint_states(self, msg: JointState) -> None:
        names = self.model.config.arm.joint_names
        parsed = self._parse("joint_states", msg, self._joints_stamp,
                             lambda m: joint_positions_from_msg(m, names))
        if parsed is not None:
            self._q_arm, self._joints_stamp = parsed
            self.inputs.mark("joint_states", self._now())
            if self.lockstep:
                self.gate.inputs.add_joints(self._joints_stamp, self._q_arm)
                self._maybe_lockstep_tick()

    def _on_goal_twist(self, msg: TwistStamped) -> None:
        try:
            if msg.header.frame_id not in ("", self.frame_id):
                raise InputError(f"goal_twist must be stated in frame {self.frame_id!r} (the "
                                 f"goal's), got {msg.header.frame_id!r}")
            linear, angular = velocity_from_twist_msg(msg)
        except InputError as exc:
            self._reject("goal_twist", str(exc))
            return
        self._goal_twist = (linear, angular, self._now())

    def _on_obstacles(self, msg: MarkerArray) -> None:
        """Obstacles from markers, by namespace and id: ADD (or MODIFY) sets one, DELETE drops
        one, DELETEALL all that came on the topic; a marker that is not an obstacle is refused
        with the reason, the others of the array still taken."""
        first = self.obstacles.samples == 0
        for m in msg.markers:
            key = (m.ns, m.id)
            try:
                if m.action == Marker.DELETEALL:
                    self.obstacles.clear()
                    continue
                if m.action == Marker.DELETE:
                    self.obstacles.delete(key)
                    continue
                if m.action != Marker.ADD:
                    raise InputError(f"action {m.action} is not ADD, DELETE or DELETEALL")
                if m.header.frame_id not in ("", self.frame_id):
                    raise InputError(f"is in frame {m.header.frame_id!r}; this controller works "
                                     f"in {self.frame_id!r} and has no transforms")
                if self.config.solver != "qp":
                    raise InputError("obstacles are kept clear of with controller.solver: qp "
                                     f"only (it is {self.config.solver})")
                row = obstacle_rows([obstacle_from_marker(m)])[0]
            except (InputError, ObstacleError) as exc:
                self._reject("obstacles", f"marker {m.ns}/{m.id}: {exc}")
                continue
            stamp = stamp_to_seconds(m.header.stamp) or self._now()
            lifetime = m.lifetime.sec + 1e-9 * m.lifetime.nanosec
            self.obstacles.update(key, row, stamp, lifetime)
        if first and self.obstacles.samples:
            self._publish_settings()  # a bag then says its obstacles came on the topic

    def _goal_body_twist(self, goal: np.ndarray, stamp: float) -> np.ndarray | None:
        """The goal's body twist: a fresh ``goal_twist``, else the estimate (None: fixed)."""
        estimated = self.estimator.update(goal, stamp) if self._estimate_twist else None
        if self._goal_twist is not None:
            linear, angular, received = self._goal_twist
            age = self._now() - received
            if age <= self.goal_twist_timeout:
                twist = dq.body_twist_from_velocity(goal, linear, angular)
                return twist if np.any(twist) else None
        return estimated

    def _on_goal(self, msg: PoseStamped) -> None:
        pos, ori = msg.pose.position, msg.pose.orientation
        key = (msg.header.frame_id, pos.x, pos.y, pos.z, ori.w, ori.x, ori.y, ori.z)
        if key == self._last_goal_key and self._goal_twist is None:
            # The same goal again (a tracked object at rest, a goal topic at motion-capture
            # rates): a comparison, and the twist estimate fed at its own pace.
            stamp = stamp_to_seconds(msg.header.stamp) or self._now()
            if self._estimate_twist and self.generator.goal is not None:
                self.estimator.update(self.generator.goal, stamp)
            return
        try:
            frame = msg.header.frame_id
            if frame not in ("", self.frame_id):
                raise InputError(f"goal_pose is in frame {frame!r}; this controller works in "
                                 f"{self.frame_id!r} (its frame_id parameter) and has no "
                                 "transforms: send the goal in that frame")
            if not frame and not self._warned_frameless_goal:
                self._warned_frameless_goal = True
                self.get_logger().warning(f"goal_pose without a frame_id: taken in "
                                          f"{self.frame_id!r} (said once)")
            goal = pose_from_msg(msg)
            if self._q_base is not None:
                d = float(np.linalg.norm(dq.translation(goal)[:2] - self._q_base[:2]))
                if d > self.max_goal_distance:
                    raise InputError(f"goal is {d:.1f} m from the base (max_goal_distance "
                                     f"{self.max_goal_distance} m)")
        except InputError as exc:
            self._reject("goal_pose", str(exc))
            return
        stamp = stamp_to_seconds(msg.header.stamp)
        if stamp == 0.0:
            stamp = self._now()  # unstamped: as received
        twist = self._goal_body_twist(goal, stamp)
        self.goals.offer(goal)
        if self.generator.set_goal(goal, stamp, twist):
            self.progress.restart()
        # A repeat of this message is a comparison -- unless the goal moves (its twist must
        # come with each sample).
        self._last_goal_key = key if twist is None else None

    # ----------------------------------------------------------------------------- ticking
    def _maybe_lockstep_tick(self) -> None:
        """Lockstep: compute one tick per stamp that has both a base pose and joint states.

        Inputs are kept per stamp, so a bag replayed faster than the controller runs, or two
        topics that arrive interleaved, lose no tick; a stamp already computed is ignored.
        """
        if not self.lockstep:
            return
        while True:
            stamp = self.gate.inputs.ready()
            if stamp is None:
                return
            if self.goals.goal is None:
                self._set_mode("waiting", "no goal yet")
                self._publish_status(stamp, None)
                return
            if self.goals.holding and not self.goals.refused:
                self._publish_status(stamp, None)
                return  # converged, held: the robot's clock stops
            if not self.gate.subscribed(self._subscribers):
                return  # the robot repeats this tick; nothing is lost
            self._q_base, self._q_arm = self.gate.inputs.take(stamp)
            self.acks.tick()  # a recorder behind by a window: wait for it
            if self.goals.refused:  # still, and the clock goes on until another goal
                self._publish_zero(stamp)
                continue
            self.loop.tick_started(time.perf_counter())
            self.tick(stamp)

    def _subscribers(self, topic: str) -> int:
        pubs = {"wheel_velocities": self.pub_wheels, "arm_joint_velocities": self.pub_arm,
                "end_effector_pose": self.pub_ee, "status": self.pub_status,
                "controller_state": self.pub_state}
        return pubs[topic].get_subscription_count()

    def _on_timer(self) -> None:
        self.loop.tick_started(time.perf_counter())
        self._read_inputs()
        now = self._now()
        missing = self.inputs.missing()
        if missing:  # nothing to halt from: the inputs have not started yet
            self._set_mode("waiting", "no " + " or ".join(missing) + " yet")
            self._publish_zero(now)
            return
        stale = self.inputs.stale(now)
        if stale:
            # Messages that come but are refused (NaN positions) leave the input stale too:
            # the reason names the refusal.
            when, why = self._refused.get(stale, (None, ""))
            received = self.inputs.received[stale]
            refused = (f" (its messages are refused: {why})" if when is not None
                       and received is not None and when > received else "")
            self._halt(f"stale {stale}{refused}")
            return
        if self.goals.goal is None:
            self._set_mode("waiting", "no goal yet")
            self._publish_zero(now)
            return
        if self.goals.holding:
            self._publish_zero(now)
            return
        if not self.gate.subscribed(self._subscribers):  # a recorder still joining
            self._set_mode("waiting", "for the subscribers of " + ", ".join(
                f"{topic} ({count})" for topic, count in self.gate.wait_subscribers.items()))
            self._publish_zero(now)
            return
        self.tick(now)

    def tick(self, t: float) -> StepResult | None:
        """One control step at time ``t`` (s) with the latest inputs; publishes the command."""
        assert self._q_base is not None
        assert self._q_arm is not None
        assert self.goals.goal is not None
        base = self._q_base
        if self.predictor is not None and self._base_stamp is not None:
            # The tracker's pose is from its capture time: carry it to now with what was sent.
            base = self.predictor.predict(base, self._base_stamp, t)
        q = np.concatenate((base, self._q_arm))
        obstacles = self.obstacles.rows_at(t)
        self.law.obstacles = self.generator.obstacles = obstacles
        try:
            plans = self.generator.plans
            self._reference = self.generator.reference(q, t)
            new_plan = self.generator.plans != plans
            # At rest with no plan yet to follow (or the goal given up): still, exactly.
            still = self.generator.refused is not None or (
                self.generator.holding_still and not np.any(self.law.solver.u_prev))
            res = None if still else self.law.step(q, self._reference, t)
            if res is not None and not np.isfinite(res.u_f).all():
                raise FloatingPointError(f"non-finite command {res.u_f}")
        except (FloatingPointError, np.linalg.LinAlgError, ValueError) as exc:
            self.get_logger().error(f"control step failed: {exc}", throttle_duration_sec=1.0)
            self._halt(f"control step failed: {exc}", t)  # zero sent, the law reset
            return None
        if self._refused_goal(t):
            return None
        if res is None:
            self._set_mode("moving", "planning the new goal (holding still)")
            self._publish_zero(t)
            return None
        converged = self.goals.update(res, self._reference.final)
        reason = ""
        if converged:
            self.progress.restart()
        else:
            reason = self.progress.update(t, res.error_norm, self._reference.final)
            if reason and self.stop_when_stuck:
                self.goals.refuse()
                self._set_mode("waiting", f"stopped ({reason}, error {res.error_norm:.3g}); "
                                          "send another goal")
                self._publish_zero(t)
                return None
        self._set_mode("converged" if converged else "moving", self._moving_reason(reason))
        self.ticks += 1
        stamp = _stamp(t)
        self.pub_wheels.publish(array_msg(res.wheel_speeds))
        self.pub_arm.publish(array_msg(res.arm_rates))
        self.loop.tick_done(time.perf_counter())
        self._send_plan_part(new_plan, stamp)
        self._show_obstacles(obstacles, t, stamp)
        self._show_clearance(q, obstacles, t, stamp)
        if self.predictor is not None:
            self.predictor.command(t, float(res.base_twist[0]), float(res.base_twist[1]))
        if self.pub_cmd_vel is not None:
            self._publish_cmd_vel(res.base_twist, stamp)
        self.pub_ee.publish(pose_msg(res.x, stamp, self.frame_id))
        goal = self.generator.goal
        goal_error = res.error_norm if self._reference.final or goal is None else \
            dq.error_norm(dq.pose_error(res.x, goal))
        self.pub_state.publish(array_msg(
            state_vector(t, res, converged, q, self.goals.count, goal_error, self._reference),
            self._state_labels))
        self._publish_status(t, res)
        return res

    def _moving_reason(self, reason: str) -> str:
        """The status reason while moving: a plan being made, a goal gone to though it cannot
        be reached, else ``reason`` (stuck, or nothing)."""
        g = self.generator
        if g.planning:
            return "planning the new goal (" + (
                "holding still)" if g.holding_still else "following the last plan)")
        if g.unreachable is not None:
            return (f"goal unreachable within the joint limits: the nearest pose is "
                    f"{g.unreachable:.3g} from it (||vec8(1 - x~)||); going there")
        return reason

    def _send_plan_part(self, new_plan: bool, stamp) -> None:
        """After the commands, a part of the plan's messages a tick (a path message takes
        milliseconds to build)."""
        if new_plan:
            self._plan_outputs = self._publish_plan(stamp)
            if self.lockstep:  # no deadline: all at the plan's tick, as the bag has always had
                for _sent in self._plan_outputs:
                    pass
                self._plan_outputs = None
        if self._plan_outputs is not None and not next(self._plan_outputs, False):
            self._plan_outputs = None  # all sent

    def _show_obstacles(self, rows: np.ndarray, t: float, stamp) -> None:
        """``obstacle_markers``: the obstacles as the tick at ``t`` had them -- at once when
        one comes or goes; when markers came, or while one moves, every ``status_period``
        (0.1 s at least: a tracker's markers at hundreds of Hz are not echoed at that rate)."""
        samples, count, last = self._obstacles_shown
        moving = bool(len(rows)) and bool(np.any(rows[:, VELOCITY]))
        due = t - last >= max(self.status.status_period, 0.1)
        if len(rows) == count and not ((self.obstacles.samples != samples or moving) and due):
            return
        self._obstacles_shown = (self.obstacles.samples, len(rows), t)
        markers = [Marker(action=Marker.DELETEALL),
                   *obstacle_markers(rows, stamp, self.frame_id)]
        self.pub_obstacles.publish(MarkerArray(markers=markers))

    def _show_clearance(self, q: np.ndarray, rows: np.ndarray, t: float, stamp) -> None:
        """``clearance_markers``: the closest points between robot and obstacles within
        ``obstacle_influence``, every ``status_period`` (0.1 s at least) while there are
        obstacles; one empty message once they are gone."""
        last, shown = self._clearance_shown
        if (not len(rows) and not shown) or t - last < max(self.status.status_period, 0.1):
            return
        c = self.config
        pairs = closest_points(q, self.model.kinematics, self.model.collision, rows,
                               c.obstacle_influence) if len(rows) else []
        self._clearance_shown = (t, bool(len(rows)))
        self.pub_clearance.publish(MarkerArray(markers=clearance_markers(
            pairs, c.safety_distance, stamp, self.frame_id)))

    def _refused_goal(self, t: float) -> bool:
        """Whether the goal is refused at this tick (zero sent, held until another goal): its
        plan took longer than ``planning_budget``, or it is unreachable and ``unreachable`` is
        ``refuse`` (then before the robot moves)."""
        g = self.generator
        if g.refused is not None:
            why = g.refused
        elif g.unreachable is not None and self.refuse_unreachable:
            why = (f"unreachable within the joint limits (the nearest pose is "
                   f"{g.unreachable:.3g} from it, ||vec8(1 - x~)||)")
        else:
            return False
        self.goals.refuse()
        self._set_mode("waiting", f"goal refused: {why}; send another goal")
        self._publish_zero(t)
        return True

    # ----------------------------------------------------------------------------- outputs
    @property
    def mode(self) -> str:
        """``waiting``, ``moving``, ``converged`` or ``halted``."""
        return self.status.mode

    @property
    def reason(self) -> str:
        """Why the node is in its mode (empty while moving or converged)."""
        return self.status.reason

    def _set_mode(self, mode: str, reason: str) -> None:
        if self.status.set(mode, reason) and (mode == "halted" or reason.startswith(
                ("stuck", "stopped (stuck", "goal unreachable", "goal refused"))):
            self.get_logger().warn(f"{mode}: {reason}")

    def _halt(self, reason: str, t: float | None = None) -> None:
        if self.mode != "halted":
            self.generator.reset()  # a plan starts again from where it stands
        # _publish_zero resets the law: the robot stops, the generator starts again from rest
        self._set_mode("halted", reason)
        self._publish_zero(self._now() if t is None else t)

    def publish_zero(self) -> None:
        """Publish zero wheel and joint velocities (on shutdown and when halted)."""
        self.pub_wheels.publish(array_msg(np.zeros(2)))
        self.pub_arm.publish(array_msg(np.zeros(self.model.n_arm)))
        if self.pub_cmd_vel is not None:
            self._publish_cmd_vel(np.zeros(2), self.get_clock().now().to_msg())

    def destroy_node(self) -> None:
        """Also ends the planner's worker process."""
        self.generator.close()
        super().destroy_node()

    def stop_robot(self) -> None:
        """Shutdown: zero velocities (``run_node`` then waits until subscribers have them)."""
        self.generator.close()  # a plan being made is dropped
        if not rclpy.ok():
            return
        self.publish_zero()

    def _publish_zero(self, t: float) -> None:
        self.publish_zero()
        self.law.reset()  # zero was sent: the law's state and the acceleration limit agree
        self.generator.stopped()  # and a next plan starts from rest
        if self.predictor is not None:
            self.predictor.command(t, 0.0, 0.0)
        self._publish_status(t, None)

    def _publish_plan(self, stamp) -> Iterator[bool]:
        """The new plan's paths and log line, one part each time the generator is advanced
        (the tick calls it once per tick, after its commands)."""
        plan = self.generator.plan
        if plan is None:
            return
        step = plan.display_step  # what the planner's worker computed
        self.get_logger().info(
            f"planned {plan.duration:.1f} s: " + (", ".join(
                f"{p.kind} {p.amount:+.2f} {'rad' if p.kind == 'turn' else 'm'}"
                for p in plan.pieces) or "the arm alone, the base stays"))
        self.pub_path.publish(path_msg(plan.end_effector_path(step), stamp, self.frame_id))
        yield True
        self.pub_base_path.publish(path_msg(plan.base_path(step), stamp, self.frame_id))
        yield True

    def _publish_cmd_vel(self, vw: np.ndarray, stamp) -> None:
        msg = TwistStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = self.model.config.base_link or "base_link"
        msg.twist.linear.x, msg.twist.angular.z = float(vw[0]), float(vw[1])
        if self.pub_cmd_vel is not None:
            self.pub_cmd_vel.publish(msg)

    def _publish_status(self, t: float, res: StepResult | None) -> None:
        # Diagnostics at a few Hz, as ROS's diagnostics do; controller_state has every tick.
        if not self.status.due(t):
            return
        level = (DiagnosticStatus.OK, DiagnosticStatus.WARN, DiagnosticStatus.ERROR)[
            self.status.level(time.monotonic())]
        status = DiagnosticStatus(level=level, name="whole_body_controller",
                                  hardware_id=self.get_fully_qualified_name(),
                                  message=self.status.message)
        values = self.status.values(self.config.law, self.ticks,
                                    self.model.config.arm.joint_names, res)
        values.update({f"loop.{k}": f"{v:.4g}" for k, v in self.loop.summary().items()})
        status.values = [KeyValue(key=k, value=v) for k, v in values.items()]
        msg = DiagnosticArray(status=[status])
        msg.header.stamp = _stamp(t)
        self.pub_status.publish(msg)


_stamp = seconds_to_stamp


def main(args: list[str] | None = None) -> int:
    """Console script; ``controller --ros-args --params-file FILE`` and remapping work."""
    # The events executor by default (low cost per callback: it bounds the lockstep rate);
    # ``executor: single`` in real time runs a due timer before the messages waiting.
    return run_node(ControllerNode, args, on_exit=ControllerNode.stop_robot, spec=SPEC,
                    executor_kind=lambda node: "events" if node.lockstep else node.p["executor"])


if __name__ == "__main__":
    sys.exit(main())
