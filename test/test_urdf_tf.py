"""The robot model for RViz and Foxglove (issue 13, items 3 and 4): the URDF generated from the
robot config, and the transform tree, checked against the controller's kinematics."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from whole_body_control.config import load_robot_config
from whole_body_control.model import WholeBody
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.tf_tree import dynamic_transforms, frame_poses, static_transforms
from whole_body_control.model.urdf import robot_urdf

REPO = Path(__file__).resolve().parents[1]


def matrix(x: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform of a unit dual quaternion (an independent conversion)."""
    w, a, b, c = x[:4]
    R = np.array([[1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b)],
                  [2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a)],
                  [2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)]])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, dq.translation(x)
    return T


@pytest.mark.parametrize("robot", ["robot.yaml", "robot_thesis_real_limits.yaml"])
def test_the_urdf_has_the_models_forward_kinematics(robot):
    config = load_robot_config(REPO / "config" / robot)
    model = WholeBody(config)
    urdf = yourdfpy.URDF.load(io.StringIO(robot_urdf(config)), load_meshes=False)
    assert set(urdf.actuated_joint_names) == {*config.arm.joint_names,
                                              *config.base.wheel_joint_names}
    for name, lo, hi in zip(config.arm.joint_names, config.arm.joint_position_min,
                            config.arm.joint_position_max, strict=True):
        limit = urdf.joint_map[name].limit
        assert (limit.lower, limit.upper) == (lo, hi)
    rng = np.random.default_rng(50)
    for _ in range(50):
        q = np.concatenate((rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 1),
                            rng.uniform(model.q_min, model.q_max)))
        urdf.update_cfg({n: float(v) for n, v in zip(config.arm.joint_names, q[3:],
                                                      strict=True)})
        in_base = urdf.get_transform("end_effector", "base_link")
        c, s = np.cos(q[2]), np.sin(q[2])
        base = np.array([[c, -s, 0, q[0]], [s, c, 0, q[1]], [0, 0, 1, 0], [0, 0, 0, 1]])
        np.testing.assert_allclose(base @ in_base, matrix(model.fkm(q)), atol=1e-9)


def test_the_installed_urdf_is_the_generated_one():
    shipped = (REPO / "urdf" / "whole_body_robot.urdf").read_text()
    assert shipped == robot_urdf(load_robot_config()), \
        "urdf/whole_body_robot.urdf is stale: run `urdf --output urdf/whole_body_robot.urdf`"


def test_the_transform_tree_composes_to_the_models_poses():
    model = WholeBody(load_robot_config())
    rng = np.random.default_rng(3)
    urdf = yourdfpy.URDF.load(io.StringIO(robot_urdf(model.config)), load_meshes=False)
    names = [c for _p, c, _x in [*static_transforms(model), *dynamic_transforms(
        model, np.zeros(model.dof))]]
    assert len(names) == len(set(names))  # a tree: every frame has one parent
    for _ in range(20):
        q = np.concatenate((rng.uniform(-2, 2, 3), rng.uniform(model.q_min, model.q_max)))
        wheels = rng.uniform(-5, 5, 2)
        poses = frame_poses(model, q, wheels)
        np.testing.assert_allclose(matrix(poses["end_effector"]), matrix(model.fkm(q)),
                                   atol=1e-12)
        # every URDF link sits where the tree puts it
        urdf.update_cfg({**{n: float(v) for n, v in zip(model.config.arm.joint_names, q[3:],
                                                         strict=True)},
                         **dict(zip(model.config.base.wheel_joint_names, map(float, wheels),
                                    strict=True))})
        base = matrix(poses["base_link"])
        for link in urdf.link_map:
            np.testing.assert_allclose(base @ urdf.get_transform(link, "base_link"),
                                       matrix(poses[link]), atol=1e-9, err_msg=link)


def _read_independently(bag: Path) -> dict[str, list]:
    """Every message of a bag's .mcap by topic, decoded by mcap_ros2 from the schemas the
    file carries (not by this package's reader)."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    out: dict[str, list] = {}
    (mcap,) = sorted(bag.glob("*.mcap"))
    with mcap.open("rb") as stream:
        reader = make_reader(stream, decoder_factories=[DecoderFactory()])
        for _schema, channel, message, decoded in reader.iter_decoded_messages():
            out.setdefault(channel.topic, []).append((message.log_time, decoded))
    return out


def _stamp(msg) -> int:
    return msg.header.stamp.sec * 1_000_000_000 + msg.header.stamp.nanosec


def _tf_matrix(t) -> np.ndarray:
    r, p = t.transform.rotation, t.transform.translation
    x = dq.dual_quaternion_from_translation_rotation(np.array([p.x, p.y, p.z]),
                                                     np.array([r.w, r.x, r.y, r.z]))
    return matrix(x)


def test_an_experiment_bag_shows_the_robot(tmp_path, ros_domain):
    """/tf, /tf_static, /robot_description and odom in a recorded bag, read by mcap_ros2; the
    end effector through the /tf chain is the recorded end_effector_pose."""
    import subprocess
    import sys

    subprocess.run([sys.executable, "-m", "whole_body_control.tools.experiment",
                    "thesis_comparison.yaml", "--runs", "nonlinear", "--max-time", "2",
                    "--no-report", "--output", str(tmp_path)], check=True, timeout=300,
                   capture_output=True)
    bag = tmp_path / "thesis_comparison" / "nonlinear"
    topics = _read_independently(bag)
    assert {"/odom", "/tf", "/tf_static", "/robot_description"} <= set(topics)
    urdf = yourdfpy.URDF.load(io.StringIO(topics["/robot_description"][0][1].data),
                              load_meshes=False)
    assert "end_effector" in urdf.link_map
    static = {t.child_frame_id: (t.header.frame_id, _tf_matrix(t))
              for t in topics["/tf_static"][0][1].transforms}
    by_stamp: dict[int, dict] = {}
    for _t, msg in topics["/tf"]:
        for t in msg.transforms:
            by_stamp.setdefault(_stamp(t), {})[t.child_frame_id] = (t.header.frame_id,
                                                                    _tf_matrix(t))
    checked = 0
    for _t, pose in topics["/end_effector_pose"]:
        frames = {**static, **by_stamp[_stamp(pose)]}
        T, frame = np.eye(4), "end_effector"
        while frame != "world":  # walk the chain up to the world
            parent, M = frames[frame]
            T, frame = M @ T, parent
        p, o = pose.pose.position, pose.pose.orientation
        recorded = matrix(dq.dual_quaternion_from_translation_rotation(
            np.array([p.x, p.y, p.z]), np.array([o.w, o.x, o.y, o.z])))
        np.testing.assert_allclose(T, recorded, atol=1e-9)
        checked += 1
    assert checked >= 200
    odom_stamps = {_stamp(m) for _t, m in topics["/odom"]}
    assert {_stamp(m) for _t, m in topics["/base_pose"]} <= odom_stamps


def test_add_tf_adds_the_robot_to_an_existing_bag_in_place(tmp_path, capsys):
    import shutil

    import yaml

    from whole_body_control.nodes import replay
    from whole_body_control.records.bag_io import read_metadata
    from whole_body_control.tools import add_tf

    bag = tmp_path / "nonlinear"
    shutil.copytree(REPO / "bags" / "thesis_comparison" / "nonlinear", bag)
    # As rosbag2 records it: the file named NAME_0.mcap, the distribution that recorded it.
    (bag / "nonlinear.mcap").rename(bag / "nonlinear_0.mcap")
    meta = bag / "metadata.yaml"
    meta.write_text(meta.read_text().replace("nonlinear.mcap", "nonlinear_0.mcap")
                    .replace("ros_distro: rosbags", "ros_distro: jazzy"))
    before = read_metadata(bag)
    assert add_tf.main([str(bag)]) == 0
    after = read_metadata(bag)
    info = yaml.safe_load(meta.read_text())["rosbag2_bagfile_information"]
    assert info["ros_distro"] == "jazzy"  # it recorded the run; add_tf only added frames
    assert info["relative_file_paths"] == ["nonlinear_0.mcap"]
    assert [f["path"] for f in info["files"]] == ["nonlinear_0.mcap"]
    assert sorted(p.name for p in bag.iterdir()) == ["metadata.yaml", "nonlinear_0.mcap"]
    joints = before["topics"]["/joint_states"]["count"]
    goals = before["topics"]["/goal_pose"]["count"]
    assert after["topics"]["/tf"]["count"] == joints + goals
    assert after["topics"]["/tf_static"]["count"] == after["topics"]["/robot_description"][
        "count"] == 1
    for topic, entry in before["topics"].items():  # nothing lost
        assert after["topics"][topic]["count"] == entry["count"]
    assert after["custom_data"]["gains"] == before["custom_data"]["gains"]
    assert sorted(p.name for p in tmp_path.iterdir()) == ["nonlinear"]  # no leftovers
    assert replay.main([str(bag), "--verify"]) == 0  # still the same run
    capsys.readouterr()
    assert add_tf.main([str(tmp_path / "nope")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "no such bag" in err


def test_live_transforms_carry_the_tree():
    """What kinematic_robot publishes on /tf where tf2_msgs imports (not here): the messages
    compose to the model's end-effector pose."""
    from rclpy.time import Time

    from whole_body_control.nodes.conversions import transform_msgs

    model = WholeBody(load_robot_config())
    q = np.array([0.4, -0.3, 1.1, 0.2, 0.3, -1.2, -1.0, 1.1])
    msgs = transform_msgs([*static_transforms(model), *dynamic_transforms(model, q)],
                          Time(seconds=3).to_msg())
    frames = {m.child_frame_id: (m.header.frame_id, _tf_matrix(m)) for m in msgs}
    T, frame = np.eye(4), "end_effector"
    while frame != "world":
        parent, M = frames[frame]
        T, frame = M @ T, parent
    np.testing.assert_allclose(T, matrix(model.fkm(q)), atol=1e-12)
    assert all(m.header.stamp.sec == 3 for m in msgs)


@pytest.mark.ros
def test_the_kinematic_robot_publishes_the_tree_live(processes):
    """Issue 24 item 7: /tf and /tf_static live, from a kinematic_robot process, now that
    tf2_msgs is built from its message definition into the venv (interfaces/build.sh).  Read raw
    and decoded by rosbags from the standard definition (not by the built package), the frames
    of each tick compose to the model's end-effector pose at that tick's base pose and joint
    states; /tf_static reaches a subscriber that joins after it was sent (latched)."""
    import time

    from geometry_msgs.msg import PoseStamped
    from rclpy.qos import DurabilityPolicy, QoSProfile, ReliabilityPolicy
    from ros_harness import private_node, wait_for
    from rosbags.typesys import Stores, get_typestore
    from sensor_msgs.msg import JointState

    from whole_body_control.nodes.conversions import base_pose_from_msg

    ts = get_typestore(Stores.ROS2_JAZZY)
    config = load_robot_config()
    model = WholeBody(config)
    q0 = [0.3, -0.2, 0.7, 0.1, 0.4, -1.0, -0.8, 0.9]
    processes.node("kinematic_robot", "-p", f"initial_configuration:={q0}")
    time.sleep(1.0)  # /tf_static was sent at the start: this subscriber joins later
    latched = QoSProfile(depth=1, reliability=ReliabilityPolicy.RELIABLE,
                         durability=DurabilityPolicy.TRANSIENT_LOCAL)
    deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    with private_node("tf_listener") as (node, ex):
        tf, static, poses, joints = {}, [], {}, {}

        def decode(data):
            return ts.deserialize_cdr(data, "tf2_msgs/msg/TFMessage")

        def on_tf(data):
            for t in decode(data).transforms:
                tf.setdefault(_stamp(t), {})[t.child_frame_id] = (t.header.frame_id,
                                                                  _tf_matrix(t))

        node.create_subscription(PoseStamped, "base_pose", lambda m: poses.__setitem__(
            _stamp(m), base_pose_from_msg(m)), deep)
        node.create_subscription(JointState, "joint_states", lambda m: joints.__setitem__(
            _stamp(m), dict(zip(m.name, m.position, strict=True))), deep)
        from tf2_msgs.msg import TFMessage

        node.create_subscription(TFMessage, "/tf", on_tf, deep, raw=True)
        node.create_subscription(TFMessage, "/tf_static",
                                 lambda data: static.append(decode(data)), latched, raw=True)
        wait_for(lambda: static and len(set(tf) & set(poses) & set(joints)) >= 50, 60,
                 "50 ticks of /tf, base_pose and joint_states, and /tf_static",
                 poll=lambda: ex.spin_once(timeout_sec=0.05))
    frames_static = {t.child_frame_id: (t.header.frame_id, _tf_matrix(t))
                     for t in static[0].transforms}
    checked = 0
    for stamp in sorted(set(tf) & set(poses) & set(joints)):
        frames = {**frames_static, **tf[stamp]}
        T, frame = np.eye(4), "end_effector"
        while frame != "world":
            parent, M = frames[frame]
            T, frame = M @ T, parent
        q = np.concatenate((poses[stamp], [joints[stamp][n] for n in config.arm.joint_names]))
        np.testing.assert_allclose(T, matrix(model.fkm(q)), atol=1e-9)
        checked += 1
    assert checked >= 50


def test_the_built_tf2_msgs_is_the_standard_type():
    """tf2_msgs built into the venv from interfaces/ (no PyPI package has it) is the type a ROS
    install's tf2 speaks: its type hash equals the one rosbags derives from the Jazzy
    definitions, so a subscriber elsewhere matches it."""
    import json
    import sys

    from rosbags.typesys import Stores, get_typestore

    built = json.loads((Path(sys.prefix) / "share" / "tf2_msgs" / "msg" / "TFMessage.json")
                       .read_text())
    hashes = {h["type_name"]: h["hash_string"] for h in built["type_hashes"]}
    standard = get_typestore(Stores.ROS2_JAZZY).hash_rihs01("tf2_msgs/msg/TFMessage")
    assert hashes["tf2_msgs/msg/TFMessage"] == standard


@pytest.mark.ros
def test_a_recorder_started_late_keeps_the_latched_tf_static(processes, tmp_path):
    """/tf_static is sent once, latched: a recorder asked for it after the robot started still
    records it (it reads it as a latched topic), and the bag's message is the model's static
    frames."""
    from ros_harness import wait_for

    from whole_body_control.records.bag_io import read_metadata

    processes.node("kinematic_robot")
    wait_for(lambda: "real time" in processes.log("kinematic_robot"), 60, "the robot's start")
    bag = tmp_path / "static"
    recorder = processes.node("recorder", "-p", f"output:={bag}", "-p", "topics:=[/tf_static]")
    wait_for(lambda: (bag / "metadata.yaml").exists() or "recording" in processes.log(
        "recorder"), 60, "the recorder's start")
    import time

    time.sleep(3.0)  # discovery, and the latched message
    assert processes.stop(recorder) == 0
    meta = read_metadata(bag)
    assert meta["topics"]["/tf_static"]["count"] == 1
    (msg,) = [m for _t, m in _read_independently(bag)["/tf_static"]]
    model = WholeBody(load_robot_config())
    assert sorted(t.child_frame_id for t in msg.transforms) == sorted(
        child for _parent, child, _x in static_transforms(model))
