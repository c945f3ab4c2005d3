"""Base paths a differential drive can drive: turn in place, drive straight, turn in place
(step 2 of :func:`~whole_body_control.planning.plan.plan_whole_body`).

Time-optimal paths of a differential drive with bounded wheel speeds consist of exactly such
spins and straight lines (Balkcom and Mason, IJRR 2002), and every piece is feasible: the wheels
never need a lateral velocity.
"""

from __future__ import annotations

import heapq
import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from whole_body_control.model.base import wrap_angle
from whole_body_control.model.collision import CYLINDER, PLANE, SPHERE, segment_distance_t

__all__ = ["MIN_DRIVE", "MIN_TURN", "BasePiece", "base_pieces", "detour"]

#: Below this base displacement (m) no drive is planned: the arm takes up the rest.
MIN_DRIVE = 0.01
#: Below this rotation (rad) no turn is planned.
MIN_TURN = 1e-3


@dataclass(frozen=True)
class BasePiece:
    """One piece of a base path: ``kind`` ``"turn"`` (``amount`` rad, in place) or ``"drive"``
    (``amount`` m along the heading, negative backwards), from base pose ``start`` [x, y, phi]."""

    kind: str
    amount: float
    start: tuple[float, float, float]


def base_pieces(start: npt.ArrayLike, goal: npt.ArrayLike, *,
                max_reverse: float = math.inf,
                via: Sequence[tuple[float, float]] = ()) -> list[BasePiece]:
    """Turn, drive straight, turn from ``start`` to ``goal`` (base poses ``[x, y, phi]``),
    through the points ``via`` ``(x, y)`` on the way if given (a detour, :func:`detour`: turn
    and drive to each, then to the goal).

    The drive goes forwards or backwards, whichever needs less turning in all; a displacement
    under :data:`MIN_DRIVE` is left to the arm (one turn only), turns under :data:`MIN_TURN` are
    left out.
    """
    pieces: list[BasePiece] = []
    if via:
        x, y, phi = (float(v) for v in np.asarray(start, dtype=float)[:3])
        for wx, wy in via:
            turn = wrap_angle(math.atan2(wy - y, wx - x) - phi)
            if abs(turn) >= MIN_TURN:
                pieces.append(BasePiece("turn", turn, (x, y, phi)))
                phi += turn
            pieces.append(BasePiece("drive", math.hypot(wx - x, wy - y), (x, y, phi)))
            x, y = wx, wy
        return pieces + base_pieces((x, y, phi), goal, max_reverse=max_reverse)
    x0, y0, phi0 = (float(v) for v in np.asarray(start, dtype=float)[:3])
    xg, yg, phig = (float(v) for v in np.asarray(goal, dtype=float)[:3])
    dx, dy = xg - x0, yg - y0
    dist = math.hypot(dx, dy)
    if dist < MIN_DRIVE:
        turn = wrap_angle(phig - phi0)
        if abs(turn) >= MIN_TURN:
            pieces.append(BasePiece("turn", turn, (x0, y0, phi0)))
        return pieces
    bearing = math.atan2(dy, dx)
    forward = (wrap_angle(bearing - phi0), dist, wrap_angle(phig - bearing))
    backward = (wrap_angle(bearing + math.pi - phi0), -dist, wrap_angle(phig - bearing - math.pi))
    candidates = [forward] if dist > max_reverse else [forward, backward]
    turn1, drive, turn2 = min(candidates, key=lambda p: abs(p[0]) + abs(p[2]))
    phi = phi0
    if abs(turn1) >= MIN_TURN:
        pieces.append(BasePiece("turn", turn1, (x0, y0, phi)))
        phi += turn1
    pieces.append(BasePiece("drive", drive, (x0, y0, phi)))
    if abs(turn2) >= MIN_TURN:
        pieces.append(BasePiece("turn", turn2, (xg, yg, phi)))
    return pieces


def detour(start: npt.ArrayLike, goal: npt.ArrayLike, obstacles: np.ndarray,
           clearance: float, base_radius: float, base_height: float
           ) -> list[tuple[float, float]]:
    """Points to drive through from base pose ``start`` to ``goal`` so that the base keeps
    ``clearance`` from ``obstacles`` (:func:`~whole_body_control.model.collision.obstacle_rows`)
    on the way: none where the straight drive does; else, for the first obstacle the drive
    comes too close to, the shorter of the two ways around it (a point beside it on either
    side of the drive, as far out as its footprint and the clearance need) whose legs are both
    clear; else, where other obstacles block both (a row of pillars, shelves side by side), the
    shortest way through points around all of them (:func:`_way_around`).  Planes (walls) are
    not driven around, nor obstacles the base passes under or over.  An empty list where no
    way around is found: the straight drive, which the QP solve then stops at the obstacle.
    """
    a = np.array([*np.asarray(start, dtype=float)[:2], 0.5 * base_height])
    b = np.array([*np.asarray(goal, dtype=float)[:2], 0.5 * base_height])
    blocking = _blocking(a, b, obstacles, clearance + base_radius)
    if blocking is None:
        return []
    row = obstacles[blocking]
    centre, extent = _footprint(row)
    along = (b - a)[:2]
    length = float(np.linalg.norm(along))
    if length < MIN_DRIVE:
        return []
    side = np.array([-along[1], along[0]]) / length
    reach = extent + base_radius + clearance + _DETOUR_SLACK
    best: list[tuple[float, float]] = []
    best_length = math.inf
    # The legs cut the corner at the point: further out until both are clear.
    for scale in _DETOUR_SCALES:
        for sign in (1.0, -1.0):
            w = np.array([*(centre + sign * scale * reach * side), 0.5 * base_height])
            if (_blocking(a, w, obstacles, clearance + base_radius) is None
                    and _blocking(w, b, obstacles, clearance + base_radius) is None):
                total = float(np.linalg.norm(w - a) + np.linalg.norm(b - w))
                if total < best_length:
                    best, best_length = [(float(w[0]), float(w[1]))], total
        if best:
            break
    return best or _way_around(a, b, obstacles, clearance + base_radius)


def _way_around(a: np.ndarray, b: np.ndarray, obstacles: np.ndarray, reach: float
                ) -> list[tuple[float, float]]:
    """The shortest clear way from ``a`` to ``b`` (points at the base's mid-height) through
    points around the obstacles: :data:`_AROUND_DIRECTIONS` points on a circle about each one's
    footprint, as far out as it and ``reach`` (the base's radius and the clearance) need and
    :data:`_AROUND_SCALES` times that, the clear ones; A* over the clear legs between them
    (each leg checked when the search first asks for it), every point :data:`_TURN_COST` m
    dearer for the turn it adds.  Its points, or none where no way is found."""
    nodes = [a, b, *_around_points(obstacles, reach, float(a[2]))]
    goal = nodes[1]
    best = {0: 0.0}
    came: dict[int, int] = {}
    done: set[int] = set()
    frontier = [(float(np.linalg.norm(goal - a)), 0)]
    while frontier:
        _, i = heapq.heappop(frontier)
        if i in done:
            continue
        if i == 1:
            way: list[tuple[float, float]] = []
            while came[i] != 0:
                i = came[i]
                way.append((float(nodes[i][0]), float(nodes[i][1])))
            return way[::-1]
        done.add(i)
        for j in range(1, len(nodes)):
            if j in done:
                continue
            cost = best[i] + float(np.linalg.norm(nodes[j] - nodes[i])) + (
                _TURN_COST if j != 1 else 0.0)
            if cost < best.get(j, math.inf) and _blocking(nodes[i], nodes[j], obstacles,
                                                          reach) is None:
                best[j], came[j] = cost, i
                heapq.heappush(frontier, (cost + float(np.linalg.norm(goal - nodes[j])), j))
    return []


def _around_points(obstacles: np.ndarray, reach: float, height: float) -> list[np.ndarray]:
    """:func:`_way_around`'s points about the obstacles (not planes) that keep ``reach``."""
    points = []
    for o in range(len(obstacles)):
        if int(obstacles[o, 0]) == PLANE:
            continue
        centre, extent = _footprint(obstacles[o])
        for scale in _AROUND_SCALES:
            radius = scale * (extent + reach + _DETOUR_SLACK)
            for k in range(_AROUND_DIRECTIONS):
                angle = 2.0 * math.pi * k / _AROUND_DIRECTIONS
                w = np.array([centre[0] + radius * math.cos(angle),
                              centre[1] + radius * math.sin(angle), height])
                if _blocking(w, w, obstacles, reach) is None:
                    points.append(w)
    return points


# m beyond what the clearance needs that a detour's point keeps (the base turns there), and
# how much further out it is tried where a leg cuts the corner.
_DETOUR_SLACK = 0.05
_DETOUR_SCALES = (1.0, 1.25, 1.5, 2.0, 3.0)
# The way around several obstacles (:func:`_way_around`): points on each one's circle, how far
# out, and what a point costs beyond its legs' length (m: the turn there takes the base time).
_AROUND_DIRECTIONS = 12
_AROUND_SCALES = (1.0, 1.5)
_TURN_COST = 0.3


def _footprint(row: np.ndarray) -> tuple[np.ndarray, float]:
    """An obstacle's centre on the floor and the radius of a circle around its footprint."""
    kind = int(row[0])
    if kind == CYLINDER:
        return row[1:3].copy(), float(row[3])
    if kind == SPHERE:
        return row[1:3].copy(), float(row[4])
    return row[1:3].copy(), float(math.hypot(row[4], row[5]))  # a box: its half diagonal


def _blocking(a: np.ndarray, b: np.ndarray, obstacles: np.ndarray, reach: float) -> int | None:
    """The first obstacle (not a plane) the segment ``a``-``b`` comes closer than ``reach`` to,
    or None."""
    for o in range(len(obstacles)):
        if int(obstacles[o, 0]) == PLANE:
            continue
        d, _, _ = segment_distance_t(a, b, obstacles[o])
        if d < reach:
            return o
    return None
