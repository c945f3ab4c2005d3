"""The true base beside the controller's view, from a bag (issue 22 item 2: "the report and
animation show the true pose beside the controller's view where they differ"): the robots
publish ``ground_truth``, the recorder keeps it, and a bag's record and path plot take it."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore

from whole_body_control.records.bag_io import read_metadata, trajectory_from_bag

REPO = Path(__file__).resolve().parents[1]
TS = get_typestore(Stores.ROS2_JAZZY)
BAG = REPO / "bags" / "thesis_comparison" / "linear"


def _pose(x: float, y: float, phi: float, stamp_ns: int):
    T = TS.types
    return T["geometry_msgs/msg/PoseStamped"](
        header=T["std_msgs/msg/Header"](
            stamp=T["builtin_interfaces/msg/Time"](sec=stamp_ns // 10**9,
                                                   nanosec=stamp_ns % 10**9),
            frame_id="world"),
        pose=T["geometry_msgs/msg/Pose"](
            position=T["geometry_msgs/msg/Point"](x=x, y=y, z=0.0),
            orientation=T["geometry_msgs/msg/Quaternion"](x=0.0, y=0.0, z=np.sin(phi / 2),
                                                          w=np.cos(phi / 2))))


def with_truth(dst: Path, truth) -> Path:
    """The reference bag with a ``ground_truth`` topic: ``truth(t, [x, y, phi])`` for each of
    its base poses (their stamps, the controller's ticks)."""
    with Reader(BAG) as reader, Writer(dst, version=9, storage_plugin=StoragePlugin.MCAP) as w:
        conns = {c.id: w.add_connection(c.topic, c.msgtype, typestore=TS)
                 for c in reader.connections}
        gt = w.add_connection("/ground_truth", "geometry_msgs/msg/PoseStamped", typestore=TS)
        for conn, t, raw in reader.messages():
            w.write(conns[conn.id], t, raw)
            if conn.topic == "/base_pose":
                m = TS.deserialize_cdr(raw, conn.msgtype)
                stamp = m.header.stamp.sec * 10**9 + m.header.stamp.nanosec
                o = m.pose.orientation
                seen = np.array([m.pose.position.x, m.pose.position.y,
                                 2 * np.arctan2(o.z, o.w)])
                w.write(gt, t, TS.serialize_cdr(_pose(*truth(stamp * 1e-9, seen), stamp),
                                                "geometry_msgs/msg/PoseStamped"))
        for key, value in read_metadata(BAG)["custom_data"].items():
            w.set_custom_data(key, value)
    return dst


def _record(bag: Path):
    from whole_body_control import WholeBody, load_robot_config

    model = WholeBody(load_robot_config())
    return trajectory_from_bag(bag, period=0.01, q_min=model.q_min, q_max=model.q_max), model


def test_a_bag_with_a_true_pose_unlike_the_seen_one_records_both(tmp_path, monkeypatch):
    plain, model = _record(BAG)
    assert plain.q_seen == []  # no ground_truth: the controller's view is all there is
    offset = np.array([0.01, -0.02, 0.05])
    drift = np.array([1e-3, 0.0, 0.0])  # per second: a slipping base
    bag = with_truth(tmp_path / "truth", lambda t, seen: seen + offset + drift * t)
    traj, _ = _record(bag)
    q_view = np.array(plain.q)
    t = np.asarray(traj.t)
    np.testing.assert_allclose(np.array(traj.q_seen), q_view[:, :3], atol=1e-12)
    np.testing.assert_allclose(np.array(traj.q)[:, :3],
                               q_view[:, :3] + offset + drift * t[:, None], atol=1e-9)
    np.testing.assert_array_equal(np.array(traj.q)[:, 3:], q_view[:, 3:])  # the arm: exact

    from whole_body_control.report import analysis

    labels = []

    def keep(fig, path, title):
        labels.extend(line.get_label() for line in fig.axes[0].get_lines())
        return path

    monkeypatch.setattr(analysis, "save_figure", keep)
    analysis.plot_paths({"linear": traj}, model, tmp_path / "paths.png", "t")
    assert "linear base as the controller saw it" in labels


def test_a_true_pose_equal_to_the_seen_one_adds_nothing(tmp_path):
    """Lockstep on the kinematic robot: the controller saw the truth (headings equal up to a
    full turn count the same)."""
    bag = with_truth(tmp_path / "same", lambda t, seen: seen + np.array([0.0, 0.0, 2 * np.pi]))
    traj, _ = _record(bag)
    plain, _ = _record(BAG)
    assert traj.q_seen == []
    np.testing.assert_array_equal(np.array(traj.q), np.array(plain.q))


@pytest.mark.ros
def test_the_robot_publishes_its_true_pose_beside_the_trackers(processes):
    """kinematic_robot with a noisy tracker: ``ground_truth`` is the pose without the noise --
    the kinematic plant's wheel odometry, which never slips, at the same stamps -- while
    ``base_pose`` scatters around it."""
    from geometry_msgs.msg import PoseStamped
    from nav_msgs.msg import Odometry
    from rclpy.qos import QoSProfile, ReliabilityPolicy
    from ros_harness import private_node, wait_for

    from whole_body_control.records.bag_io import base_configuration, stamp_ns

    processes.node("kinematic_robot", "-p", "noise.position_std:=0.01",
                   "-p", "initial_configuration:=[0.5, -0.2, 0.3, 0.0, 0.2, -1.0, -0.8, 0.9]")
    deep = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    got: dict[str, dict[int, np.ndarray]] = {"truth": {}, "seen": {}, "odom": {}}
    with private_node("truth_listener") as (node, ex):
        for topic, kind, key in (("ground_truth", PoseStamped, "truth"),
                                 ("base_pose", PoseStamped, "seen"), ("odom", Odometry, "odom")):
            node.create_subscription(kind, topic, lambda m, key=key: got[key].__setitem__(
                stamp_ns(m), base_configuration(m)), deep)
        wait_for(lambda: len(set(got["truth"]) & set(got["seen"]) & set(got["odom"])) >= 100,
                 60, "100 stamps of each", poll=lambda: ex.spin_once(timeout_sec=0.05))
    common = sorted(set(got["truth"]) & set(got["seen"]) & set(got["odom"]))
    truth = np.array([got["truth"][s] for s in common])
    np.testing.assert_allclose(truth, [[0.5, -0.2, 0.3]] * len(common), atol=1e-12)  # at rest
    np.testing.assert_allclose(np.array([got["odom"][s] for s in common])[:, 2], truth[:, 2],
                               atol=1e-12)
    noise = np.array([got["seen"][s] for s in common])[:, :2] - truth[:, :2]
    assert 0.005 < noise.std() < 0.02  # the tracker's 0.01 m, not the truth
