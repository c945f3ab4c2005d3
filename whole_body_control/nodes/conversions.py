"""Message <-> numpy conversions, with validation: a bad message raises :class:`InputError`
with the reason, which the nodes count and report instead of acting on it."""

from __future__ import annotations

import array
import math
from collections.abc import Sequence

import numpy as np
from builtin_interfaces.msg import Time
from geometry_msgs.msg import Point, PoseStamped, TransformStamped, TwistStamped
from nav_msgs.msg import Odometry, Path
from sensor_msgs.msg import JointState
from std_msgs.msg import ColorRGBA, Float64MultiArray, MultiArrayDimension
from visualization_msgs.msg import Marker

from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import BOX, CYLINDER, PLANE, SPHERE

__all__ = [
    "InputError",
    "array_msg",
    "base_pose_from_msg",
    "base_pose_from_odometry",
    "base_pose_msg",
    "clearance_markers",
    "joint_positions_from_msg",
    "joint_state_msg",
    "obstacle_from_marker",
    "obstacle_markers",
    "odometry_msg",
    "path_msg",
    "pose_from_msg",
    "pose_msg",
    "seconds_to_stamp",
    "stamp_to_seconds",
    "transform_msgs",
    "twist_msg",
    "velocity_from_twist_msg",
]

#: A quaternion whose norm is within this of 1 is normalised; beyond it the message is rejected.
QUATERNION_TOLERANCE = 1e-3


class InputError(ValueError):
    """An input message cannot be used; the text says why."""


def stamp_to_seconds(stamp: Time) -> float:
    """A ROS time stamp in seconds."""
    return float(stamp.sec) + 1e-9 * float(stamp.nanosec)


def seconds_to_stamp(t: float) -> Time:
    """Seconds as a ROS time stamp (nanoseconds rounded, never 1e9)."""
    sec = math.floor(t)
    nanosec = round((t - sec) * 1e9)
    if nanosec >= 1_000_000_000:
        sec, nanosec = sec + 1, nanosec - 1_000_000_000
    return Time(sec=int(sec), nanosec=nanosec)


def pose_from_msg(msg: PoseStamped) -> np.ndarray:
    """Unit dual quaternion (8,) of a PoseStamped; NaN, zero or far-from-unit quaternions raise."""
    p, o = msg.pose.position, msg.pose.orientation
    position = np.array([p.x, p.y, p.z])
    orientation = np.array([o.w, o.x, o.y, o.z])
    try:
        return dq.dual_quaternion_from_pose(position, orientation, tol=QUATERNION_TOLERANCE)
    except dq.DualQuaternionError as exc:
        raise InputError(str(exc)) from exc


def base_pose_from_msg(msg: PoseStamped) -> np.ndarray:
    """``[x, y, phi]`` of a planar base pose; the heading is the rotation about z (REP 103)."""
    x = tuple(pose_from_msg(msg).tolist())
    # Planar base: the rotation must be (nearly) about z.  A tilted tracker pose is rejected.
    if abs(x[1]) > 0.05 or abs(x[2]) > 0.05:
        raise InputError(f"base pose is not planar (rotation quaternion "
                         f"{[round(v, 3) for v in x[:4]]})")
    px, py, _ = dq.translation_t(x)
    return np.array([px, py, 2.0 * math.atan2(x[3], x[0])])


def pose_msg(x: np.ndarray, stamp: Time, frame_id: str) -> PoseStamped:
    """PoseStamped of a unit dual quaternion (the shortest sign: w >= 0)."""
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    _set_pose(msg.pose.position, msg.pose.orientation, x)
    return msg


def _set_pose(position, orientation, x: np.ndarray) -> None:
    """Fill a message's position (or translation) and orientation (or rotation) from ``x``,
    the shortest sign (w >= 0)."""
    xs = dq.shortest_t(tuple(np.asarray(x, dtype=float).tolist()))
    position.x, position.y, position.z = dq.translation_t(xs)
    orientation.w, orientation.x, orientation.y, orientation.z = xs[:4]


def base_pose_msg(q_base: np.ndarray, stamp: Time, frame_id: str) -> PoseStamped:
    """The base pose ``[x, y, phi]`` (m, m, rad) as a PoseStamped in ``frame_id``."""
    msg = PoseStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.pose.position.x, msg.pose.position.y = float(q_base[0]), float(q_base[1])
    msg.pose.orientation.w = math.cos(0.5 * q_base[2])
    msg.pose.orientation.z = math.sin(0.5 * q_base[2])
    return msg


#: Odometry covariances (6x6, row-major, x y z roll pitch yaw): the kinematic robot's pose and
#: twist are exact, but a consumer (robot_localization, Nav2) needs them set, not zero; these
#: are a wheel-odometry-like 1 mm / 1 mrad, with the planar base's z, roll and pitch fixed.
ODOM_POSE_COVARIANCE = tuple(float(v) for v in np.diag([1e-6, 1e-6, 1e-9, 1e-9, 1e-9, 1e-6]
                                                       ).ravel())
ODOM_TWIST_COVARIANCE = ODOM_POSE_COVARIANCE


def odometry_msg(q_base: np.ndarray, v: float, w: float, stamp: Time, frame_id: str = "odom",
                 child_frame_id: str = "base_link") -> Odometry:
    """nav_msgs/Odometry of a planar base: pose in ``frame_id``, twist in the body frame
    (``child_frame_id``, REP 105), covariances set."""
    msg = Odometry()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.child_frame_id = child_frame_id
    msg.pose.pose = base_pose_msg(q_base, stamp, frame_id).pose
    msg.pose.covariance = ODOM_POSE_COVARIANCE
    msg.twist.twist.linear.x, msg.twist.twist.angular.z = float(v), float(w)
    msg.twist.covariance = ODOM_TWIST_COVARIANCE
    return msg


def transform_msgs(transforms: Sequence[tuple[str, str, np.ndarray]], stamp: Time
                   ) -> list[TransformStamped]:
    """geometry_msgs/TransformStamped of ``(parent, child, unit dual quaternion)`` triples
    (:mod:`whole_body_control.model.tf_tree`), for a tf2_msgs/TFMessage."""
    out = []
    for parent, child, x in transforms:
        msg = TransformStamped()
        msg.header.stamp = stamp
        msg.header.frame_id = parent
        msg.child_frame_id = child
        _set_pose(msg.transform.translation, msg.transform.rotation, x)
        out.append(msg)
    return out


def base_pose_from_odometry(msg: Odometry) -> np.ndarray:
    """``[x, y, phi]`` of an Odometry message's pose (checked like :func:`base_pose_from_msg`)."""
    pose = PoseStamped()
    pose.header = msg.header
    pose.pose = msg.pose.pose
    return base_pose_from_msg(pose)


def joint_positions_from_msg(msg: JointState, names: Sequence[str]) -> np.ndarray:
    """Positions of ``names`` (in that order) from a JointState in any order; others ignored."""
    if len(msg.position) != len(msg.name):
        raise InputError(f"joint_states has {len(msg.name)} names but {len(msg.position)} "
                         f"positions")
    k = len(names)
    if list(msg.name[:k]) == list(names):
        q = np.array(msg.position[:k], dtype=float)  # the usual order: no lookup
    else:
        index = {n: i for i, n in enumerate(msg.name)}
        missing = [n for n in names if n not in index]
        if missing:
            raise InputError(f"joint_states is missing {', '.join(missing)}")
        q = np.array([msg.position[index[n]] for n in names], dtype=float)
    if not np.isfinite(q).all():
        raise InputError(f"joint_states has non-finite positions: {q}")
    return q


def joint_state_msg(names: Sequence[str], positions: np.ndarray, velocities: np.ndarray,
                    stamp: Time) -> JointState:
    """Arm joint positions (rad) and velocities (rad/s) as a JointState."""
    msg = JointState()
    msg.header.stamp = stamp
    msg.name = list(names)
    msg.position = _doubles(positions)
    msg.velocity = _doubles(velocities)
    return msg


def array_msg(values: np.ndarray, labels: Sequence[str] | None = None) -> Float64MultiArray:
    """Float64MultiArray of ``values``; ``labels`` name the entries in the layout (for plots)."""
    msg = Float64MultiArray()
    msg.data = _doubles(values)
    if labels is not None:
        msg.layout.dim = [MultiArrayDimension(label=",".join(labels), size=len(values),
                                              stride=len(values))]
    return msg


def _doubles(values: np.ndarray | Sequence[float]) -> array.array:
    """A float64[] field value: rosidl takes an ``array('d')`` as is, while a list is checked
    value by value (the larger part of a message's cost at 1 kHz)."""
    return array.array("d", np.asarray(values, dtype=float).tolist())


def velocity_from_twist_msg(msg: TwistStamped) -> tuple[np.ndarray, np.ndarray]:
    """``(linear, angular)`` (3,, 3,) of a TwistStamped; non-finite values raise."""
    lin, ang = msg.twist.linear, msg.twist.angular
    linear, angular = np.array([lin.x, lin.y, lin.z]), np.array([ang.x, ang.y, ang.z])
    if not (np.isfinite(linear).all() and np.isfinite(angular).all()):
        raise InputError(f"non-finite twist: linear {linear}, angular {angular}")
    return linear, angular


def twist_msg(linear: np.ndarray, angular: np.ndarray, stamp: Time,
              frame_id: str) -> TwistStamped:
    """A linear (m/s) and angular (rad/s) velocity as a TwistStamped in ``frame_id``."""
    msg = TwistStamped()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    msg.twist.linear.x, msg.twist.linear.y, msg.twist.linear.z = (float(v) for v in linear)
    msg.twist.angular.x, msg.twist.angular.y, msg.twist.angular.z = (float(v) for v in angular)
    return msg


def path_msg(poses: Sequence[np.ndarray] | np.ndarray, stamp: Time, frame_id: str) -> Path:
    """nav_msgs/Path through unit dual quaternions (8,) or planar base poses ``[x, y, phi]``."""
    msg = Path()
    msg.header.stamp = stamp
    msg.header.frame_id = frame_id
    out = []
    for x in poses:
        if len(x) == 3:
            stamped = base_pose_msg(np.asarray(x), stamp, frame_id)
        else:
            stamped = pose_msg(np.asarray(x), stamp, frame_id)
        out.append(stamped)
    msg.poses = out
    return msg


#: Marker types that are obstacles, by the obstacle type they give.
_OBSTACLE_MARKERS = {Marker.SPHERE: "sphere", Marker.CYLINDER: "cylinder", Marker.CUBE: "box"}
#: Relative difference of a sphere's or cylinder's scales taken as equal.
_ROUND = 1e-6


def obstacle_from_marker(msg: Marker) -> dict:
    """The obstacle a SPHERE, CYLINDER or CUBE marker (action ADD) shows, as a scenario's
    ``obstacles:`` entry: a sphere (equal scales: the diameter), a vertical cylinder (equal x
    and y scales; taken from the floor to the ceiling, its height ignored) or a box (its
    scales, the yaw of its orientation).  InputError for any other marker, a tilted cylinder or
    box, an ellipsoid, a scale that is not positive, a pose that is not finite."""
    kind = _OBSTACLE_MARKERS.get(msg.type)
    if kind is None:
        raise InputError(f"marker type {msg.type} is not an obstacle (SPHERE {Marker.SPHERE}, "
                         f"CYLINDER {Marker.CYLINDER} or CUBE {Marker.CUBE})")
    p, o, sc = msg.pose.position, msg.pose.orientation, msg.scale
    centre = [p.x, p.y, p.z]
    scale = [sc.x, sc.y, sc.z]
    if not np.all(np.isfinite(scale)) or min(scale) <= 0.0:
        raise InputError(f"scale must be finite and > 0 in x, y and z, got {scale}")
    orientation = [o.w, o.x, o.y, o.z]
    if kind == "sphere" and not any(orientation):  # a sphere's orientation says nothing
        orientation = [1.0, 0.0, 0.0, 0.0]
    try:  # finite, and a unit quaternion (normalised), as every pose the node takes
        quat = dq.rotation(dq.dual_quaternion_from_pose(
            np.array(centre), np.array(orientation), tol=QUATERNION_TOLERANCE))
    except dq.DualQuaternionError as exc:
        raise InputError(str(exc)) from exc
    if kind == "sphere":
        if max(scale) - min(scale) > _ROUND * max(scale):
            raise InputError(f"a SPHERE obstacle needs equal scales (its diameter), got {scale}")
        return {"type": "sphere", "center": centre, "radius": 0.5 * scale[0]}
    # The rotation's z axis must stay vertical: only a yaw.
    tilt = float(np.hypot(quat[1], quat[2]))
    if tilt > QUATERNION_TOLERANCE:
        raise InputError(f"a {kind} obstacle may only turn about the vertical (a yaw); its "
                         f"orientation {quat.round(4).tolist()} tilts it")
    yaw = 2.0 * math.atan2(quat[3], quat[0])
    if kind == "cylinder":
        if abs(scale[0] - scale[1]) > _ROUND * max(scale[:2]):
            raise InputError(f"a CYLINDER obstacle needs equal x and y scales (its diameter), "
                             f"got {scale}")
        return {"type": "cylinder", "center": centre[:2], "radius": 0.5 * scale[0]}
    return {"type": "box", "center": centre, "size": scale, "yaw": yaw}


def _set_orientation(orientation, r: np.ndarray) -> None:
    orientation.w, orientation.x, orientation.y, orientation.z = map(float, r)


def obstacle_markers(rows: np.ndarray, stamp: Time, frame_id: str, ns: str = "obstacles"
                     ) -> list[Marker]:
    """Markers that show obstacle rows (:func:`~whole_body_control.model.collision.
    obstacle_rows`) in RViz and Foxglove: spheres, cylinders (2 m tall, from the floor), boxes
    and planes (a thin square of 2 m, centred on the plane's point)."""
    out = []
    for i, row in enumerate(rows):
        m = Marker()
        m.header.stamp = stamp
        m.header.frame_id = frame_id
        m.ns, m.id, m.action = ns, i, Marker.ADD
        m.color = ColorRGBA(r=0.85, g=0.3, b=0.2, a=0.5)
        m.pose.orientation.w = 1.0
        kind = int(row[0])
        if kind == SPHERE:
            m.type = Marker.SPHERE
            m.pose.position.x, m.pose.position.y, m.pose.position.z = map(float, row[1:4])
            m.scale.x = m.scale.y = m.scale.z = 2.0 * float(row[4])
        elif kind == CYLINDER:
            m.type = Marker.CYLINDER
            m.pose.position.x, m.pose.position.y, m.pose.position.z = (
                float(row[1]), float(row[2]), 1.0)
            m.scale.x = m.scale.y = 2.0 * float(row[3])
            m.scale.z = 2.0
        elif kind == BOX:
            m.type = Marker.CUBE
            m.pose.position.x, m.pose.position.y, m.pose.position.z = map(float, row[1:4])
            m.scale.x, m.scale.y, m.scale.z = (2.0 * float(v) for v in row[4:7])
            _set_orientation(m.pose.orientation,
                             dq.rotation_quaternion(float(row[7]), np.array([0.0, 0.0, 1.0])))
        else:
            assert kind == PLANE
            m.type = Marker.CUBE
            m.pose.position.x, m.pose.position.y, m.pose.position.z = map(float, row[1:4])
            # The square's thin side along the normal: the rotation of z onto it (about x
            # for a normal straight down, where the cross product vanishes).
            n = np.asarray(row[4:7], dtype=float)
            axis = np.cross([0.0, 0.0, 1.0], n)
            sin = float(np.linalg.norm(axis))
            if sin > 1e-12 or n[2] < 0.0:
                _set_orientation(m.pose.orientation, dq.rotation_quaternion(
                    math.atan2(sin, float(n[2])), axis if sin > 1e-12 else np.array([1.0, 0, 0])))
            m.scale.x, m.scale.y, m.scale.z = 2.0, 2.0, 0.005
            m.color.a = 0.2
        out.append(m)
    return out


def clearance_markers(pairs: Sequence[tuple[int, np.ndarray, np.ndarray, float]],
                      safety_distance: float, stamp: Time, frame_id: str) -> list[Marker]:
    """What the robot keeps clear of, for RViz and Foxglove: one LINE_LIST from each part's
    closest point to the obstacle's (:func:`~whole_body_control.model.collision.
    closest_points`), red within ``safety_distance``, orange within twice it, green beyond;
    replaces what was shown (DELETEALL first)."""
    m = Marker()
    m.header.stamp = stamp
    m.header.frame_id = frame_id
    m.ns, m.id, m.action, m.type = "clearance", 0, Marker.ADD, Marker.LINE_LIST
    m.pose.orientation.w = 1.0
    m.scale.x = 0.005
    for _part, on_robot, on_obstacle, d in pairs:
        color = (ColorRGBA(r=0.9, g=0.1, b=0.1, a=1.0) if d < safety_distance else
                 ColorRGBA(r=1.0, g=0.6, b=0.0, a=1.0) if d < 2.0 * safety_distance else
                 ColorRGBA(r=0.2, g=0.7, b=0.2, a=1.0))
        for point in (on_robot, on_obstacle):
            m.points.append(Point(x=float(point[0]), y=float(point[1]), z=float(point[2])))
            m.colors.append(color)
    return [Marker(action=Marker.DELETEALL), *([m] if pairs else [])]
