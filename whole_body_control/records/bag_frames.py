"""Bags that show the robot: ``/tf``, ``/tf_static`` and ``/robot_description`` added to a bag.

Written with rosbags (which knows ``tf2_msgs`` wherever rclpy has no such package) from what the
bag already holds: per ``joint_states`` message one ``/tf`` message at its stamp with
``odom -> base_link`` (from ``odom`` at that stamp, else the latest ``base_pose``), the wheels
and every arm joint; per ``goal_pose`` one with ``world -> goal``; at the start one
``/tf_static`` message (``world -> odom``, the mount, the DH links' constant parts, the tool)
and ``/robot_description`` (std_msgs/String: the URDF of the robot the bag records), both
offered transient local so a late subscriber of a replay still gets them.  The tree and the URDF
come from :mod:`whole_body_control.model.tf_tree` and :mod:`whole_body_control.model.urdf`, so
Foxglove's 3D panel and RViz draw the robot the controller modelled.  No rclpy here.
"""

from __future__ import annotations

import shutil
from bisect import bisect_right
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.rosbag2 import Reader

from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.tf_tree import (
    GOAL_FRAME,
    WORLD_FRAME,
    Transform,
    dynamic_transforms,
    static_transforms,
)
from whole_body_control.model.urdf import robot_urdf
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.records.bag_io import (
    LATCHED_QOS,
    TYPESTORE,
    BagError,
    BagWriter,
    arm_configuration,
    base_configuration,
    read_metadata,
    robot_config_from_bag,
    stamp_ns,
)

__all__ = ["FRAME_TOPICS", "add_robot_frames", "transform_message"]

#: The topics this adds (an existing one is written anew).
FRAME_TOPICS = ("/tf", "/tf_static", "/robot_description")
_T = TYPESTORE.types


def _time(ns: int) -> Any:
    return _T["builtin_interfaces/msg/Time"](sec=ns // 1_000_000_000, nanosec=ns % 1_000_000_000)


def transform_message(transforms: Iterable[Transform], stamp_ns_: int) -> bytes:
    """A serialized tf2_msgs/TFMessage of ``(parent, child, dual quaternion)`` at a stamp."""
    out = []
    for parent, child, x in transforms:
        xs = dq.shortest(np.asarray(x, dtype=float))
        p = dq.translation(xs)
        out.append(_T["geometry_msgs/msg/TransformStamped"](
            header=_T["std_msgs/msg/Header"](stamp=_time(stamp_ns_), frame_id=parent),
            child_frame_id=child,
            transform=_T["geometry_msgs/msg/Transform"](
                translation=_T["geometry_msgs/msg/Vector3"](x=float(p[0]), y=float(p[1]),
                                                           z=float(p[2])),
                rotation=_T["geometry_msgs/msg/Quaternion"](w=float(xs[0]), x=float(xs[1]),
                                                           y=float(xs[2]), z=float(xs[3])))))
    return bytes(TYPESTORE.serialize_cdr(_T["tf2_msgs/msg/TFMessage"](transforms=out),
                                         "tf2_msgs/msg/TFMessage"))



def add_robot_frames(bag: str | Path, output: str | Path | None = None) -> dict[str, int]:
    """Write ``bag`` with ``/tf``, ``/tf_static`` and ``/robot_description`` added to ``output``
    (None: in place, through a new bag beside it that then takes its name).  Returns the number
    of messages written per added topic."""
    src = Path(bag)
    custom = read_metadata(src)["custom_data"]  # a clear BagError for what is not a bag
    model = WholeBody(robot_config_from_bag(custom))
    # In place: a new bag of the same name in a folder beside it (its .mcap file is named after
    # the bag), which then takes the old one's place.
    work = src.parent / f".{src.name}.frames" if output is None else None
    dst = work / src.name if work is not None else Path(str(output))
    if dst.exists():
        raise BagError(f"{dst} exists already; refusing to overwrite a bag")
    bases = _BasePoses(src)
    counts = dict.fromkeys(FRAME_TOPICS, 0)
    try:
        with Reader(src) as reader, BagWriter(dst, custom_data={**custom,
                                                                "robot_frames": "1"}) as out:
            start = reader.start_time
            out.add_topic("/tf_static", "tf2_msgs/msg/TFMessage", qos=LATCHED_QOS)
            out.write("/tf_static", start, transform_message(static_transforms(model), start))
            out.add_topic("/robot_description", "std_msgs/msg/String", qos=LATCHED_QOS)
            out.write("/robot_description", start, TYPESTORE.serialize_cdr(
                _T["std_msgs/msg/String"](data=robot_urdf(model.config)),
                "std_msgs/msg/String"))
            out.add_topic("/tf", "tf2_msgs/msg/TFMessage")
            counts["/tf_static"] = counts["/robot_description"] = 1
            for conn, t, raw in reader.messages():
                if conn.topic in FRAME_TOPICS:
                    continue  # written anew
                out.add_topic(conn.topic, conn.msgtype)
                out.write(conn.topic, t, raw)
                frames = _frames_of(model, bases, conn, raw)
                if frames is not None:
                    out.write("/tf", t, frames)
                    counts["/tf"] += 1
    except BaseException:
        shutil.rmtree(work if work is not None else dst, ignore_errors=True)
        raise
    _keep_origin(src, dst)
    if work is not None:  # the new bag takes the old one's place
        old = work / f"{src.name}.old"
        src.rename(old)
        dst.rename(src)
        shutil.rmtree(work)
    return counts


def _keep_origin(src: Path, dst: Path) -> None:
    """``dst``, the bag written from ``src`` with frames added, keeps what says where ``src``
    came from: its ``ros_distro`` (the distribution that recorded it, not the writer's
    ``rosbags``) and, written in place, the name of its one storage file (rosbag2 names it
    ``NAME_0.mcap``, the writer after the folder), so that nothing pointing at the file breaks."""
    import yaml

    old_meta, new_meta = src / "metadata.yaml", dst / "metadata.yaml"
    if not (old_meta.is_file() and new_meta.is_file()):
        return  # a lone .mcap file: nothing names it but itself
    key = "rosbag2_bagfile_information"
    old_tree = yaml.safe_load(old_meta.read_text())
    old = old_tree.get(key, {}) if isinstance(old_tree, dict) else {}
    tree = yaml.safe_load(new_meta.read_text())
    new = tree[key]  # rosbags writes it
    if "ros_distro" in old:
        new["ros_distro"] = old["ros_distro"]
    old_files, new_files = old.get("relative_file_paths", []), new["relative_file_paths"]
    if dst.name == src.name and len(old_files) == len(new_files) == 1 \
            and old_files[0] != new_files[0]:
        (dst / new_files[0]).rename(dst / old_files[0])
        new["relative_file_paths"] = [old_files[0]]
        for entry in new.get("files", []):
            if entry.get("path") == new_files[0]:
                entry["path"] = old_files[0]
    new_meta.write_text(yaml.safe_dump(tree, sort_keys=False))


class _BasePoses:
    """A bag's base poses by stamp: odometry when it has it (every step), else the latest
    tracker pose at or before the stamp."""

    def __init__(self, bag: Path) -> None:
        self.odom: dict[int, np.ndarray] = {}
        tracker: list[tuple[int, np.ndarray]] = []
        with Reader(bag) as reader:
            for conn, _t, raw in reader.messages():
                if conn.topic.endswith("/odom") or conn.topic.endswith("/base_pose"):
                    msg: Any = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
                    if conn.msgtype == "nav_msgs/msg/Odometry":
                        pose = _T["geometry_msgs/msg/PoseStamped"](header=msg.header,
                                                                    pose=msg.pose.pose)
                        self.odom[stamp_ns(msg)] = base_configuration(pose)
                    else:
                        tracker.append((stamp_ns(msg), base_configuration(msg)))
        tracker.sort(key=lambda item: item[0])
        self._tracker = tracker
        self._stamps = [s for s, _ in tracker]

    def at(self, stamp: int) -> np.ndarray | None:
        base = self.odom.get(stamp)
        if base is None:
            i = bisect_right(self._stamps, stamp)
            base = self._tracker[i - 1][1] if i else None
        return base


def _frames_of(model: WholeBody, bases: _BasePoses, conn: Any, raw: bytes) -> bytes | None:
    """The /tf message a recorded message gives: the robot's transforms for joint_states, the
    goal's for goal_pose (None for other topics, or before a base pose is known)."""
    if conn.topic.endswith("/joint_states"):
        msg: Any = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
        stamp = stamp_ns(msg)
        base = bases.at(stamp)
        arm = arm_configuration(msg, list(model.config.arm.joint_names))
        if base is None or arm is None:
            return None
        index = {n: k for k, n in enumerate(msg.name)}
        wheels = [float(msg.position[index[n]]) if n in index else 0.0
                  for n in model.config.base.wheel_joint_names]
        return transform_message(dynamic_transforms(model, np.concatenate((base, arm)), wheels),
                                 stamp)
    if conn.topic.endswith("/goal_pose"):
        msg = TYPESTORE.deserialize_cdr(raw, conn.msgtype)
        p, o = msg.pose.position, msg.pose.orientation
        x = dq.dual_quaternion_from_pose(np.array([p.x, p.y, p.z]),
                                         np.array([o.w, o.x, o.y, o.z]), tol=1e-3)
        return transform_message([(WORLD_FRAME, GOAL_FRAME, x)], stamp_ns(msg))
    return None
