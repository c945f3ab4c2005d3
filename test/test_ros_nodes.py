"""Node tests: in-process with a private context, and the installed executables."""

from __future__ import annotations

import math
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticArray, DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from ros_harness import node_with_helper, private_node, wait_for
from sensor_msgs.msg import JointState
from std_msgs.msg import Float64MultiArray

from whole_body_control.model import WholeBody
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.nodes.controller import ControllerNode

pytestmark = pytest.mark.ros
REPO = Path(__file__).resolve().parents[1]
JOINTS = [f"arm_joint_{i}" for i in range(1, 6)]
Q0 = [0.0, 0.1, -1.5, -1.3, 1.3]


@pytest.fixture
def graph(ros_domain):
    """A private context with the controller and a helper node to talk to it."""
    with node_with_helper(ControllerNode) as (controller, helper, executor):
        received: dict[str, list] = {"wheel_velocities": [], "status": []}
        helper.create_subscription(Float64MultiArray, "wheel_velocities",
                                   lambda m: received["wheel_velocities"].append(list(m.data)),
                                   10)
        helper.create_subscription(DiagnosticArray, "status",
                                   lambda m: received["status"].append(m.status[0]), 10)
        pubs = {"base_pose": helper.create_publisher(PoseStamped, "base_pose", 10),
                "joint_states": helper.create_publisher(JointState, "joint_states", 10),
                "goal_pose": helper.create_publisher(PoseStamped, "goal_pose", 10)}
        yield controller, helper, executor, pubs, received


def pose(x=0.0, y=0.0, z=0.0, w=1.0, qx=0.0, qy=0.0, qz=0.0, stamp=None):
    msg = PoseStamped()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.pose.position.x, msg.pose.position.y, msg.pose.position.z = x, y, z
    o = msg.pose.orientation
    o.w, o.x, o.y, o.z = w, qx, qy, qz
    return msg


def joints(names=JOINTS, positions=Q0, stamp=None):
    msg = JointState()
    if stamp is not None:
        msg.header.stamp = stamp
    msg.name, msg.position = list(names), list(positions)
    return msg


def spin_until(executor, predicate, timeout, what):
    wait_for(predicate, timeout, what, poll=lambda: executor.spin_once(timeout_sec=0.01))


def last_values(received):
    return {kv.key: kv.value for kv in received["status"][-1].values}


def test_invalid_inputs_are_rejected_with_a_reason(graph):
    controller, _helper, executor, pubs, received = graph
    wait_for(lambda: pubs["base_pose"].get_subscription_count() > 0, 10, "discovery",
             poll=lambda: executor.spin_once(timeout_sec=0.01))
    pubs["base_pose"].publish(pose(x=math.nan))
    pubs["base_pose"].publish(pose(w=0.0))
    pubs["joint_states"].publish(joints(names=JOINTS[:4], positions=Q0[:4]))
    pubs["joint_states"].publish(joints(positions=Q0[:3]))
    pubs["goal_pose"].publish(pose(x=1.0, w=0.0))
    spin_until(executor, lambda: sum(controller.status.rejected.values()) >= 5, 10, "rejections")
    assert controller.status.rejected["base_pose"] == 2
    assert controller.status.rejected["joint_states"] == 2
    spin_until(executor, lambda: received["status"] and "base_pose=2, goal_pose=1, "
               "joint_states=2" in last_values(received)["rejected"], 10, "counts in status")
    assert "joint_states" in last_values(received)["last_rejection"] or \
        "goal_pose" in last_values(received)["last_rejection"]
    # Nothing usable arrived: the controller is still waiting (WARN, not a halt: nothing has
    # gone stale) and sends zero velocities, never NaN.
    spin_until(executor, lambda: any(
        s.message == "waiting: no base_pose or joint_states yet" for s in received["status"]),
        10, "waiting for inputs")
    assert {s.level for s in received["status"]} == {DiagnosticStatus.WARN}
    assert received["wheel_velocities"]
    assert all(v == [0.0, 0.0]
                                                for v in received["wheel_velocities"])


def test_moves_towards_the_goal_then_halts_when_input_goes_stale(graph):
    controller, helper, executor, pubs, received = graph
    wait_for(lambda: pubs["goal_pose"].get_subscription_count() > 0, 10, "discovery",
             poll=lambda: executor.spin_once(timeout_sec=0.01))
    model = WholeBody.from_yaml()
    goal = dq.pose_from_dual_quaternion(model.fkm(np.array([0.8, 0.3, 0.2, *Q0])))
    p, r = goal

    def feed():
        executor.spin_once(timeout_sec=0.01)
        now = helper.get_clock().now().to_msg()
        pubs["base_pose"].publish(pose(stamp=now))
        pubs["joint_states"].publish(joints(stamp=now))
        pubs["goal_pose"].publish(pose(*p, *r, stamp=now))

    # (60 s: on a loaded machine the plan comes late -- the worker yields to every busy
    # process -- and nothing here is about how soon)
    wait_for(lambda: controller.mode == "moving", 60, "moving", poll=feed)
    wait_for(lambda: any(abs(v[0]) > 1e-3 for v in received["wheel_velocities"]), 60,
             "a non-zero command", poll=feed)
    assert all(np.all(np.isfinite(v)) for v in received["wheel_velocities"])
    # Inputs stop: within the 0.5 s timeout (plus margin) the controller halts and sends zeros.
    received["wheel_velocities"].clear()
    spin_until(executor, lambda: controller.mode == "halted", 5, "halted")
    assert controller.reason == "stale base_pose"
    # Drop what was still queued before the halt: commands arrive in order, so from the first
    # zero on, every command is sent halted.
    spin_until(executor, lambda: [0.0, 0.0] in received["wheel_velocities"], 5, "a zero")
    received["wheel_velocities"].clear()
    spin_until(executor, lambda: len(received["wheel_velocities"]) > 3, 5, "commands")
    assert all(v == [0.0, 0.0] for v in received["wheel_velocities"]), received["wheel_velocities"]
    # Fresh input: it resumes by itself, ramping up from zero within the wheels' acceleration
    # limit (the halt sent zero at once; the release is rate-limited).
    received["wheel_velocities"].clear()
    wait_for(lambda: controller.mode == "moving", 10, "moving again", poll=feed)
    wait_for(lambda: sum(abs(v[0]) > 0 for v in received["wheel_velocities"]) > 20, 10,
             "commands after the release", poll=feed)
    wheels = np.array(received["wheel_velocities"])
    step = model.config.base.wheel_acceleration_max * controller.config.period
    assert np.abs(np.diff(np.vstack(([0.0, 0.0], wheels)), axis=0)).max() <= step + 1e-9


def test_runtime_gain_changes_are_validated(graph):
    controller = graph[0]
    before = controller.config.kv
    result = controller.set_parameters([Parameter("controller.kv", value=-1.0)])[0]
    assert not result.successful
    assert "controller.kv" in result.reason
    assert controller.config.kv == before
    result = controller.set_parameters([Parameter("controller.law", value="pid")])[0]
    assert not result.successful
    assert "nonlinear, linear" in result.reason
    result = controller.set_parameters([Parameter("controller.kv", value=2.5)])[0]
    assert result.successful
    assert controller.config.kv == 2.5
    assert controller.law.config.kv == 2.5
    result = controller.set_parameters([Parameter("controller.period", value=0.02)])[0]
    assert result.successful
    assert controller.timer.timer_period_ns == 20_000_000
    result = controller.set_parameters([Parameter("robot.base.wheel_radius", value=1.0)])[0]
    assert not result.successful  # geometry is read-only


def test_sigterm_stops_the_robot_with_zero_velocities(processes, tmp_path):
    goals = tmp_path / "goals.yaml"
    goals.write_text("goals:\n  - {configuration: [1.0, 0.4, 0.3, 0.0, 0.1, -1.5, -1.3, 1.3]}\n")
    processes.node("kinematic_robot")
    processes.node("goal_publisher", "-p", f"goals_file:={goals}")
    controller = processes.node("controller")
    with private_node("listener") as (node, executor):
        wheels: list[list[float]] = []
        node.create_subscription(Float64MultiArray, "wheel_velocities",
                                 lambda m: wheels.append(list(m.data)), 100)
        spin_until(executor, lambda: any(abs(w[0]) > 1e-3 for w in wheels), 30, "motion")
        count = len(wheels)
        controller.send_signal(signal.SIGTERM)
        assert controller.wait(timeout=10) == 0
        spin_until(executor, lambda: len(wheels) > count and wheels[-1] == [0.0, 0.0], 5,
                   "the zero command sent on shutdown")


def test_a_signal_while_the_controller_compiles_its_kernels_ends_it_at_once(processes,
                                                                             tmp_path,
                                                                             monkeypatch):
    """The first start after an install compiles the step's kernels (about half a minute on 2
    cores); Ctrl-C then must not wait for that (an empty numba cache stands for the install)."""
    monkeypatch.setenv("NUMBA_CACHE_DIR", str(tmp_path / "numba_cache"))
    controller = processes.node("controller")
    time.sleep(6.0)  # imported, rclpy up, compiling in the constructor
    assert controller.poll() is None, processes.log("controller")
    t0 = time.monotonic()
    controller.send_signal(signal.SIGINT)
    assert controller.wait(timeout=10) == 0, processes.log("controller")
    assert time.monotonic() - t0 < 3.0
    assert "Traceback" not in processes.log("controller")


EXECUTABLES = ["controller", "kinematic_robot", "goal_publisher", "recorder", "replay",
               "experiment", "simulate"]


def test_colcon_build_installs_executables_that_start(processes, tmp_path,
                                                      monkeypatch):
    colcon = shutil.which("colcon", path=str(Path(sys.executable).parent))
    assert colcon, "colcon-common-extensions is a dev requirement"
    build = subprocess.run([colcon, "build", "--base-paths", str(REPO), "--build-base",
                            str(tmp_path / "build"), "--install-base", str(tmp_path / "install")],
                           cwd=tmp_path, capture_output=True, text=True, timeout=300)
    assert build.returncode == 0, build.stdout + build.stderr
    # interfaces/ (tf2_msgs for the PyPI venvs) is not built: a ROS install has the real one
    # (colcon does not look for packages inside a package).
    assert sorted(p.name for p in (tmp_path / "install").iterdir() if p.is_dir()) == [
        "whole_body_control"]
    lib = tmp_path / "install" / "whole_body_control" / "lib" / "whole_body_control"
    for exe in EXECUTABLES:
        assert (lib / exe).is_file(), exe
        assert os.access(lib / exe, os.X_OK), exe
    site = next((tmp_path / "install" / "whole_body_control" / "lib").glob(
        "python3*/site-packages"))
    monkeypatch.setenv("PYTHONPATH", f"{site}{os.pathsep}{os.environ.get('PYTHONPATH', '')}")
    for exe in ("experiment", "simulate", "replay"):
        out = subprocess.run([str(lib / exe), "--help"], capture_output=True, text=True,
                             timeout=60)
        assert out.returncode == 0, out.stderr
        assert "usage" in out.stdout, out.stderr
    started = {exe: processes.start(exe, [str(lib / exe), "--ros-args", "-p",
                                          f"output:={tmp_path / 'bag'}"] if exe == "recorder"
                                    else [str(lib / exe)])
               for exe in ("controller", "kinematic_robot", "goal_publisher", "recorder")}
    wait_for(lambda: "recording" in processes.log("recorder"), 30, "the recorder to start")
    for exe, proc in started.items():
        assert proc.poll() is None, f"{exe} exited: {processes.log(exe)}"
    # Installed copies are the ones running (not the source tree).
    out = subprocess.run([sys.executable, "-c", "import whole_body_control, sys; "
                          "print(whole_body_control.__file__)"], capture_output=True, text=True,
                         cwd=tmp_path)
    assert str(site) in out.stdout


def test_kinematic_robot_ignores_malformed_commands_and_stops_when_they_go_stale(ros_domain):
    from whole_body_control.nodes.kinematic_robot import KinematicRobotNode

    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        robot = KinematicRobotNode(context=context)
        helper = rclpy.create_node("helper", context=context)
        ex = SingleThreadedExecutor(context=context)
        ex.add_node(robot)
        ex.add_node(helper)
        wheels = helper.create_publisher(Float64MultiArray, "wheel_velocities", 10)
        spin_until(ex, lambda: wheels.get_subscription_count() > 0, 10, "discovery")
        wheels.publish(Float64MultiArray(data=[math.nan, 1.0]))
        wheels.publish(Float64MultiArray(data=[1.0, 1.0, 1.0]))
        spin_until(ex, lambda: robot.malformed == 2, 10, "two malformed commands")
        assert np.all(robot.plant.q[:2] == 0.0)
        x_before = float(robot.plant.q[0])
        wheels.publish(Float64MultiArray(data=[5.0, 5.0]))  # straight ahead
        spin_until(ex, lambda: robot.plant.q[0] > x_before + 0.01, 10, "motion")
        # No more commands: after command_timeout (0.5 s) the robot stands still.
        t0 = robot._wall.now()
        spin_until(ex, lambda: (robot._wall.now() - t0).nanoseconds > 0.8e9, 5, "timeout")
        x_stale = float(robot.plant.q[0])
        t1 = robot._wall.now()
        spin_until(ex, lambda: (robot._wall.now() - t1).nanoseconds > 0.3e9, 5, "a while")
        assert float(robot.plant.q[0]) == x_stale
        ex.shutdown()
        robot.destroy_node()
        helper.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)


def _feed(executor, helper, pubs, base=(0.0, 0.0, 0.0), goal=None, goal_stamp=None):
    """One round of inputs at the helper's clock: base pose, joint states and the goal."""
    executor.spin_once(timeout_sec=0.01)
    now = helper.get_clock().now().to_msg()
    x, y, phi = base
    pubs["base_pose"].publish(pose(x, y, 0.0, math.cos(phi / 2), 0.0, 0.0, math.sin(phi / 2),
                                   stamp=now))
    pubs["joint_states"].publish(joints(stamp=now))
    if goal is not None:
        p, r = dq.pose_from_dual_quaternion(goal)
        pubs["goal_pose"].publish(pose(*p, *r, stamp=goal_stamp or now))


def test_a_goal_behind_is_planned_and_the_plan_published(graph):
    """Issue 11: the default (planned) controller publishes the plan for a viewer, latched."""
    from nav_msgs.msg import Path as PathMsg
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy

    controller, helper, executor, pubs, _received = graph
    model = WholeBody.from_yaml()
    q_goal = np.array([-0.6, 0.1, 2.8, 0.2, 0.3, -1.6, -1.2, 1.1])
    goal = model.fkm(q_goal)
    wait_for(lambda: pubs["goal_pose"].get_subscription_count() > 0, 10, "discovery",
             poll=lambda: executor.spin_once(timeout_sec=0.01))
    wait_for(lambda: controller.generator.plans >= 1, 20, "a plan",
             poll=lambda: _feed(executor, helper, pubs, goal=goal))
    # A viewer that joins later still gets both paths (transient local).
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    got = {}
    helper.create_subscription(PathMsg, "planned_path", lambda m: got.setdefault("ee", m),
                               latched)
    helper.create_subscription(PathMsg, "planned_base_path",
                               lambda m: got.setdefault("base", m), latched)
    spin_until(executor, lambda: len(got) == 2, 10, "the planned paths")
    ee = got["ee"].poses[-1].pose
    goal_p, _ = dq.pose_from_dual_quaternion(goal)
    assert np.allclose([ee.position.x, ee.position.y, ee.position.z], goal_p, atol=1e-9)
    start = got["base"].poses[0].pose.position
    assert abs(start.x) < 1e-9
    assert abs(start.y) < 1e-9
    assert got["base"].header.frame_id == "world"
    # The goal pose arriving again (the publisher republishes it) plans nothing new.
    plans = controller.generator.plans
    for _ in range(20):
        _feed(executor, helper, pubs, goal=goal)
    assert controller.generator.plans == plans
    # While the plan leads there, the controller is moving, not converged.
    assert controller.mode == "moving"
    assert not controller._reference.final


def test_goal_twist_makes_the_goal_move_and_a_foreign_frame_is_refused(graph):
    from geometry_msgs.msg import TwistStamped

    from whole_body_control.nodes.conversions import twist_msg

    controller, helper, executor, pubs, _received = graph
    pub_twist = helper.create_publisher(TwistStamped, "goal_twist", 10)
    model = WholeBody.from_yaml()
    goal = model.fkm(np.array([0.3, 0.0, 0.0, *Q0]))
    wait_for(lambda: pub_twist.get_subscription_count() > 0, 10, "discovery",
             poll=lambda: executor.spin_once(timeout_sec=0.01))
    pub_twist.publish(twist_msg(np.array([0.1, 0.0, 0.0]), np.zeros(3),
                                helper.get_clock().now().to_msg(), "base_link"))
    spin_until(executor, lambda: controller.status.rejected["goal_twist"] == 1, 10,
               "the rejection")
    assert "frame 'world'" in controller.status.last_rejection

    def feed():
        pub_twist.publish(twist_msg(np.array([0.1, 0.0, 0.0]), np.array([0.0, 0.0, 0.2]),
                                    helper.get_clock().now().to_msg(), "world"))
        _feed(executor, helper, pubs, goal=goal)

    wait_for(lambda: controller.generator.moving and controller.ticks > 5, 10,
             "a moving goal", poll=feed)
    ref = controller._reference
    # (A goal_pose that came before its first goal_twist was a fixed goal, perhaps planned
    # for; now the reference is the moving goal itself, not a plan's: final, and carrying the
    # posture it is followed from, whose rates turn the base with the goal and hold the arm
    # still, planning/following.py.)
    assert ref.moving
    assert ref.final
    assert ref.u_ref is not None
    assert ref.u_ref[1] == pytest.approx(0.2, abs=1e-9)
    assert np.all(ref.u_ref[2:] == 0.0)
    # The twist is the one sent, at the goal sample it came with ...
    linear, angular = dq.velocity_from_body_twist(controller.generator.goal, ref.twist)
    assert np.allclose(linear, [0.1, 0.0, 0.0], atol=1e-9)
    assert np.allclose(angular, [0.0, 0.0, 0.2], atol=1e-9)
    # ... and the reference is that sample carried along it to the tick.
    assert dq.error_norm(dq.pose_error(ref.x_ref, controller.generator.goal)) > 0.0


def test_inputs_that_turn_invalid_halt_with_the_reason_named(graph):
    """Issue 24 item 7: NaN in joint_states halted with "stale joint_states" as if they had
    stopped; the halt now says why they count as stale."""
    controller, helper, executor, pubs, _received = graph
    goal = WholeBody.from_yaml().fkm(np.array([0.3, 0.0, 0.0, *Q0]))
    wait_for(lambda: controller.mode == "moving", 20, "moving",
             poll=lambda: _feed(executor, helper, pubs, goal=goal))

    def nan_joints():
        executor.spin_once(timeout_sec=0.01)
        now = helper.get_clock().now().to_msg()
        pubs["base_pose"].publish(pose(stamp=now))
        pubs["joint_states"].publish(joints(positions=[math.nan, *Q0[1:]], stamp=now))

    wait_for(lambda: controller.mode == "halted", 20, "the halt", poll=nan_joints)
    assert controller.reason.startswith("stale joint_states (its messages are refused: ")
    assert "finite" in controller.reason or "nan" in controller.reason.lower()


def test_a_goal_in_another_frame_is_refused_with_the_frame_it_needs(graph):
    """Issue 24 item 3: a goal with ``frame_id: map`` was used as if in ``world``."""
    controller, _helper, executor, pubs, _received = graph
    wait_for(lambda: pubs["goal_pose"].get_subscription_count() > 0, 10, "discovery",
             poll=lambda: executor.spin_once(timeout_sec=0.01))
    msg = pose(x=0.8, z=0.3)
    msg.header.frame_id = "map"
    pubs["goal_pose"].publish(msg)
    spin_until(executor, lambda: controller.status.rejected["goal_pose"] == 1, 10,
               "the rejection")
    assert "goal_pose is in frame 'map'" in controller.status.last_rejection
    assert "'world'" in controller.status.last_rejection
    assert controller.generator.goal is None  # nothing taken from it


def test_an_unreachable_goal_is_refused_and_the_robot_stays_still(graph):
    """Issue 24 item 1: goal_pose (1.0, 0.5, 10.0) was driven to for ever, status ``moving``,
    nothing logged.  By default it is refused before the robot moves (zero commands, the
    status says why) until another goal comes; with ``unreachable: nearest`` the robot goes to
    the nearest pose within the joint limits instead, and the status says how near that is."""
    from rclpy.parameter import Parameter

    controller, helper, executor, pubs, received = graph
    up = dq.dual_quaternion_from_translation_rotation(np.array([1.0, 0.5, 10.0]),
                                                      np.array([1.0, 0.0, 0.0, 0.0]))
    wait_for(lambda: controller.reason.startswith("goal refused: unreachable"), 20,
             "the refusal", poll=lambda: _feed(executor, helper, pubs, goal=up))
    assert controller.mode == "waiting"
    assert "the nearest pose is" in controller.reason
    sent = len(received["wheel_velocities"])
    for _ in range(30):  # the same goal again: still refused, still still
        _feed(executor, helper, pubs, goal=up)
    assert controller.mode == "waiting"
    assert received["wheel_velocities"][sent - 1:]
    assert all(v == [0.0, 0.0] for v in received["wheel_velocities"][sent - 1:])
    assert controller.set_parameters([Parameter("unreachable", value="nearest")])[0].successful
    higher = dq.dual_quaternion_from_translation_rotation(np.array([1.0, 0.5, 9.0]),
                                                          np.array([1.0, 0.0, 0.0, 0.0]))
    wait_for(lambda: controller.reason.startswith("goal unreachable"), 20, "the nearest pose",
             poll=lambda: _feed(executor, helper, pubs, goal=higher))
    assert controller.mode == "moving"
    assert "going there" in controller.reason
    assert controller.generator.unreachable > 0.5


def test_the_loop_keeps_publishing_while_a_plan_is_made_and_a_slow_plan_is_given_up(graph):
    """Issue 25: in real time a goal is planned beside the loop.  The first plan here is slow
    (the planner's worker process is still starting): the controller goes on publishing
    commands at its period, zero (it holds still: nothing to follow yet), status "planning the
    new goal", then follows the plan.  A plan over ``planning_budget`` is given up: the goal is
    refused with the reason and the robot holds still."""
    from rclpy.parameter import Parameter

    controller, helper, executor, pubs, received = graph
    model = WholeBody.from_yaml()
    goal = model.fkm(np.array([0.6, 0.2, 0.3, *Q0]))
    wait_for(lambda: controller.generator.planning, 20, "planning",
             poll=lambda: _feed(executor, helper, pubs, goal=goal))
    assert controller.reason.startswith("planning the new goal")
    received["wheel_velocities"].clear()
    while_planning = 0
    deadline = time.monotonic() + 60.0
    while controller.generator.planning and time.monotonic() < deadline:
        _feed(executor, helper, pubs)
        while_planning = len(received["wheel_velocities"])
    assert not controller.generator.planning
    assert while_planning >= 3, while_planning  # the loop went on while the plan was made
    assert all(v == [0.0, 0.0] for v in received["wheel_velocities"][:while_planning])
    wait_for(lambda: any(abs(v[0]) > 1e-4 for v in received["wheel_velocities"]), 20,
             "the plan followed", poll=lambda: _feed(executor, helper, pubs))
    assert controller.set_parameters([Parameter("planning_budget", value=1e-4)])[0].successful
    other = model.fkm(np.array([-0.5, 0.4, 1.0, *Q0]))
    wait_for(lambda: controller.reason.startswith("goal refused: planning took longer"), 20,
             "the refusal", poll=lambda: _feed(executor, helper, pubs, goal=other))
    assert controller.mode == "waiting"
    assert "planning budget (0.0001 s)" in controller.reason
    spin_until(executor, lambda: [0.0, 0.0] in received["wheel_velocities"][-3:], 5, "a zero")


def test_a_robot_that_makes_no_progress_is_reported_stuck_and_can_be_stopped(graph):
    """Issue 24 item 1: a robot stalled short of its goal (error 0.042) stayed ``moving``.
    Here the inputs never change, so once the plan has ended the error cannot fall: after
    ``stuck_time`` the status says stuck; with ``stuck_action: stop`` the robot holds still."""
    from rclpy.parameter import Parameter

    controller, helper, executor, pubs, received = graph
    assert all(r.successful for r in controller.set_parameters(
        [Parameter("stuck_time", value=0.5), Parameter("stuck_action", value="stop")]))
    goal = WholeBody.from_yaml().fkm(np.array([0.2, 0.0, 0.0, *Q0]))
    wait_for(lambda: controller.reason.startswith("stopped (stuck: the error has not fallen"),
             30, "the stop", poll=lambda: _feed(executor, helper, pubs, goal=goal))
    assert "in 0.5 s" in controller.reason  # the runtime stuck_time (it kept 10 s once)
    assert controller.mode == "waiting"
    assert "error " in controller.reason
    for _ in range(10):  # what was in flight before the stop arrives
        _feed(executor, helper, pubs, goal=goal)
    sent = len(received["wheel_velocities"])
    # Commands keep coming, all zero.  (Until a few have: twenty rounds of inputs once brought
    # none, the executor busy with the inputs' callbacks before the timer's, a CI run.)
    wait_for(lambda: len(received["wheel_velocities"]) >= sent + 5, 10,
             "commands after the stop", poll=lambda: _feed(executor, helper, pubs, goal=goal))
    assert all(v == [0.0, 0.0] for v in received["wheel_velocities"][sent:])


def test_goal_twist_is_estimated_from_goal_stamps(graph):
    """A tracked goal moving at 0.1 m/s, sampled at 30 Hz (sent at that rate: the controller
    reads the newest sample at each tick): the controller estimates its twist."""
    from builtin_interfaces.msg import Time as TimeMsg

    controller, helper, executor, pubs, _received = graph
    model = WholeBody.from_yaml()
    x0 = model.fkm(np.array([0.3, 0.0, 0.0, *Q0]))
    wait_for(lambda: pubs["goal_pose"].get_subscription_count() > 0, 10, "discovery",
             poll=lambda: executor.spin_once(timeout_sec=0.01))
    moving = []
    for k in range(60):
        t = 100.0 + k / 30.0
        x = dq.mult(dq.dual_quaternion_from_translation_rotation(
            np.array([0.1 * (t - 100.0), 0.0, 0.0]), np.array([1.0, 0, 0, 0])), x0)
        _feed(executor, helper, pubs, goal=x,
              goal_stamp=TimeMsg(sec=int(t), nanosec=round((t % 1) * 1e9) % 10**9))
        end = time.monotonic() + 1.0 / 30.0
        while time.monotonic() < end:
            executor.spin_once(timeout_sec=0.005)
        moving.append(controller.generator.moving)
    assert sum(moving[-20:]) >= 15, moving  # the estimate holds (a loaded machine may skip)
    twist = controller.estimator.twist
    linear, _ = dq.velocity_from_body_twist(controller.generator.goal, twist)
    assert linear == pytest.approx([0.1, 0.0, 0.0], abs=0.01)


def test_the_ros2_control_params_file_drives_diff_drive_and_joint_group_controllers(
        ros_domain, monkeypatch):
    """config/ros2_control.yaml with the remaps docs/ros2_control.md lists: the base command
    goes out as TwistStamped on the diff_drive_controller's cmd_vel (stamped now, in the base's
    frame), the arm's as one Float64MultiArray in the JointGroupVelocityController's joint
    order; joint_states in any order, with joints the controller does not drive, is read by
    name; and when joint_states stops, both commands go to zero (the timeout a
    JointGroupVelocityController lacks)."""
    from geometry_msgs.msg import TwistStamped

    monkeypatch.chdir(REPO)  # the file's robot.description is relative to where it starts
    args = ["--ros-args", "--params-file", str(REPO / "config" / "ros2_control.yaml"),
            "-r", "cmd_vel:=/diff_drive_controller/cmd_vel",
            "-r", "arm_joint_velocities:=/arm_velocity_controller/commands",
            "-r", "base_pose:=/tracker/pose"]
    with node_with_helper(ControllerNode, args) as (controller, helper, executor):
        model = controller.model
        arm = list(model.config.arm.joint_names)
        assert len(arm) == 8
        got: dict[str, list] = {"cmd_vel": [], "arm": []}
        helper.create_subscription(TwistStamped, "/diff_drive_controller/cmd_vel",
                                   got["cmd_vel"].append, 50)
        helper.create_subscription(Float64MultiArray, "/arm_velocity_controller/commands",
                                   lambda m: got["arm"].append(list(m.data)), 50)
        tracker = helper.create_publisher(PoseStamped, "/tracker/pose", 10)
        states = helper.create_publisher(JointState, "/joint_states", 10)
        goals = helper.create_publisher(PoseStamped, "goal_pose", 10)
        q = model.rest_configuration()
        # joint_states as a ros2_control joint_state_broadcaster sends it: every joint, in its
        # own order.
        extra = {"wheel_left_joint": 1.0, "head_1_joint": 0.0, "wheel_right_joint": -2.0,
                 "gripper_left_finger_joint": 0.02}
        by_name = {**dict(zip(arm, q[3:].tolist(), strict=True)), **extra}
        order = sorted(by_name, reverse=True)
        p, r = dq.pose_from_dual_quaternion(model.fkm(q + np.r_[0.6, 0.2, 0.1, np.zeros(8)]))
        feeding = {"joint_states": True}

        def feed():
            executor.spin_once(timeout_sec=0.01)
            now = helper.get_clock().now().to_msg()
            tracker.publish(pose(*q[:2], 0.0, math.cos(q[2] / 2), 0, 0, math.sin(q[2] / 2),
                                 stamp=now))
            if feeding["joint_states"]:
                states.publish(joints(order, [by_name[n] for n in order], stamp=now))
            goals.publish(pose(*p, *r, stamp=now))

        wait_for(lambda: any(abs(m.twist.angular.z) + abs(m.twist.linear.x) > 1e-4
                             for m in got["cmd_vel"]), 20, "a base command", poll=feed)
        np.testing.assert_array_equal(controller._q_arm, q[3:])  # read by name
        last = got["cmd_vel"][-1]
        assert last.header.frame_id == "base_link"
        sent = rclpy.time.Time.from_msg(last.header.stamp)
        assert abs((helper.get_clock().now() - sent).nanoseconds) < 1e9
        assert got["arm"]
        assert all(len(v) == 8 for v in got["arm"])
        # joint_states stops: the controller halts and both commands go to zero.
        feeding["joint_states"] = False
        wait_for(lambda: controller.mode == "halted", 5, "halted", poll=feed)
        assert controller.reason == "stale joint_states"
        got["cmd_vel"].clear()
        got["arm"].clear()
        wait_for(lambda: len(got["cmd_vel"]) > 3 and len(got["arm"]) > 3, 5,
                 "commands while halted", poll=feed)
        assert all(m.twist.linear.x == 0.0 and m.twist.angular.z == 0.0
                   for m in got["cmd_vel"][1:])
        assert all(v == [0.0] * 8 for v in got["arm"][1:])


def test_obstacles_come_as_markers_move_and_go(ros_domain):
    """Issue 23: the controller (solver qp) takes SPHERE, CYLINDER and CUBE markers on
    ``obstacles`` by namespace and id, estimates a moving one's velocity from its stamps, drops
    one on DELETE, refuses a marker that is no obstacle with the reason (the others of the array
    still taken), and shows what it keeps clear of on ``obstacle_markers``."""
    from builtin_interfaces.msg import Time
    from visualization_msgs.msg import Marker, MarkerArray

    def marker(kind, mid, x, stamp, scale=(0.2, 0.2, 0.2), action=Marker.ADD):
        m = Marker(type=kind, id=mid, ns="lab", action=action)
        m.header.frame_id = "world"
        m.header.stamp = Time(sec=int(stamp), nanosec=round((stamp % 1) * 1e9))
        m.pose.position.x, m.pose.position.y, m.pose.position.z = x, 1.0, 0.3
        m.pose.orientation.w = 1.0
        m.scale.x, m.scale.y, m.scale.z = scale
        return m

    args = ["--ros-args", "-p", "controller.solver:=qp"]
    with node_with_helper(ControllerNode, args) as (controller, helper, executor):
        shown: list = []
        latched = rclpy.qos.QoSProfile(depth=1, durability=rclpy.qos.DurabilityPolicy
                                       .TRANSIENT_LOCAL)
        helper.create_subscription(MarkerArray, "obstacle_markers", shown.append, latched)
        pub = helper.create_publisher(MarkerArray, "obstacles", 10)
        pubs = {"base_pose": helper.create_publisher(PoseStamped, "base_pose", 10),
                "joint_states": helper.create_publisher(JointState, "joint_states", 10),
                "goal_pose": helper.create_publisher(PoseStamped, "goal_pose", 10)}
        spin_until(executor, lambda: pub.get_subscription_count() > 0, 10, "discovery")
        # A sphere at x = 2.0 and 2.1 m a second apart (0.1 m/s), a box, and a marker that
        # is no obstacle (an arrow).
        pub.publish(MarkerArray(markers=[marker(Marker.SPHERE, 1, 2.0, 100.0),
                                         marker(Marker.CUBE, 2, -1.0, 100.0, (0.4, 0.5, 0.6)),
                                         marker(Marker.ARROW, 3, 0.0, 100.0)]))
        pub.publish(MarkerArray(markers=[marker(Marker.SPHERE, 1, 2.1, 101.0)]))
        spin_until(executor, lambda: controller.obstacles.samples == 3, 10, "the markers")
        assert controller.status.rejected["obstacles"] == 1
        assert "marker lab/3: marker type 0 is not an obstacle" in controller.status.last_rejection
        rows = controller.obstacles.rows_at(103.0)
        assert rows.shape[0] == 2
        sphere = rows[rows[:, 0] == 0][0]
        np.testing.assert_allclose(sphere[1:5], [2.3, 1.0, 0.3, 0.1], atol=1e-9)  # moved on
        np.testing.assert_allclose(sphere[8:11], [0.1, 0.0, 0.0], atol=1e-9)
        box = rows[rows[:, 0] == 2][0]
        np.testing.assert_allclose(box[4:7], [0.2, 0.25, 0.3])
        # An ellipsoid is no sphere: refused, named.
        pub.publish(MarkerArray(markers=[marker(Marker.SPHERE, 4, 0.0, 102.0, (0.2, 0.3, 0.2))]))
        spin_until(executor, lambda: controller.status.rejected["obstacles"] == 2, 10,
                   "the rejection")
        assert "needs equal scales" in controller.status.last_rejection
        # The tick keeps clear of them and shows them; DELETE drops the box.
        goal = WholeBody.from_yaml().fkm(np.array([0.2, 0.0, 0.0, *Q0]))
        wait_for(lambda: controller.ticks > 3 and shown, 60, "ticks",  # (a loaded machine)
                 poll=lambda: _feed(executor, helper, pubs, goal=goal))
        assert len(controller.law.obstacles) == 2
        first, *kept = shown[-1].markers
        assert first.action == Marker.DELETEALL  # what was shown before goes
        assert sorted(m.type for m in kept) == [Marker.CUBE, Marker.SPHERE]
        pub.publish(MarkerArray(markers=[marker(Marker.CUBE, 2, 0.0, 103.0,
                                                action=Marker.DELETE)]))
        wait_for(lambda: len(controller.law.obstacles) == 1, 10, "the box dropped",
                 poll=lambda: _feed(executor, helper, pubs, goal=goal))
        assert controller.law.obstacles[0, 0] == 0  # the sphere stays
