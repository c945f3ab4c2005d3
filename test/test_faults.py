"""Fault injection through the harness: a killed controller, a lossy and late tracker."""

from __future__ import annotations

import math
import signal
from pathlib import Path

import numpy as np
import pytest
import rclpy
import rclpy.duration
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_harness import private_node, wait_for
from std_msgs.msg import Float64MultiArray

pytestmark = pytest.mark.ros
GOAL = "goals:\n  - {configuration: [0.4, 0.1, 0.2, 0.0, 0.1, -1.5, -1.3, 1.3]}\n"
FAR_GOAL = "goals:\n  - {configuration: [1.6, 0.3, 0.2, 0.0, 0.1, -1.5, -1.3, 1.3]}\n"


class Listener:
    """Base poses (with wall receive times) and wheel commands, in the test process."""

    def __init__(self) -> None:
        self.context = rclpy.Context()
        rclpy.init(context=self.context)
        self.node = rclpy.create_node("fault_listener", context=self.context)
        self.ex = SingleThreadedExecutor(context=self.context)
        self.ex.add_node(self.node)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        self.poses: list[tuple[float, float, float]] = []
        self.wheels: list[list[float]] = []
        self.node.create_subscription(PoseStamped, "base_pose", self._pose, qos)
        self.node.create_subscription(Float64MultiArray, "wheel_velocities",
                                      lambda m: self.wheels.append(list(m.data)), qos)

    def _pose(self, m: PoseStamped) -> None:
        # The robot's own stamp (system time in real-time mode), not when we got round to it.
        t = m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec
        self.poses.append((t, m.pose.position.x, m.pose.position.y))

    def spin(self) -> None:
        for _ in range(200):
            self.ex.spin_once(timeout_sec=0.0 if _ else 0.01)

    def close(self) -> None:
        self.ex.shutdown()
        self.node.destroy_node()
        rclpy.try_shutdown(context=self.context)

    def moved_since(self, t: float) -> float:
        pts = [(x, y) for s, x, y in self.poses if s >= t]
        return 0.0 if len(pts) < 2 else math.dist(pts[0], pts[-1])


@pytest.fixture
def listener(ros_domain):
    lis = Listener()
    yield lis
    lis.close()


def test_killed_controller_stops_the_robot_and_a_restart_resumes(processes, listener,
                                                                  tmp_path):
    import time

    goals = tmp_path / "goals.yaml"
    # Far enough (1.6 m) that the planned drive (0.35 m/s) is still under way when the listener,
    # which may match a few seconds late, has seen it start and the controller is killed.
    goals.write_text(FAR_GOAL)
    processes.node("kinematic_robot")
    processes.node("goal_publisher", "-p", f"goals_file:={goals}")
    controller = processes.node("controller", name="controller1", ok_codes=(-9,))
    wait_for(lambda: listener.moved_since(0) > 0.02, 30, "motion", poll=listener.spin)
    # The planner's worker process (issue 25) is the controller's child ...
    children = Path(f"/proc/{controller.pid}/task/{controller.pid}/children")
    workers = [int(p) for p in children.read_text().split()]
    assert len(workers) == 1
    assert "whole_body_control.planning.worker_main" in Path(
        f"/proc/{workers[0]}/cmdline").read_text()
    killed = time.time()
    controller.send_signal(signal.SIGKILL)  # no chance to send a zero command
    controller.wait(timeout=10)
    # ... and leaves with it, though it could not be told: its socket closed.
    wait_for(lambda: not Path(f"/proc/{workers[0]}").exists()
             or "Z" in Path(f"/proc/{workers[0]}/stat").read_text().split()[2], 10,
             "the worker's exit", poll=listener.spin)
    # The robot's command timeout is 0.5 s: from 1 s after the kill it stands still.
    wait_for(lambda: listener.poses and listener.poses[-1][0] > killed + 2.0, 10, "2 s",
             poll=listener.spin)
    assert listener.moved_since(killed + 1.0) < 1e-9
    processes.node("controller", name="controller2")
    restarted = time.time()
    wait_for(lambda: listener.moved_since(restarted) > 0.02, 30, "motion again",
             poll=listener.spin)
    assert all(np.all(np.isfinite(w)) for w in listener.wheels)


def test_lossy_late_tracker_never_gives_a_bad_command(processes, listener, tmp_path):
    """30 % of base poses dropped, 50 ms late, 5 mm / 0.01 rad noise: the loop still closes."""
    goals = tmp_path / "goals.yaml"
    goals.write_text(GOAL)
    processes.node("kinematic_robot", "-p", "dropout:=0.3", "-p", "delay:=0.05",
                   "-p", "noise.position_std:=0.005", "-p", "noise.heading_std:=0.01")
    processes.node("goal_publisher", "-p", f"goals_file:={goals}")
    processes.node("controller", "-p", "stop.threshold:=[0.04]")
    # The listener's reader can match the controller's writer a second or two after the first
    # commands (discovery is not symmetric; they are volatile), so wait for enough of them too;
    # the plan gets the robot there in about 3 s, so the way is measured from the known start,
    # not from the first pose the listener happened to see.
    wait_for(lambda: listener.poses and math.dist((0.0, 0.0), listener.poses[-1][1:]) > 0.2
             and len(listener.wheels) > 100, 60, "most of the way and 100 commands",
             poll=listener.spin)
    assert len(listener.wheels) > 100
    assert all(np.all(np.isfinite(w)) and max(abs(v) for v in w) <= 13.9 + 1e-9
               for w in listener.wheels)


def test_recorder_sigkill_then_repair_recovers_the_written_chunks(processes, tmp_path):
    import time

    from whole_body_control.records.bag_io import BagError, read_messages, read_metadata
    from whole_body_control.tools import repair_bag

    bag = tmp_path / "bag"
    recorder = processes.node("recorder", "-p", f"output:={bag}", "-p",
                              "topics:=[wheel_velocities]", ok_codes=(-9,))
    context = rclpy.Context()
    rclpy.init(context=context)
    try:
        node = rclpy.create_node("talker", context=context)
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        pub = node.create_publisher(Float64MultiArray, "wheel_velocities", qos)
        wait_for(lambda: pub.get_subscription_count() > 0, 30, "the recorder")
        payload = [0.0] * 2000  # 16 kB a message: a 1 MiB chunk every ~65 messages
        for i in range(400):
            payload[0] = float(i)
            pub.publish(Float64MultiArray(data=payload))
            time.sleep(0.002)
        pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
        time.sleep(0.5)
        recorder.send_signal(signal.SIGKILL)
        recorder.wait(timeout=10)
        node.destroy_node()
    finally:
        rclpy.try_shutdown(context=context)
    assert not (bag / "metadata.yaml").exists()
    with pytest.raises(BagError):
        list(read_messages(bag))
    assert repair_bag.main([str(bag), "--output", str(tmp_path / "fixed")]) == 0
    fixed = tmp_path / "fixed"
    meta = read_metadata(fixed)
    n = meta["topics"]["/wheel_velocities"]["count"]
    # Every complete chunk survives: at most the last, unflushed MiB (about 65 messages) is lost.
    assert 400 - 70 <= n <= 400
    values = [m.data[0] for _t, _s, m in ((t, s, m) for s, t, m in read_messages(fixed))]
    assert values == [float(i) for i in range(n)]


@pytest.mark.parametrize("stall", [False, True])
def test_recorder_reports_dropped_messages(processes, tmp_path, stall):
    """The recorder counts what it lost: nothing at a scenario's rate, and when it stalls (SIGSTOP
    for 1.5 s, like a disk that blocks) while the publisher keeps only its last 100 messages,
    about what is missing from the bag."""
    import json
    import os
    import signal
    import time

    from whole_body_control.records.bag_io import read_messages, read_metadata

    bag = tmp_path / "bag"
    recorder = processes.node("recorder", "-p", f"output:={bag}", "-p",
                              "topics:=[wheel_velocities]")  # sequence_check is the default
    rate, seconds = 1000.0, 3.0
    with private_node("flood") as (node, _ex):
        qos = QoSProfile(depth=100, reliability=ReliabilityPolicy.RELIABLE)
        pub = node.create_publisher(Float64MultiArray, "wheel_velocities", qos)
        wait_for(lambda: pub.get_subscription_count() > 0, 30, "the recorder")
        time.sleep(1.5)  # the recorder's 1 Hz check of single publishers has run
        msg = Float64MultiArray(data=[0.0, 0.0])
        sent, start = int(rate * seconds), time.perf_counter()
        stopped = False
        for i in range(sent):
            while time.perf_counter() < start + i / rate:
                pass
            if stall and i == int(rate * 0.5):
                os.kill(recorder.pid, signal.SIGSTOP)
                stopped = True
            if stopped and i == int(rate * 2.0):
                os.kill(recorder.pid, signal.SIGCONT)
                stopped = False
            pub.publish(msg)
        pub.wait_for_all_acked(rclpy.duration.Duration(seconds=10))
        time.sleep(0.5)
    assert processes.stop(recorder) == 0
    recorded = sum(1 for _ in read_messages(bag))
    reported = json.loads(read_metadata(bag)["custom_data"]["dropped_messages"])["total"]
    missing = sent - recorded
    if not stall:
        assert (missing, reported) == (0, 0)
    else:
        # 1500 sent while stopped; the publisher keeps 100 to repair and the transport buffers
        # some more (900-1400 went missing here).  What is missing was seen in the sequence
        # numbers (all of it but a lost tail, which no later number reveals), never more.
        print(f"stalled recorder: {missing} missing, {reported} reported")
        assert missing > 100, (missing, reported)
        assert 0.9 * missing <= reported <= missing, (missing, reported)
        assert "dropped" in processes.log("recorder")


def _lockstep_commands(processes, flip: bool, ticks: int = 400):
    """Wheel and arm commands of a lockstep run whose goal the test publishes, with its
    quaternion's sign flipped on every other message when ``flip``."""
    import time

    from whole_body_control.model import WholeBody
    from whole_body_control.nodes.conversions import pose_msg, seconds_to_stamp

    tag = "flip" if flip else "same"
    robot = processes.node("kinematic_robot", "-p", "lockstep:=true", "-p",
                           "lockstep.subscribers:=1", "-p", f"lockstep.max_ticks:={ticks}",
                           name=f"robot_{tag}")
    controller = processes.node("controller", "-p", "lockstep:=true", "-p", "use_sim_time:=true",
                                name=f"controller_{tag}")
    model = WholeBody.from_yaml()
    goal = model.fkm(np.array([0.6, 0.2, 0.4, 0.0, 0.1, -1.5, -1.3, 1.3]))
    streams: dict[str, list[tuple[float, ...]]] = {"wheel_velocities": [],
                                                   "arm_joint_velocities": []}
    with private_node(f"goal_{tag}") as (node, ex):
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        for topic, values in streams.items():
            node.create_subscription(Float64MultiArray, topic,
                                     lambda m, v=values: v.append(tuple(m.data)), qos)
        pub = node.create_publisher(PoseStamped, "goal_pose", qos)
        sent = 0

        def publish_and_spin() -> None:
            nonlocal sent
            sign = -1.0 if flip and sent % 2 else 1.0
            pub.publish(pose_msg(sign * goal, seconds_to_stamp(0.0), "world"))
            sent += 1
            ex.spin_once(timeout_sec=0.001)

        wait_for(lambda: len(streams["wheel_velocities"]) >= ticks, 120, f"{ticks} ticks",
                 poll=publish_and_spin)
        time.sleep(0.2)
        ex.spin_once(timeout_sec=0.1)
    for proc in (controller, robot):
        processes.stop(proc)
    return streams, sent


def test_goal_with_its_sign_flipped_on_every_message_gives_the_same_motion(processes):
    same, _ = _lockstep_commands(processes, flip=False)
    flipped, sent = _lockstep_commands(processes, flip=True)
    assert sent > 50  # plenty of both signs arrived while the run went on
    for topic in same:
        n = min(len(same[topic]), len(flipped[topic]))
        assert n >= 390
        # x and -x are the same pose: the commands agree bit for bit, tick by tick.
        assert same[topic][:n] == flipped[topic][:n], topic
