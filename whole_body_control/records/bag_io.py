"""rosbag2 (MCAP storage) writing and reading with rosbags; no rclpy.

:class:`BagWriter` takes serialized CDR messages as they come off the wire (the recorder's raw
subscriptions) and writes them untouched, with the topics' QoS profiles (bags without them replay
badly, ros2/rosbag2#1237) and ``custom_data`` describing the run.  :func:`read_messages`
deserializes a bag; :func:`trajectory_from_bag` rebuilds the controller's per-tick record so
:func:`whole_body_control.sim.metrics.metrics` applies to recorded runs exactly as to pure ones.
"""

from __future__ import annotations

import dataclasses
import json
import math
from collections.abc import Iterable, Iterator, Mapping
from pathlib import Path
from typing import Any

import numpy as np
from rosbags.interfaces import (
    Qos,
    QosDurability,
    QosHistory,
    QosLiveliness,
    QosReliability,
    QosTime,
)
from rosbags.rosbag2 import Reader, StoragePlugin, Writer
from rosbags.rosbag2.enums import CompressionFormat, CompressionMode
from rosbags.typesys import Stores, get_typestore

from whole_body_control.config import (
    ControllerConfig,
    RobotConfig,
    load_robot_config,
    robot_config_from_flat,
    robot_config_to_flat,
)
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import ROW
from whole_body_control.records.state_layout import fields_of
from whole_body_control.sim.runner import Trajectory

__all__ = ["BagError", "BagWriter", "arm_configuration", "base_configuration", "pose_of",
           "read_messages", "read_metadata", "repair_bag", "robot_config_from_bag",
           "settings_custom_data", "stamp_ns", "trajectory_from_bag", "trajectory_from_streams"]

TYPESTORE = get_typestore(Stores.ROS2_JAZZY)

def _reliable_qos(depth: int, durability: QosDurability) -> Qos:
    return Qos(
        history=QosHistory.KEEP_LAST, depth=depth, reliability=QosReliability.RELIABLE,
        durability=durability, deadline=QosTime(sec=0, nsec=0),
        lifespan=QosTime(sec=0, nsec=0), liveliness=QosLiveliness.AUTOMATIC,
        liveliness_lease_duration=QosTime(sec=0, nsec=0), avoid_ros_namespace_conventions=False)


#: The QoS every node of this package offers on the topics it publishes.
RELIABLE_QOS = _reliable_qos(1000, QosDurability.VOLATILE)
#: Latched (transient local), as robot_state_publisher offers /tf_static and
#: /robot_description.
LATCHED_QOS = _reliable_qos(1, QosDurability.TRANSIENT_LOCAL)


class BagError(RuntimeError):
    """A bag cannot be read or written; the text says why."""


class BagWriter:
    """Context manager writing a rosbag2 v9 bag with MCAP storage.

    ``custom_data`` (string to string) lands in ``metadata.yaml``.  Topics are added on first use.
    """

    def __init__(self, path: str | Path, *, custom_data: Mapping[str, str] | None = None,
                 compress: bool = True) -> None:
        self.path = Path(path)
        if self.path.exists():
            raise BagError(f"{self.path} exists already; refusing to overwrite a bag")
        self._writer = Writer(self.path, version=9, storage_plugin=StoragePlugin.MCAP)
        self._closed = False
        if compress:
            # zstd inside the MCAP chunks: Foxglove, mcap and rosbag2 read it as it is.
            self._writer.set_compression(CompressionMode.STORAGE, CompressionFormat.ZSTD)
        self._custom = dict(custom_data or {})
        self._connections: dict[str, Any] = {}
        self.count = 0

    def __enter__(self) -> BagWriter:
        self._writer.open()
        for k, v in self._custom.items():
            self._writer.set_custom_data(k, str(v))
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def add_topic(self, topic: str, msgtype: str, qos: Qos = RELIABLE_QOS) -> None:
        """Register ``topic`` of ROS type ``msgtype`` (``pkg/msg/Type``), offered with ``qos``."""
        if topic not in self._connections:
            self._connections[topic] = self._writer.add_connection(
                topic, msgtype, typestore=TYPESTORE, offered_qos_profiles=[qos])

    def set_custom_data(self, key: str, value: str) -> None:
        """Add or replace one ``custom_data`` entry of ``metadata.yaml`` (written on close)."""
        self._custom[key] = value
        self._writer.set_custom_data(key, value)

    def write(self, topic: str, timestamp_ns: int, data: bytes | memoryview) -> None:
        """Write one serialized (CDR) message received at ``timestamp_ns``."""
        self._writer.write(self._connections[topic], int(timestamp_ns), data)
        self.count += 1

    def close(self) -> None:
        """Write the bag's summary and metadata (once; later calls do nothing)."""
        if not self._closed:
            self._writer.close()
            self._closed = True


def _open(path: str | Path) -> Reader:
    path = Path(path)
    if not path.exists():
        raise BagError(f"{path}: no such bag")
    if path.is_dir() and not (path / "metadata.yaml").exists() and not list(path.glob("*.mcap")):
        raise BagError(f"{path}: not a rosbag2 bag (no metadata.yaml, no .mcap file)")
    try:
        reader = Reader(path)
        reader.open()
    except Exception as exc:  # rosbags raises several types for broken files
        raise BagError(f"{path}: cannot be read as a rosbag2 bag ({exc})") from exc
    return reader


def read_messages(path: str | Path, topics: Iterable[str] | None = None
                  ) -> Iterator[tuple[str, int, Any]]:
    """``(topic, timestamp_ns, message)`` in recorded order, deserialized."""
    reader = _open(path)
    try:
        # "status" matches "/status" and "/ns/status": relative names, as the nodes use them.
        wanted = set(topics) if topics is not None else None

        def name(topic: str) -> str | None:
            if wanted is None:
                return topic
            for w in wanted:
                if topic == w or topic.endswith("/" + w.lstrip("/")):
                    return w
            return None

        names = {c.id: n for c in reader.connections if (n := name(c.topic)) is not None}
        conns = [c for c in reader.connections if c.id in names]
        if not conns:
            return  # rosbags reads every connection when given none
        try:
            for conn, t, raw in reader.messages(connections=conns):
                yield names[conn.id], t, TYPESTORE.deserialize_cdr(raw, conn.msgtype)
        except Exception as exc:
            raise BagError(f"{path}: broken message data ({exc})") from exc
    finally:
        reader.close()


def read_metadata(path: str | Path) -> dict[str, Any]:
    """Topics with types and counts, duration, and ``custom_data`` of a bag."""
    reader = _open(path)
    try:
        info = _bag_information(Path(path))
        custom = {str(k): str(v) for k, v in (info.get("custom_data") or {}).items()}
        return {
            "topics": {c.topic: {"type": c.msgtype, "count": c.msgcount}
                       for c in reader.connections},
            "duration_ns": reader.duration,
            "message_count": reader.message_count,
            "custom_data": custom,
        }
    finally:
        reader.close()


def _bag_information(path: Path) -> dict[str, Any]:
    """``rosbag2_bagfile_information`` of a bag: its ``metadata.yaml``, or for a lone ``.mcap``
    file the copy rosbag2 keeps in the file itself (metadata record ``rosbag2``,
    ``serialized_metadata``); empty when neither is there (a bag cut off before closing)."""
    import yaml

    def information(tree: Any) -> dict[str, Any]:
        tree = tree if isinstance(tree, dict) else {}
        info = tree.get("rosbag2_bagfile_information", tree)
        return info if isinstance(info, dict) else {}

    meta_file = path / "metadata.yaml"
    if meta_file.is_file():
        return information(yaml.safe_load(meta_file.read_text()))
    files = [path] if path.is_file() else sorted(path.glob("*.mcap"))
    for file in files:
        try:
            from mcap.reader import make_reader

            with file.open("rb") as stream:
                for record in make_reader(stream).iter_metadata():
                    if record.name == "rosbag2" and "serialized_metadata" in record.metadata:
                        return information(
                            yaml.safe_load(record.metadata["serialized_metadata"]))
        except Exception:  # a truncated file has no summary: no metadata
            continue
    return {}


#: The controller's settings as ``custom_data`` entries (JSON of :func:`settings_custom_data`),
#: published by the controller (latched) so that a recorder started by hand records them too.
SETTINGS_TOPIC = "controller_settings"


def settings_custom_data(controller: ControllerConfig, robot: RobotConfig, *,
                         lockstep: bool, base_pose_source: str = "base_pose",
                         obstacles: np.ndarray | None = None, obstacles_topic: bool = False
                         ) -> dict[str, str]:
    """What a bag's ``custom_data`` records of the controller that ran, from which ``replay
    --verify`` recomputes its ticks: its settings (``gains``), the robot as it models it
    (``robot``, flat parameters), its ``clock`` (``lockstep`` or ``realtime``), where it took
    the base pose from (``base_pose_source``: the ``base_pose`` topic or ``odom``) and, with
    obstacles, its ``obstacles_file``'s rows (``obstacles``, :func:`~whole_body_control.model.
    collision.obstacle_rows`) and whether more came on the ``obstacles`` topic
    (``obstacles_topic``)."""
    out = {"gains": json.dumps(dataclasses.asdict(controller), sort_keys=True),
           "robot": json.dumps(robot_config_to_flat(robot), sort_keys=True),
           "clock": "lockstep" if lockstep else "realtime",
           "base_pose_source": base_pose_source}
    if obstacles is not None and len(obstacles):
        out["obstacles"] = json.dumps(np.asarray(obstacles, dtype=float).tolist())
    if obstacles_topic:
        out["obstacles_topic"] = "true"
    return out


def robot_config_from_bag(custom: Mapping[str, str]) -> RobotConfig:
    """The robot a bag's ``custom_data`` records (``robot``: its flat parameters as JSON), or
    the package's default robot when it records none."""
    if "robot" not in custom:
        return load_robot_config()
    return robot_config_from_flat(json.loads(custom["robot"]))


def stamp_ns(msg: Any) -> int:
    """``header.stamp`` of a stamped message in nanoseconds."""
    return int(msg.header.stamp.sec) * 1_000_000_000 + int(msg.header.stamp.nanosec)


def _true_base(path: str | Path, traj: Trajectory) -> None:
    """Where the bag has the robot's ``ground_truth`` and it differs from the controller's
    view (a tracker's noisy, late pose; odometry that slipped), ``traj.q`` takes the true base
    at each tick's stamp (the latest at or before it) and ``traj.q_seen`` the controller's, as
    a pure run records them; the report and animation then draw both."""
    truth = [(stamp_ns(m), base_configuration(m))
             for _topic, _t, m in read_messages(path, ["ground_truth"])]
    if not truth or not traj.t:
        return
    truth.sort(key=lambda entry: entry[0])
    stamps = np.array([s for s, _ in truth])
    poses = np.array([p for _, p in truth])
    ticks = np.round(np.asarray(traj.t) * 1e9).astype(np.int64)
    index = np.searchsorted(stamps, ticks, side="right") - 1
    if index[0] < 0:  # ticks before the first true pose: the view is all there is
        return
    seen = np.array([q[:3] for q in traj.q])
    true = poses[index]
    # Headings as the controller counts them (it may have turned past pi): the true one is
    # the nearest equivalent angle.
    true[:, 2] = seen[:, 2] + np.angle(np.exp(1j * (true[:, 2] - seen[:, 2])))
    if np.max(np.abs(true - seen)) <= 1e-9:  # it saw the truth
        return
    traj.q_seen = [row.copy() for row in seen]
    for q, pose in zip(traj.q, true, strict=True):
        q[:3] = pose


def base_configuration(msg: Any) -> np.ndarray:
    """``[x, y, phi]`` of a recorded planar base pose (PoseStamped, or Odometry's pose)."""
    pose = msg.pose.pose if hasattr(msg, "twist") else msg.pose  # nav_msgs/Odometry
    o, p = pose.orientation, pose.position
    return np.array([p.x, p.y, 2.0 * math.atan2(o.z, o.w)])


def arm_configuration(msg: Any, names: Iterable[str]) -> np.ndarray | None:
    """Positions of ``names`` from a recorded JointState, or None if one is missing."""
    index = {n: i for i, n in enumerate(msg.name)}
    names = list(names)
    if not all(n in index for n in names):
        return None
    return np.array([msg.position[index[n]] for n in names], dtype=float)


def pose_of(msg: Any) -> np.ndarray:
    """Unit dual quaternion (8,) of a recorded PoseStamped."""
    p, o = msg.pose.position, msg.pose.orientation
    return dq.dual_quaternion_from_pose(np.array([p.x, p.y, p.z]), np.array([o.w, o.x, o.y, o.z]),
                                        tol=1e-3)


def trajectory_from_bag(path: str | Path, *, period: float, q_min: np.ndarray,
                        q_max: np.ndarray, model: Any = None) -> Trajectory:
    """The controller's per-tick record from a bag.

    With ``controller_state`` (this package's controller): one message per tick carries
    everything (layout in :mod:`whole_body_control.records.state_layout`).  Without it (a bag from
    another controller or written by hand) and given the robot ``model``, the record is rebuilt
    from ``base_pose``, ``joint_states``, ``goal_pose`` and the two command topics
    (:func:`trajectory_from_streams`).
    """
    msgs = [m for _topic, _t, m in read_messages(path, ["controller_state"])]
    if not msgs:
        if model is not None:
            return trajectory_from_streams(path, model, period=period)
        raise BagError(f"{path}: no controller_state messages (not a controller run?)")
    custom = read_metadata(path).get("custom_data", {})
    labels = fields_of(msgs[0])
    col = {name: i for i, name in enumerate(labels)}
    x0 = col["x_err_0"]
    clamped = [i for name, i in col.items() if name.startswith("clamped_")]
    q_cols = [col["q_x"], col["q_y"], col["q_phi"]] + [
        i for name, i in col.items() if name.startswith("q_") and name not in
        ("q_x", "q_y", "q_phi")]
    u_cols = [i for name, i in col.items() if name.startswith("u_")]  # wheels, then the arm
    traj = Trajectory(period=period, q_min=q_min, q_max=q_max)
    if "obstacles" in custom:  # the controller's obstacles_file, as recorded for verify
        traj.obstacles = np.array(json.loads(custom["obstacles"]), dtype=float).reshape(-1, ROW)
    for m in msgs:
        s = np.asarray(m.data, dtype=float)
        traj.t.append(s[col["t"]])
        traj.error_norm.append(s[col["error_norm"]])
        traj.kp.append(s[col["kp"]])
        traj.V.append(s[col["V"]])
        traj.scale.append(s[col["saturation_scale"]])
        traj.sigma.append(s[col["sigma"]])
        traj.x_err.append(s[x0:x0 + 8])
        traj.clamped.append(s[clamped] > 0.5)
        traj.q.append(s[q_cols])
        traj.u_f.append(s[u_cols])
        traj.phase.append(int(s[col["goal"]]) - 1 if "goal" in col else 0)
        if "goal_error" in col:
            traj.goal_error.append(s[col["goal_error"]])
        if "x_ref_0" in col:
            traj.x_ref.append(s[col["x_ref_0"]:col["x_ref_0"] + 8])
        traj.clearance.append(s[col["clearance"]] if "clearance" in col else math.nan)
    _true_base(path, traj)
    for topic, _t, m in read_messages(path, ["planned_base_path", "planned_path"]):
        points = np.array([[p.pose.position.x, p.pose.position.y, p.pose.position.z,
                            2.0 * math.atan2(p.pose.orientation.z, p.pose.orientation.w)]
                           for p in m.poses])
        if not len(points):
            continue
        if topic.endswith("planned_base_path"):
            traj.planned_base_paths.append(points[:, [0, 1, 3]])
        else:
            traj.planned_paths.append(points[:, :3])
    # The run converged if its last tick met the (last goal's) stop criterion; an earlier goal
    # of a sequence converging does not count.
    if np.asarray(msgs[-1].data)[col["converged"]] > 0.5:
        traj.converged_tick = len(traj.t)
    return traj


def trajectory_from_streams(path: str | Path, model: Any, *, period: float) -> Trajectory:
    """Per-tick record rebuilt from the inputs and commands of any bag.

    Tick k is the k-th ``wheel_velocities`` message with the k-th ``arm_joint_velocities``
    message, at the former's record time; its configuration is the latest ``base_pose`` and
    ``joint_states`` recorded by then and its goal the latest ``goal_pose`` (the first one for
    ticks before it).  Pose error and error norm follow from the robot's kinematics; what only
    the controller knew (V, kp, saturation, clamping, sigma) is NaN or False.
    """
    topics = ["base_pose", "joint_states", "goal_pose", "wheel_velocities",
              "arm_joint_velocities"]
    names = list(model.config.arm.joint_names)
    events: list[tuple[int, str, Any]] = []
    found: set[str] = set()
    for topic, t_rec, msg in read_messages(path, topics):
        name = topic.lstrip("/").rsplit("/", 1)[-1]
        found.add(name)
        events.append((t_rec, name, msg))
    missing = [t for t in topics if t not in found]
    if missing:
        raise BagError(f"{path}: no controller_state, and no {', '.join(missing)} to rebuild "
                       f"the run from")
    wheels = [(t, np.asarray(m.data, dtype=float)) for t, n, m in events
              if n == "wheel_velocities"]
    arms = [np.asarray(m.data, dtype=float) for _t, n, m in events
            if n == "arm_joint_velocities"]
    goals = [(t, pose_of(m)) for t, n, m in events if n == "goal_pose"]
    traj = Trajectory(period=period, q_min=model.q_min, q_max=model.q_max)
    base = arm = None
    i = 0
    inputs = [(t, n, m) for t, n, m in events if n in ("base_pose", "joint_states")]
    t0 = events[0][0]
    for (t_cmd, wheel), arm_cmd in zip(wheels, arms, strict=False):
        while i < len(inputs) and inputs[i][0] <= t_cmd:
            _t, n, m = inputs[i]
            if n == "base_pose":
                base = base_configuration(m)
            elif (parsed := arm_configuration(m, names)) is not None:
                arm = parsed  # a joint_states without the arm's joints changes nothing
            i += 1
        if base is None or arm is None:
            continue
        usable = [g for t, g in goals if t <= t_cmd] or [goals[0][1]]
        q = np.concatenate((base, arm))
        x = model.fkm(q)
        x_err = dq.pose_error(x, usable[-1])
        traj.t.append((t_cmd - t0) * 1e-9)
        traj.q.append(q)
        traj.u_f.append(np.concatenate((wheel, arm_cmd)))
        traj.x.append(x)
        traj.x_ref.append(usable[-1])
        traj.x_err.append(x_err)
        traj.error_norm.append(dq.error_norm(x_err))
        for column in (traj.kp, traj.V, traj.scale, traj.sigma):
            column.append(float("nan"))
        traj.clamped.append(np.zeros(len(names), dtype=bool))
        traj.phase.append(0)
    if not traj.t:
        raise BagError(f"{path}: no command with a base pose and joint states before it")
    return traj


def repair_bag(src: str | Path, dst: str | Path) -> dict[str, int]:
    """Recover a bag whose recorder was killed (no metadata.yaml, no MCAP summary).

    Every chunk that reached the disk whole is read back record by record (mcap's streaming
    reader needs no footer) and written to a new bag ``dst`` with its metadata; the unflushed
    tail is lost.  Returns the number of messages recovered per topic.
    """
    from mcap.exceptions import McapError
    from mcap.records import Channel, Message, Schema
    from mcap.stream_reader import StreamReader

    src = Path(src)
    files = [src] if src.is_file() else sorted(src.glob("*.mcap"))
    if not files:
        raise BagError(f"{src}: no .mcap file to repair")
    schemas: dict[int, str] = {}
    channels: dict[int, tuple[str, str]] = {}
    counts: dict[str, int] = {}
    with BagWriter(dst) as out:
        for f in files:
            with f.open("rb") as stream:
                try:
                    for record in StreamReader(stream).records:
                        if isinstance(record, Schema):
                            schemas[record.id] = record.name
                        elif isinstance(record, Channel):
                            channels[record.id] = (record.topic, schemas.get(record.schema_id, ""))
                        elif isinstance(record, Message) and record.channel_id in channels:
                            topic, msgtype = channels[record.channel_id]
                            out.add_topic(topic, msgtype)
                            out.write(topic, record.log_time, record.data)
                            counts[topic] = counts.get(topic, 0) + 1
                except (McapError, EOFError, ValueError, OSError):
                    pass  # the truncated tail: everything before it is kept
    return counts
