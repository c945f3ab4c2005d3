"""Obstacles, the robot's collision model, and the distances between them with their Jacobians.

Obstacles (scenario ``obstacles:``, docs/constraints.md):

* ``sphere``: ``center [x, y, z]``, ``radius``;
* ``cylinder``: vertical, floor to ceiling: ``center [x, y]``, ``radius`` (pillars, legs);
* ``box``: ``center [x, y, z]``, ``size [sx, sy, sz]``, ``yaw`` (rad, about the vertical);
* ``plane``: ``point [x, y, z]``, ``normal [nx, ny, nz]``; the free side is along the normal
  (floor, walls, a table's top).

Any of them may move: ``velocity [vx, vy, vz]`` (m/s, world; default still) translates it
(:func:`obstacles_at` moves the rows to a time), and the QP's inequality counts the distance's
rate from the obstacle's own motion (``rate`` of :func:`distance_rows_t`: ``-n . v``).

The robot (``robot.collision.*``): the base is a vertical segment from the floor to
``base_height`` with radius ``base_radius`` (a capsule around the cylinder the parameters name:
exact against walls and pillars, rounded over its top); the arm's links are capsules between
consecutive joint frames (from the arm's first joint frame to the tool point), each of its own
radius (``link_radii``: given, or from a URDF's collision geometry, else ``link_radius``); the
tool is a sphere of ``tool_radius`` at the end effector.

A distance ``d`` between a robot part and an obstacle is signed (negative: they overlap).  Its
Jacobian follows from the closest point ``p`` on the part's segment, at its parameter ``t``
held fixed (the minimum's envelope): ``d_dot = n . p_dot`` with ``n`` the gradient of the
obstacle's distance at ``p`` and ``p_dot = J_p(t) q_dot``, ``J_p(t)`` interpolating the two
frames' point Jacobians.  A frame's point Jacobian is its spatial twist Jacobian's columns
applied to the point (``w x p + m``), for the base and the joints before it.

Compiled kernels (numba); ``test_collision.py`` checks them against finite differences.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any

import numpy as np

from whole_body_control.jit import jit
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.base import base_fkm_t
from whole_body_control.model.chain import joint_step_t
from whole_body_control.model.whole_body import joint_twist_t

__all__ = ["BOX", "CYLINDER", "FINITE_CYLINDER", "FLOOR_ROW", "OBSTACLE_KINDS", "PLANE", "ROW",
           "SPHERE", "VELOCITY",
           "ObstacleError", "arm_part_t", "closest_points", "distance_rows_t", "obstacle_entries",
           "obstacle_rows", "obstacles_at",
           "point_distance_t", "robot_points_t", "segment_distance_t", "self_rows_t"]

#: The obstacle types, in the order of the kernels' kind codes.
OBSTACLE_KINDS = ("sphere", "cylinder", "box", "plane")
SPHERE, CYLINDER, BOX, PLANE = range(4)
#: A vertical cylinder from ``z0`` up by ``height`` (``[kind, x, y, z0, radius, height]``): the
#: base, for the arm's distances to it (:func:`self_rows_t`); not a scenario's type.
FINITE_CYLINDER = 4
#: The floor, the plane z = 0 (``robot.collision.floor``).
FLOOR_ROW = np.array([PLANE, 0.0, 0.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0])
#: One obstacle as the kernels take it: ``[kind, a0 .. a6, vx, vy, vz]`` (the module doc's
#: numbers in order, then its velocity).
ROW = 11
#: Where a row's velocity is.
VELOCITY = slice(8, 11)
# The golden section's steps for a segment against a box (the distance is convex along it).
_GOLDEN_STEPS = 48
_INVPHI = (math.sqrt(5.0) - 1.0) / 2.0


class ObstacleError(ValueError):
    """An obstacle's entry is malformed (the message names it and what is allowed)."""


def _vec(where: str, key: str, value: Any, n: int) -> list[float]:
    try:
        out = [float(v) for v in value]
    except (TypeError, ValueError):
        out = []
    if len(out) != n or not all(math.isfinite(v) for v in out):
        raise ObstacleError(f"{where}: {key} must be {n} finite numbers, got {value!r}")
    return out


def _positive(where: str, key: str, value: Any) -> float:
    try:
        v = float(value)
    except (TypeError, ValueError):
        v = math.nan
    if not (math.isfinite(v) and v > 0.0):
        raise ObstacleError(f"{where}: {key} must be a number > 0, got {value!r}")
    return v


def obstacle_rows(entries: Sequence[Mapping[str, Any]], where: str = "obstacles"
                  ) -> np.ndarray:
    """The obstacles of a scenario's ``obstacles:`` list as the kernels take them, (k, 8).

    ObstacleError naming the entry and what it allows for anything else."""
    keys = {"sphere": {"center", "radius"}, "cylinder": {"center", "radius"},
            "box": {"center", "size", "yaw"}, "plane": {"point", "normal"}}
    rows = np.zeros((len(entries), ROW))
    for i, e in enumerate(entries):
        at = f"{where}[{i}]"
        if not isinstance(e, Mapping) or e.get("type") not in OBSTACLE_KINDS:
            got = e.get("type") if isinstance(e, Mapping) else e
            raise ObstacleError(f"{at}: type must be one of {', '.join(OBSTACLE_KINDS)}, "
                                f"got {got!r}")
        kind = str(e["type"])
        extra = set(e) - keys[kind] - {"type", "label", "velocity"}
        if extra:
            raise ObstacleError(f"{at}: unknown key(s) {', '.join(sorted(extra))} for a {kind} "
                                f"(allowed: {', '.join(sorted(keys[kind]))}, velocity, label)")
        missing = keys[kind] - set(e) - {"yaw"}
        if missing:
            raise ObstacleError(f"{at}: a {kind} needs {', '.join(sorted(missing))}")
        row = rows[i]
        row[0] = OBSTACLE_KINDS.index(kind)
        if kind == "sphere":
            row[1:4] = _vec(at, "center", e["center"], 3)
            row[4] = _positive(at, "radius", e["radius"])
        elif kind == "cylinder":
            row[1:3] = _vec(at, "center", e["center"], 2)
            row[3] = _positive(at, "radius", e["radius"])
        elif kind == "box":
            row[1:4] = _vec(at, "center", e["center"], 3)
            row[4:7] = [0.5 * _positive(at, "size", s) for s in _vec(at, "size", e["size"], 3)]
            row[7] = _vec(at, "yaw", [e.get("yaw", 0.0)], 1)[0]
        else:
            row[1:4] = _vec(at, "point", e["point"], 3)
            normal = np.array(_vec(at, "normal", e["normal"], 3))
            norm = float(np.linalg.norm(normal))
            if norm < 1e-9:
                raise ObstacleError(f"{at}: normal must not be zero")
            row[4:7] = normal / norm
        if "velocity" in e:
            row[VELOCITY] = _vec(at, "velocity", e["velocity"], 3)
    return rows


def obstacle_entries(rows: np.ndarray) -> list[dict[str, Any]]:
    """The scenario entries of obstacle rows (:func:`obstacle_rows` of them gives the rows
    back; labels are not kept)."""
    out: list[dict[str, Any]] = []
    for row in np.asarray(rows, dtype=float):
        kind = OBSTACLE_KINDS[int(row[0])]
        r = [float(v) for v in row]
        if kind == "sphere":
            e: dict[str, Any] = {"center": r[1:4], "radius": r[4]}
        elif kind == "cylinder":
            e = {"center": r[1:3], "radius": r[3]}
        elif kind == "box":
            e = {"center": r[1:4], "size": [2.0 * v for v in r[4:7]], "yaw": r[7]}
        else:
            e = {"point": r[1:4], "normal": r[4:7]}
        if any(r[8:11]):
            e["velocity"] = r[8:11]
        out.append({"type": kind, **e})
    return out


def obstacles_at(rows: np.ndarray, dt: float) -> np.ndarray:
    """``rows`` moved along their velocities for ``dt`` s (the same array when none moves)."""
    if not len(rows) or not np.any(rows[:, VELOCITY]):
        return rows
    out = rows.copy()
    v = rows[:, VELOCITY]
    cylinder = rows[:, 0] == CYLINDER  # a vertical line: its centre is [x, y]
    out[:, 1:4] += dt * v
    out[cylinder, 3] = rows[cylinder, 3]  # its radius, not a z
    return out


@jit
def _finite_cylinder_distance_t(p: np.ndarray, row: np.ndarray) -> tuple[float, np.ndarray]:
    """:func:`point_distance_t` for a :data:`FINITE_CYLINDER`: a box in (radial, vertical),
    its radial extent the radius, its vertical half height about its middle."""
    n = np.zeros(3)
    vx, vy = p[0] - row[1], p[1] - row[2]
    rho = math.hypot(vx, vy)
    ex, ey = (vx / rho, vy / rho) if rho > 0.0 else (1.0, 0.0)
    half = 0.5 * row[5]
    dz = p[2] - (row[3] + half)
    qr, qz = rho - row[4], abs(dz) - half
    sz = 1.0 if dz >= 0.0 else -1.0
    if qr > 0.0 or qz > 0.0:
        a, b = max(qr, 0.0), max(qz, 0.0)
        d = math.hypot(a, b)
        n[0], n[1], n[2] = a * ex / d, a * ey / d, b * sz / d
        return d, n
    if qr > qz:
        n[0], n[1] = ex, ey
        return qr, n
    n[2] = sz
    return qz, n


@jit
def point_distance_t(p: np.ndarray, row: np.ndarray) -> tuple[float, np.ndarray]:
    """``(d, n)``: the signed distance from point ``p`` (3,) to obstacle ``row`` and its
    gradient (a unit vector; where it is not defined, one of the directions that attain it)."""
    kind = int(row[0])
    n = np.zeros(3)
    if kind == SPHERE:
        v = p - row[1:4]
        r = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
        if r > 0.0:
            n[:] = v / r
        else:
            n[2] = 1.0
        return r - row[4], n
    if kind == CYLINDER:
        vx, vy = p[0] - row[1], p[1] - row[2]
        r = math.hypot(vx, vy)
        if r > 0.0:
            n[0], n[1] = vx / r, vy / r
        else:
            n[0] = 1.0
        return r - row[3], n
    if kind == PLANE:
        n[:] = row[4:7]
        return (p[0] - row[1]) * n[0] + (p[1] - row[2]) * n[1] + (p[2] - row[3]) * n[2], n
    if kind == FINITE_CYLINDER:
        return _finite_cylinder_distance_t(p, row)
    # box: in its frame (yaw about the vertical through its centre)
    c, s = math.cos(row[7]), math.sin(row[7])
    lx, ly, lz, qx, qy, qz = _box_local_t(p[0], p[1], p[2], row, c, s)
    local, q = (lx, ly, lz), (qx, qy, qz)
    d = _box_value_t(qx, qy, qz)
    g = np.zeros(3)
    if qx > 0.0 or qy > 0.0 or qz > 0.0:
        for i in range(3):
            if q[i] > 0.0:
                g[i] = math.copysign(q[i], local[i]) / d
    else:
        i = 0 if qx >= qy and qx >= qz else (1 if qy >= qz else 2)  # the first largest
        g[i] = 1.0 if local[i] >= 0.0 else -1.0
    n[0], n[1], n[2] = c * g[0] - s * g[1], s * g[0] + c * g[1], g[2]
    return d, n


@jit
def _box_local_t(px: float, py: float, pz: float, row: np.ndarray, c: float, s: float
                 ) -> tuple[float, float, float, float, float, float]:
    """Point ``p`` in box ``row``'s frame (``c``, ``s``: its yaw's cosine and sine) and how far
    each coordinate lies beyond the box's half size (negative inside)."""
    dx, dy, dz = px - row[1], py - row[2], pz - row[3]
    lx, ly = c * dx + s * dy, -s * dx + c * dy
    return lx, ly, dz, abs(lx) - row[4], abs(ly) - row[5], abs(dz) - row[6]


@jit
def _box_value_t(qx: float, qy: float, qz: float) -> float:
    """The signed distance to a box of a point ``q`` beyond its half size
    (:func:`_box_local_t`): the length of its positive part outside, its largest inside."""
    outside = 0.0
    for v in (qx, qy, qz):
        if v > 0.0:
            outside += v * v
    if outside > 0.0:
        return math.sqrt(outside)
    return max(qx, max(qy, qz))


@jit
def _along_t(a: np.ndarray, ab: np.ndarray, x: float, row: np.ndarray, c: float, s: float
             ) -> float:
    """The signed distance to obstacle ``row`` of the point ``a + x ab``; a box's allocates
    nothing (``c``, ``s``: its yaw's cosine and sine), for the golden section's many
    evaluations."""
    if int(row[0]) == BOX:
        return _box_value_t(*_box_local_t(a[0] + x * ab[0], a[1] + x * ab[1],
                                          a[2] + x * ab[2], row, c, s)[3:])
    return point_distance_t(a + x * ab, row)[0]


@jit
def segment_distance_t(a: np.ndarray, b: np.ndarray, row: np.ndarray
                       ) -> tuple[float, float, np.ndarray]:
    """``(d, t, n)``: the least signed distance from the segment ``a + t (b - a)``, t in [0, 1],
    to obstacle ``row``, where on the segment it is, and the gradient there."""
    kind = int(row[0])
    ab = b - a
    t = 0.0
    if kind == SPHERE or kind == CYLINDER:
        k = 3 if kind == SPHERE else 2
        den, num = 0.0, 0.0
        for i in range(k):
            den += ab[i] * ab[i]
            num += (row[1 + i] - a[i]) * ab[i]
        t = min(max(num / den, 0.0), 1.0) if den > 0.0 else 0.0
    elif kind == PLANE:
        slope = ab[0] * row[4] + ab[1] * row[5] + ab[2] * row[6]
        t = 1.0 if slope < 0.0 else 0.0
    else:
        c, s = (math.cos(row[7]), math.sin(row[7])) if kind == BOX else (1.0, 0.0)
        lo, hi = 0.0, 1.0
        x1, x2 = hi - _INVPHI * (hi - lo), lo + _INVPHI * (hi - lo)
        f1 = _along_t(a, ab, x1, row, c, s)
        f2 = _along_t(a, ab, x2, row, c, s)
        for _ in range(_GOLDEN_STEPS):
            if f1 <= f2:
                hi, x2, f2 = x2, x1, f1
                x1 = hi - _INVPHI * (hi - lo)
                f1 = _along_t(a, ab, x1, row, c, s)
            else:
                lo, x1, f1 = x1, x2, f2
                x2 = lo + _INVPHI * (hi - lo)
                f2 = _along_t(a, ab, x2, row, c, s)
        t = 0.5 * (lo + hi)
        # the ends, where the minimum of a convex function on [0, 1] often is
        for end in (0.0, 1.0):
            if _along_t(a, ab, end, row, c, s) <= _along_t(a, ab, t, row, c, s):
                t = end
    d, n = point_distance_t(a + t * ab, row)
    return d, t, n


@jit
def robot_points_t(q: np.ndarray, kin: tuple) -> tuple[np.ndarray, np.ndarray]:
    """``(P, JP)``: the arm's frame origins in the world, (n + 2, 3) -- its first joint frame,
    the frames after each joint, the tool point -- and their point Jacobians (n + 2, 3, 3 + n)
    in the holonomic coordinates ``q``.  ``kin``: :attr:`~whole_body_control.model.WholeBody.
    kinematics`."""
    x_b_0, x_n_e, joints = kin
    n = len(joints)
    dof = 3 + n
    P = np.zeros((n + 2, 3))
    JP = np.zeros((n + 2, 3, dof))
    W = np.zeros((3, dof))  # the twist columns so far: directions w and moments m
    M = np.zeros((3, dof))
    M[0, 0] = 1.0
    M[1, 1] = 1.0
    W[2, 2], M[0, 2], M[1, 2] = 1.0, q[1], -q[0]
    frame = dq.mult_t(base_fkm_t(q[0], q[1], q[2]), x_b_0)
    for k in range(n + 2):
        if k == n + 1:
            frame = dq.mult_t(frame, x_n_e)
        px, py, pz = dq.translation_t(frame)
        P[k, 0], P[k, 1], P[k, 2] = px, py, pz
        for c in range(3 + min(k, n)):
            JP[k, 0, c] = W[1, c] * pz - W[2, c] * py + M[0, c]
            JP[k, 1, c] = W[2, c] * px - W[0, c] * pz + M[1, c]
            JP[k, 2, c] = W[0, c] * py - W[1, c] * px + M[2, c]
        if k < n:
            joint = joints[k]
            c = 3 + k
            W[0, c], W[1, c], W[2, c], M[0, c], M[1, c], M[2, c] = joint_twist_t(frame, joint)
            frame = joint_step_t(frame, joint, q[3 + k])
    return P, JP


@jit
def arm_part_t(n_pts: int, j: int, collision: np.ndarray) -> tuple[int, int, float]:
    """``(i0, i1, radius)``: arm part ``j`` (1 .. n + 1: the link from point ``j - 1`` to point
    ``j`` of :func:`robot_points_t`'s ``n_pts`` points; n + 2: the tool, a sphere at the last)
    as the segment between two of them and its radius (``collision[3 + j]``, the tool's
    ``collision[3]``)."""
    i0 = j - 1 if j < n_pts else n_pts - 1
    i1 = i0 + 1 if j < n_pts else n_pts - 1
    return i0, i1, collision[3 + j] if j < n_pts else collision[3]


@jit
def _arm_part_distance_t(P: np.ndarray, JP: np.ndarray, j: int, row: np.ndarray,
                         collision: np.ndarray) -> tuple[float, np.ndarray, np.ndarray]:
    """``(d, n, g)``: arm part ``j`` (:func:`arm_part_t`) against obstacle ``row`` -- its
    signed distance (less the link's or the tool's radius), the gradient at the closest point,
    and that point's Jacobian along it (``n . J_p(t)``, (3 + n,))."""
    i0, i1, radius = arm_part_t(P.shape[0], j, collision)
    d, t, nrm = segment_distance_t(P[i0], P[i1], row)
    # nrm . ((1 - t) J_0 + t J_1), column by column (no temporaries: a tick has tens of these)
    g = np.empty(JP.shape[2])
    for c in range(JP.shape[2]):
        g[c] = (nrm[0] * ((1.0 - t) * JP[i0, 0, c] + t * JP[i1, 0, c])
                + nrm[1] * ((1.0 - t) * JP[i0, 1, c] + t * JP[i1, 1, c])
                + nrm[2] * ((1.0 - t) * JP[i0, 2, c] + t * JP[i1, 2, c]))
    return d - radius, nrm, g


@jit
def _base_distance_t(lo: np.ndarray, hi: np.ndarray, row: np.ndarray
                     ) -> tuple[float, np.ndarray]:
    """``(d, n)``: the signed distance from the base's axis, the vertical segment ``lo``-``hi``,
    to obstacle ``row``, and its gradient.  A box that spans part of the base's height is met
    sideways whatever the depth: its distance is the footprint's, in the horizontal plane (the
    segment's own would leave a base deep under a table through its top, a vertical gradient
    the base cannot follow, and the pair would be dropped as one the robot cannot change)."""
    if int(row[0]) == BOX and row[3] - row[6] < hi[2] and row[3] + row[6] > lo[2]:
        c, s = math.cos(row[7]), math.sin(row[7])
        dx, dy = lo[0] - row[1], lo[1] - row[2]
        local = (c * dx + s * dy, -s * dx + c * dy)
        qx, qy = abs(local[0]) - row[4], abs(local[1]) - row[5]
        g = np.zeros(3)
        if qx > 0.0 or qy > 0.0:
            ox, oy = max(qx, 0.0), max(qy, 0.0)
            d = math.hypot(ox, oy)
            g[0], g[1] = math.copysign(ox, local[0]) / d, math.copysign(oy, local[1]) / d
        elif qx >= qy:
            d = qx
            g[0] = 1.0 if local[0] >= 0.0 else -1.0
        else:
            d = qy
            g[1] = 1.0 if local[1] >= 0.0 else -1.0
        n = np.zeros(3)
        n[0], n[1] = c * g[0] - s * g[1], s * g[0] + c * g[1]
        return d, n
    d, _, n = segment_distance_t(lo, hi, row)
    return d, n


@jit
def distance_rows_t(q: np.ndarray, kin: tuple, collision: np.ndarray, obstacles: np.ndarray,
                    influence: float
                    ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """Every pair of robot part and obstacle closer than ``influence``: ``(d, J, part, rate)``,
    the signed distances (k,), their Jacobians (k, 3 + n) in the holonomic coordinates, the
    part (0: the base, 1 .. n + 1: the links from the arm's first joint frame, n + 2: the tool)
    and the distances' rates from the obstacles' own motion (k,; ``-n . v``, 0 for a still one).

    ``collision``: ``[base_radius, base_height, link_radius, tool_radius, r_1 .. r_n+1]``
    (:attr:`~whole_body_control.model.WholeBody.collision`: the capsules' radii last).  A pair
    whose distance the robot cannot change (its Jacobian is zero: the base against the floor)
    is left out.
    """
    P, JP = robot_points_t(q, kin)
    n_pts = P.shape[0]
    dof = q.shape[0]
    n_parts = n_pts + 1
    k_max = n_parts * obstacles.shape[0]
    D = np.empty(k_max)
    J = np.empty((k_max, dof))
    part = np.empty(k_max, dtype=np.int64)
    rate = np.empty(k_max)
    base_lo, base_hi = np.array([q[0], q[1], 0.0]), np.array([q[0], q[1], collision[1]])
    k = 0
    for o in range(obstacles.shape[0]):
        row = obstacles[o]
        for j in range(n_parts):
            if j == 0:
                d, nrm = _base_distance_t(base_lo, base_hi, row)
                d -= collision[0]
                g = np.zeros(dof)
                g[0], g[1] = nrm[0], nrm[1]
            else:
                d, nrm, g = _arm_part_distance_t(P, JP, j, row, collision)
            if d >= influence:
                continue
            if np.sqrt(np.sum(g * g)) < 1e-9:
                continue
            D[k] = d
            J[k] = g
            part[k] = j
            rate[k] = -(nrm[0] * row[8] + nrm[1] * row[9] + nrm[2] * row[10])
            k += 1
    return D[:k], J[:k], part[:k], rate[:k]


@jit
def self_rows_t(q: np.ndarray, kin: tuple, collision: np.ndarray, influence: float
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The arm against its own base: for every link but the first (from the mount, which
    stands in the base) and the tool, closer than ``influence`` to the base's cylinder
    (``base_radius``, ``base_height``, flat-topped): ``(d, J, part)`` as
    :func:`distance_rows_t`'s (the base moves with the arm, so the rate is their difference)."""
    P, JP = robot_points_t(q, kin)
    n_pts = P.shape[0]
    dof = q.shape[0]
    base = np.zeros(ROW)
    base[0], base[1], base[2], base[4], base[5] = (FINITE_CYLINDER, q[0], q[1], collision[0],
                                                   collision[1])
    D = np.empty(n_pts)
    J = np.empty((n_pts, dof))
    part = np.empty(n_pts, dtype=np.int64)
    k = 0
    for j in range(2, n_pts + 1):  # links 2 .. n + 1, then the tool (n + 2)
        d, nrm, g = _arm_part_distance_t(P, JP, j, base, collision)
        if d >= influence:
            continue
        g[0] -= nrm[0]  # the base's own point moves with x and y (its axis with neither angle)
        g[1] -= nrm[1]
        if np.sqrt(np.sum(g * g)) < 1e-9:
            continue
        D[k], J[k], part[k] = d, g, j
        k += 1
    return D[:k], J[:k], part[:k]


def closest_points(q: np.ndarray, kin: tuple, collision: np.ndarray, obstacles: np.ndarray,
                   influence: float) -> list[tuple[int, np.ndarray, np.ndarray, float]]:
    """What the robot keeps clear of, to show it (markers, animations; not a kernel): the pairs
    of :func:`distance_rows_t` -- every robot part and obstacle closer than ``influence`` whose
    distance the robot can change -- as ``(part, on_robot, on_obstacle, d)``: the part as
    numbered there, the closest points on the part's surface and on the obstacle's (each (3,),
    world), and their signed distance.

    The points follow from the segment's closest point ``p`` and the gradient ``n`` there:
    ``p - r n`` on a capsule of radius ``r``, ``p - (d + r) n`` on the obstacle (exact for
    spheres, cylinders, planes and a box seen from outside)."""
    q = np.asarray(q, dtype=float)
    P, JP = robot_points_t(q, kin)
    n_pts = P.shape[0]
    # (a, b, radius, the Jacobians of a and b: the base's is its x and y)
    base_J = np.zeros((3, q.shape[0]))
    base_J[0, 0] = base_J[1, 1] = 1.0
    segments = [(np.array([q[0], q[1], 0.0]), np.array([q[0], q[1], collision[1]]),
                 collision[0], base_J, base_J)]
    for j in range(1, n_pts + 1):
        i0, i1, radius = arm_part_t(n_pts, j, collision)
        segments.append((P[i0], P[i1], radius, JP[i0], JP[i1]))
    out = []
    for row in np.asarray(obstacles, dtype=float).reshape(-1, ROW):
        for part, (a, b, radius, Ja, Jb) in enumerate(segments):
            raw, t, nrm = segment_distance_t(a, b, row)
            d = raw - radius
            if d >= influence or np.linalg.norm(nrm @ ((1.0 - t) * Ja + t * Jb)) < 1e-9:
                continue  # too far, or one the robot cannot change (the base on the floor)
            p = a + t * (b - a)
            out.append((part, p - radius * nrm, p - raw * nrm, float(d)))
    return out
