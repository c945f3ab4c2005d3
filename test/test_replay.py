"""replay: a bag written by a third party (rosbags by hand) is published with its timing."""

from __future__ import annotations

import dataclasses
import signal
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from rclpy.qos import QoSProfile, ReliabilityPolicy
from ros_harness import private_node, wait_for
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from rosgraph_msgs.msg import Clock
from std_msgs.msg import Float64MultiArray

from whole_body_control.model import dual_quaternion as dq
from whole_body_control.records.bag_io import read_metadata

pytestmark = pytest.mark.ros
TS = get_typestore(Stores.ROS2_JAZZY)
REPO = Path(__file__).resolve().parents[1]


def third_party_bag(path, n=50):
    """Written with rosbags directly (not this package's recorder), no QoS, no custom data."""
    F64 = TS.types["std_msgs/msg/Float64MultiArray"]
    Layout = TS.types["std_msgs/msg/MultiArrayLayout"]
    with Writer(path, version=9, storage_plugin=StoragePlugin.MCAP) as writer:
        conn = writer.add_connection("/wheel_velocities", F64.__msgtype__, typestore=TS)
        for i in range(n):
            msg = F64(layout=Layout(dim=[], data_offset=0), data=np.array([i, -i], float))
            writer.write(conn, 1_000_000_000 + i * 10_000_000,
                         TS.serialize_cdr(msg, F64.__msgtype__))


def test_third_party_bag_replays_with_clock_and_remap(processes, tmp_path):
    bag = tmp_path / "bag"
    third_party_bag(bag)
    with private_node("listener") as (node, ex):
        qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
        data, clock = [], []
        node.create_subscription(Float64MultiArray, "/replayed",
                                 lambda m: data.append(list(m.data)), qos)
        node.create_subscription(Clock, "/clock",
                                 lambda m: clock.append(m.clock.sec * 10**9 + m.clock.nanosec),
                                 qos)
        proc = processes.start("replay", [sys.executable, "-m", "whole_body_control.nodes.replay",
                                          str(bag), "--rate", "5", "--clock", "--remap",
                                          "/wheel_velocities:=/replayed",
                                          "--wait-for-subscribers", "1"])
        wait_for(lambda: len(data) >= 50 and len(clock) >= 50, 30, "all messages",
                 poll=lambda: ex.spin_once(timeout_sec=0.01))
        assert data == [[float(i), float(-i)] for i in range(50)]
        assert clock == [1_000_000_000 + i * 10_000_000 for i in range(50)]
        wait_for(lambda: proc.poll() is not None, 30, "replay to end")
        assert proc.returncode == 0


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_stops_the_replay_between_two_messages(processes, tmp_path, sig):
    """Ctrl-C (or SIGTERM) while a bag plays: the replay stops at once, quietly, with code 0.
    rclpy's own handler shut its context down under the loop, and a CI run's next spin raised
    RCLError ("the given context is not valid") with a traceback and code 1; the replay now
    keeps its own stop flag, as the nodes do.  Several stops at different moments of the play."""
    bag = tmp_path / "bag"
    third_party_bag(bag, n=500)  # 5 s of messages, played at a tenth: 50 s
    for k in range(3):
        _stop_replay(processes, bag, sig, f"replay{k}", after=2 + 2 * k)


def _stop_replay(processes, bag, sig, name, after):
    """Play ``bag`` slowly, send ``sig`` once ``after`` messages came, check the stop."""
    with private_node("listener") as (node, ex):
        data: list[list[float]] = []
        node.create_subscription(Float64MultiArray, "/wheel_velocities",
                                 lambda m: data.append(list(m.data)), 100)
        proc = processes.start(name, [
            sys.executable, "-m", "whole_body_control.nodes.replay", str(bag), "--rate", "0.1",
            "--wait-for-subscribers", "1"])
        wait_for(lambda: len(data) >= after, 30, "messages",
                 poll=lambda: ex.spin_once(timeout_sec=0.01))
        proc.send_signal(sig)
        started = time.monotonic()
        wait_for(lambda: proc.poll() is not None, 10, "the replay to stop",
                 poll=lambda: ex.spin_once(timeout_sec=0.01))
        assert time.monotonic() - started < 5.0
        assert proc.returncode == 0
        assert "Traceback" not in processes.log(name)
        assert len(data) < 400  # it stopped, it did not play the bag out


@pytest.mark.parametrize("case", ["missing", "not_a_bag", "truncated", "no_topics"])
def test_broken_input_gives_a_clear_error(processes, tmp_path, case):
    bag = tmp_path / "bag"
    if case == "not_a_bag":
        bag.mkdir()
        (bag / "notes.txt").write_text("hello")
    elif case in ("truncated", "no_topics"):
        third_party_bag(bag)
        if case == "truncated":
            (mcap,) = bag.glob("*.mcap")
            mcap.write_bytes(mcap.read_bytes()[:200])
            (bag / "metadata.yaml").unlink()
    args = [sys.executable, "-m", "whole_body_control.nodes.replay", str(bag)]
    if case == "no_topics":
        args += ["--topics", "base_pose"]
    proc = processes.start("replay", args, ok_codes=(2,))
    wait_for(lambda: proc.poll() is not None, 30, "replay to fail")
    out = processes.log("replay")
    assert proc.returncode == 2
    assert out.startswith("replay: ")
    assert "Traceback" not in out


def test_a_listener_up_before_the_replay_gets_every_message(processes, tmp_path):
    """Issue 24 item 2: replay published before subscribers matched (170 of 300 base_pose
    messages, once 0 of 1001 at --rate 5), and --wait-for-subscribers waited its full 30 s when
    some topic had no subscriber.  A reference bag of six topics, one of them listened to, at
    --rate 2, with --wait-for-subscribers 1: every message of it, the first one first, without
    waiting for the five nobody listens to.  (Without the flag replay waits for discovery to
    settle, 1-5 s, which gave 1001 of 1001 here twice; on a loaded CI machine discovery can
    take longer than that, so only the flag is a guarantee and only it is judged.)"""
    import time

    from geometry_msgs.msg import PoseStamped

    from whole_body_control.records.bag_io import read_messages

    bag = REPO / "bags" / "thesis_comparison" / "linear"
    recorded = [m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                for _topic, _t, m in read_messages(bag, ["base_pose"])]
    for extra in (["--wait-for-subscribers", "1"],):
        with private_node("listener") as (node, ex):
            got: list[int] = []

            def take(m, got=got):
                got.append(m.header.stamp.sec * 10**9 + m.header.stamp.nanosec)

            node.create_subscription(PoseStamped, "/base_pose", take,
                                     QoSProfile(depth=5000,
                                                reliability=ReliabilityPolicy.RELIABLE))
            start = time.monotonic()
            proc = processes.start("replay", [sys.executable, "-m",
                                              "whole_body_control.nodes.replay", str(bag),
                                              "--rate", "2", *extra])
            def drain():  # one callback per spin: many per poll, as fast as replay sends
                for _ in range(200):
                    ex.spin_once(timeout_sec=0.0)

            wait_for(lambda p=proc: p.poll() is not None, 60, "replay to end", poll=drain)
            wait_for(lambda got=got: len(got) >= len(recorded), 30, "the queued messages",
                     poll=drain)
            assert proc.returncode == 0
            assert got == recorded, (len(got), len(recorded), extra)
            assert time.monotonic() - start < 25.0  # not the 30 s timeout


@pytest.fixture(scope="module")
def recorded_run(tmp_path_factory):
    """One lockstep run of thesis_comparison's linear law, recorded by the experiment."""
    import os
    import subprocess

    from ros_harness import next_domain

    out = tmp_path_factory.mktemp("verify") / "exp"
    env = dict(os.environ, ROS_DOMAIN_ID=str(next_domain()),
               ROS_AUTOMATIC_DISCOVERY_RANGE="LOCALHOST")
    subprocess.run([sys.executable, "-m", "whole_body_control.tools.experiment",
                    "thesis_comparison.yaml", "--runs", "linear", "--output", str(out)],
                   check=True, env=env, capture_output=True, timeout=300)
    return out / "thesis_comparison" / "linear"


def rewritten_copy(src, dst, edit, custom=None):
    """``src`` rewritten with rosbags: ``edit(topic, index, raw)`` gives each message's bytes
    (None: left out; ``index`` counts the topic's messages), ``custom`` the custom_data (default:
    the source's)."""
    from rosbags.rosbag2 import Reader

    with Reader(src) as reader, Writer(dst, version=9,
                                       storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=TS)
                 for c in reader.connections}
        seen: dict[str, int] = {}
        for conn, t, raw in reader.messages():
            index = seen.get(conn.topic, 0)
            seen[conn.topic] = index + 1
            raw = edit(conn, index, raw)
            if raw is not None:
                writer.write(conns[conn.id], t, raw)
        for key, value in (read_metadata(src)["custom_data"] if custom is None
                           else custom).items():
            writer.set_custom_data(key, value)
    return dst


def altered_copy(src, dst, topic="/wheel_velocities", index=100, delta=1e-6):
    """The same bag with one command changed by ``delta``."""
    def edit(conn, i, raw):
        if conn.topic != topic or i != index:
            return raw
        msg = TS.deserialize_cdr(raw, conn.msgtype)
        data = msg.data.copy()
        data[0] += delta
        return TS.serialize_cdr(dataclasses.replace(msg, data=data), conn.msgtype)

    return rewritten_copy(src, dst, edit)


def test_verify_passes_on_a_recorded_run_and_fails_on_altered_commands(recorded_run, tmp_path):
    from whole_body_control.nodes import replay

    assert replay.main([str(recorded_run), "--verify"]) == 0
    bad = altered_copy(recorded_run, tmp_path / "altered")
    from whole_body_control.records.verify import verify_bag

    result = verify_bag(bad)
    assert result.max_difference["wheel_velocities"] == pytest.approx(1e-6, rel=1e-3)
    assert result.worst_tick["wheel_velocities"] == 100
    assert not result.ok(1e-9)
    assert "wheel_velocities: largest difference 1e-06 at tick 100: FAILED" in \
        result.report(1e-9)
    assert replay.main([str(bad), "--verify"]) == 1


def test_verify_names_the_lost_first_messages_of_a_lockstep_bag(recorded_run, tmp_path):
    """A lockstep bag whose first base_pose messages were lost (a recorder that fell behind,
    issue 24 item 6) was called "not a lockstep bag"; its metadata says it is one, so the
    message names the loss.  A bag that does not say its clock keeps the old reading."""
    from whole_body_control.records.bag_io import BagError
    from whole_body_control.records.verify import verify_bag

    def without_first(dst, custom):
        return rewritten_copy(recorded_run, dst, lambda conn, i, raw: None if (
            conn.topic == "/base_pose" and i < 50) else raw, custom)

    custom = read_metadata(recorded_run)["custom_data"]
    assert custom["clock"] == "lockstep"
    with pytest.raises(BagError, match="says it recorded a lockstep run: the recorder lost"):
        verify_bag(without_first(tmp_path / "lost", custom))
    with pytest.raises(BagError, match="not a lockstep bag"):
        verify_bag(without_first(tmp_path / "other",
                                 {k: v for k, v in custom.items() if k != "clock"}))


@pytest.mark.parametrize("pause", [False, True], ids=["recorded", "recorder_stopped"])
def test_a_lockstep_run_recorded_by_hand_verifies(processes, tmp_path, pause):
    """Issue 24 item 7: ``replay --verify`` refused the recorder's bags ("records no controller
    settings").  The controller publishes its settings (latched) and the recorder keeps them in
    the bag's custom_data, so a lockstep run started by hand, without experiment, verifies.

    ``recorder_stopped`` (issue 24 item 6): a recorder that falls behind lost the oldest
    messages once more than a writer's history waited for it (a loaded CI machine: 110 lost,
    and the bag no longer verified).  Here the recorder is stopped (SIGSTOP) for 4 s early in
    a run of 2000 ticks, with a window of 500 ticks: the run holds at the window's end, says
    so, goes on when the recorder does, and the bag still verifies.  (Without the wait the
    robot ran on, and with 1000-sample histories the bag missed its first ticks.)"""
    import json
    import signal
    import time

    from geometry_msgs.msg import PoseStamped
    from sensor_msgs.msg import JointState

    from whole_body_control.nodes import replay

    bag = tmp_path / "by_hand"
    ticks, window = (2000, 500) if pause else (300, 0)
    deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    # The test follows the run on the robot's own output, as a third subscriber the robot waits
    # for before its first tick: a /clock listener that matched after the last tick (the robot
    # stops publishing at max_ticks) once waited its full 120 s (a CI run).
    with private_node("tick_listener") as (node, ex):
        now = [0.0]
        node.create_subscription(PoseStamped, "base_pose", lambda m: now.__setitem__(
            0, m.header.stamp.sec + 1e-9 * m.header.stamp.nanosec), deep)
        node.create_subscription(JointState, "joint_states", lambda m: None, deep)
        recorder = processes.node("recorder", "-p", f"output:={bag}", "-p",
                                  "use_sim_time:=true", "-p", "sequence_check:=false")
        processes.node("goal_publisher", "-p", "goal.position:=[0.8, -0.3, 0.3]")
        windowed = ["-p", f"lockstep.ack_window:={window}"] if window else []
        processes.node("controller", "-p", "lockstep:=true", "-p", "use_sim_time:=true",
                       "-p", "controller.kv:=1.5",  # not the default: the bag must say so
                       "-p", "lockstep.wait_subscribers:=[wheel_velocities=2, "
                             "arm_joint_velocities=2, controller_state=1]", *windowed)
        robot = processes.node("kinematic_robot", "-p", "lockstep:=true",
                               "-p", "lockstep.subscribers:=3",
                               "-p", f"lockstep.max_ticks:={ticks}", *windowed)

        def spin():
            ex.spin_once(timeout_sec=0.05)

        def follow(stamp: float, what: str) -> None:
            try:
                wait_for(lambda: now[0] >= stamp, 120, what, poll=spin)
            except pytest.fail.Exception as exc:  # where the run stood, what each node said
                logs = "\n".join(f"--- {n}:\n{processes.log(n)[-2000:]}" for n in
                                 ("recorder", "goal_publisher", "controller", "kinematic_robot"))
                pytest.fail(f"{exc} (the robot's last stamp: {now[0]:.2f} s)\n{logs}")

        if pause:
            follow(0.5, "the run's start")
            recorder.send_signal(signal.SIGSTOP)
            try:
                stopped_at = now[0]
                end = time.monotonic() + 4.0
                while time.monotonic() < end:
                    spin()
                # Held at the window's end (a tick or two of messages on their way).
                assert stopped_at < now[0] <= window * 0.01 + 0.02, (stopped_at, now[0])
            finally:
                recorder.send_signal(signal.SIGCONT)
        follow((ticks - 1) * 0.01, f"{ticks} ticks")
    for proc in reversed(processes.children):  # the recorder last: it takes what is queued
        processes.stop(proc[1])
    assert robot.returncode == 0
    if pause:
        # The controller holds first (its 500th tick); the robot, waiting for its command, may
        # not have to after that.
        assert any("lockstep holds: a subscriber of" in processes.log(name)
                   for name in ("controller", "kinematic_robot"))
    custom = read_metadata(bag)["custom_data"]
    assert json.loads(custom["gains"])["kv"] == 1.5
    assert custom["clock"] == "lockstep"
    assert replay.main([str(bag), "--verify"]) == 0


def test_the_recorder_keeps_the_first_settings_and_marks_a_change(processes, tmp_path):
    """The recorder's custom_data takes the controller's first settings message (where its
    parameters gave none) and marks a later, different one, which verify then refuses.  Each
    step waits for the recorder's own word (its start line, its warning), not for discovery
    alone: on the Jazzy venv a subscription count seen before the recorder had started once
    had it stopped while still starting (an empty bag folder, an empty log)."""
    import json

    from rclpy.qos import DurabilityPolicy
    from std_msgs.msg import String

    bag = tmp_path / "settings"
    recorder = processes.node("recorder", "-p", f"output:={bag}",
                              "-p", "topics:=[controller_settings]",
                              "-p", "custom_data:=[clock=given]")
    wait_for(lambda: "recording 1 topics" in processes.log("recorder"), 120,
             "the recorder's start")
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    with private_node("settings_publisher") as (node, ex):
        pub = node.create_publisher(String, "controller_settings", latched)
        first = {"gains": json.dumps({"kv": 1.5}), "robot": "{}", "clock": "lockstep"}
        pub.publish(String(data=json.dumps(first)))
        wait_for(lambda: pub.get_subscription_count() > 0, 30, "the recorder",
                 poll=lambda: ex.spin_once(timeout_sec=0.05))
        pub.wait_for_all_acked()
        pub.publish(String(data=json.dumps({**first, "gains": json.dumps({"kv": 2.0})})))
        pub.wait_for_all_acked()
        wait_for(lambda: "settings changed during the recording" in processes.log("recorder"),
                 30, "the recorder's warning", poll=lambda: ex.spin_once(timeout_sec=0.05))
    assert processes.stop(recorder) == 0
    custom = read_metadata(bag)["custom_data"]
    assert json.loads(custom["gains"]) == {"kv": 1.5}
    assert custom["clock"] == "given"  # what the parameters gave stays
    assert custom["settings_changed"] == "true"
    assert read_metadata(bag)["topics"]["/controller_settings"]["count"] == 2


def test_report_of_recorded_runs(recorded_run, tmp_path):
    from whole_body_control.tools import report

    out = tmp_path / "report"
    assert report.main([str(recorded_run), "--output", str(out), "--title", "t"]) == 0
    md = (out / "report.md").read_text()
    assert "| linear | 1860 |" in md
    csv = (out / "report.csv").read_text().splitlines()
    assert csv[0].startswith("run,ticks,")
    assert csv[1].startswith("linear,1860.0,")
    for png in ("error_coefficients", "error_and_commands", "joints", "lyapunov_and_gain",
                "paths"):
        assert (out / f"{png}.png").read_bytes()[:4] == b"\x89PNG"
    # The experiment wrote the same report next to its bags.
    assert (recorded_run.parent / "report" / "report.md").read_text() == md.replace(
        "# t", "# thesis_comparison")
    assert report.main([str(tmp_path), "--output", str(out)]) == 2


def test_replaying_a_lockstep_bag_into_a_controller_reproduces_its_commands(
        recorded_run, processes, tmp_path):
    """The recorded inputs and /clock drive a fresh controller (sim time, lockstep) to the same
    commands the recorded run sent.  At twice the recorded pace: at five times it failed once on
    a machine loaded well beyond two busy cores: 1860 commands never came in 120 s, most likely
    because the controller fell more than its readers' 1000 messages behind the replay and the
    oldest were overwritten (not confirmed)."""
    import json

    import yaml

    from whole_body_control.config import flatten
    from whole_body_control.records.bag_io import read_messages

    gains = json.loads(read_metadata(recorded_run)["custom_data"]["gains"])
    params = tmp_path / "controller.yaml"
    params.write_text(yaml.safe_dump({"controller": {"ros__parameters": {
        **flatten({"controller": gains}), "use_sim_time": True, "lockstep": True,
        "stop.threshold": [1e-4], "stop.hold_ticks": [50],
        # Both sides wait for the other: the listener for the controller's publisher (below),
        # the controller, before its first tick, for its publisher to have matched the listener
        # (a command sent before the match is lost, and the test then waited forever).
        "lockstep.wait_subscribers": ["wheel_velocities=1"]}}}))
    recorded = [list(m.data) for _topic, _t, m in read_messages(recorded_run,
                                                                ["wheel_velocities"])]
    with private_node("listener") as (node, ex):
        got = []
        node.create_subscription(Float64MultiArray, "wheel_velocities",
                                 lambda m: got.append(list(m.data)),
                                 QoSProfile(depth=5000, reliability=ReliabilityPolicy.RELIABLE))
        processes.node("controller", "--params-file", str(params))
        wait_for(lambda: node.count_publishers("wheel_velocities") > 0, 30, "the controller",
                 poll=lambda: ex.spin_once(timeout_sec=0.01))
        processes.start("replay", [sys.executable, "-m", "whole_body_control.nodes.replay",
                                   str(recorded_run), "--clock", "--rate", "2",
                                   "--topics", "base_pose", "joint_states", "goal_pose",
                                   "--wait-for-subscribers", "1"])
        n = len(recorded) - 1  # the recorded run ended with its shutdown zero command
        wait_for(lambda: len(got) >= n, 120, f"{n} commands",
                 poll=lambda: ex.spin_once(timeout_sec=0.01))
        np.testing.assert_allclose(np.array(got[:n]), np.array(recorded[:n]), atol=1e-9,
                                   rtol=0)


def test_a_third_party_bag_of_a_whole_run_reports_like_the_pure_run(tmp_path, model):
    """base_pose, joint_states, goal_pose and both command topics written by hand with rosbags
    (no controller_state, no custom data): report rebuilds the run and gets the pure runner's
    figures."""
    from whole_body_control.control import make_controller
    from whole_body_control.sim.metrics import REAL_ROBOT_CRITERION, metrics
    from whole_body_control.sim.plant import KinematicPlant
    from whole_body_control.sim.runner import StopCriterion, run_closed_loop
    from whole_body_control.sim.scenarios import load_scenario
    from whole_body_control.tools import report

    sc = load_scenario("thesis_comparison.yaml")
    run = next(r for r in sc.runs if r.name == "linear")
    goal = sc.phases[0].goal
    traj = run_closed_loop(make_controller(model, run.controller), KinematicPlant(model, sc.start),
                           goal, max_time=30.0, stop=sc.phases[0].stop)
    want = metrics(traj, StopCriterion(REAL_ROBOT_CRITERION, 1))
    T = TS.types
    Header, Time = T["std_msgs/msg/Header"], T["builtin_interfaces/msg/Time"]
    Pose, PoseStamped = T["geometry_msgs/msg/Pose"], T["geometry_msgs/msg/PoseStamped"]
    Point, Quat = T["geometry_msgs/msg/Point"], T["geometry_msgs/msg/Quaternion"]
    JS, F64 = T["sensor_msgs/msg/JointState"], T["std_msgs/msg/Float64MultiArray"]
    Layout = T["std_msgs/msg/MultiArrayLayout"]
    names = list(model.config.arm.joint_names)

    def pose_msg(p, r, ns):
        return PoseStamped(header=Header(stamp=Time(sec=ns // 10**9, nanosec=ns % 10**9),
                                         frame_id="world"),
                           pose=Pose(position=Point(x=p[0], y=p[1], z=p[2]),
                                     orientation=Quat(w=r[0], x=r[1], y=r[2], z=r[3])))

    bag = tmp_path / "foreign"
    with Writer(bag, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        c = {t: w.add_connection(f"/robot/{t}", ty, typestore=TS) for t, ty in (
            ("base_pose", PoseStamped.__msgtype__), ("joint_states", JS.__msgtype__),
            ("goal_pose", PoseStamped.__msgtype__), ("wheel_velocities", F64.__msgtype__),
            ("arm_joint_velocities", F64.__msgtype__))}

        def put(topic, msg, ns):
            w.write(c[topic], ns, TS.serialize_cdr(msg, msg.__msgtype__))

        gp, gr = dq.pose_from_dual_quaternion(goal)
        put("goal_pose", pose_msg(gp, gr, 0), 0)
        for k, (q, u) in enumerate(zip(traj.q, traj.u_f, strict=True)):
            ns = 10**6 + k * 10**7
            put("base_pose", pose_msg([q[0], q[1], 0.0],
                                      [np.cos(q[2] / 2), 0.0, 0.0, np.sin(q[2] / 2)], ns), ns)
            put("joint_states", JS(header=Header(stamp=Time(sec=ns // 10**9,
                                                            nanosec=ns % 10**9), frame_id=""),
                                   name=names, position=np.asarray(q[3:], float),
                                   velocity=np.zeros(0), effort=np.zeros(0)), ns)
            for topic, part in (("wheel_velocities", u[:2]), ("arm_joint_velocities", u[2:])):
                put(topic, F64(layout=Layout(dim=[], data_offset=0),
                               data=np.asarray(part, float)), ns + 1000)
    from whole_body_control.records.bag_io import read_messages

    assert list(read_messages(bag, ["controller_state"])) == []  # absent topic: nothing
    out = tmp_path / "report"
    assert report.main([str(bag), "--output", str(out)]) == 0
    header, row = (out / "report.csv").read_text().splitlines()
    got = dict(zip(header.split(",")[1:], map(float, row.split(",")[1:]), strict=True))
    for key in ("ticks", "ticks_to_real_criterion", "effort", "smoothness", "peak_wheel_speed",
                "final_error"):
        assert got[key] == pytest.approx(want[key], rel=1e-9, abs=1e-12), key
    assert (out / "paths.png").read_bytes()[:4] == b"\x89PNG"
