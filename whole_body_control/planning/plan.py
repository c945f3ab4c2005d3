"""A timed whole-body plan to rest, from rest or from the motion of the plan it takes over: the
IK's end configuration, the base's pieces and their Ruckig timing, sampled as references (pose,
body twist and its rate, configuration and feasible rates) one at a time or many at once."""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import Reference
from whole_body_control.control.qp import approach_limit_t
from whole_body_control.jit import jit
from whole_body_control.model.collision import distance_rows_t
from whole_body_control.model.whole_body import WholeBody, body_twist_t, whole_body_state_t
from whole_body_control.planning.base_paths import BasePiece, base_pieces, detour
from whole_body_control.planning.ik import OBSTACLE_MARGIN, IKResult, solve_ik
from whole_body_control.planning.timing import brake, plan_accelerations, profile

__all__ = ["PlanState", "PlanTiming", "WholeBodyPlan", "plan_from_ik", "plan_rows_t",
           "plan_whole_body", "warm_up"]

#: Step (s) of the central difference that gives the plan's twist rate.
RATE_STEP = 1e-4
#: Poses at most in a published plan path (:attr:`WholeBodyPlan.display_step`): a path
#: message costs about 20 us a pose to build, on the control thread.
DISPLAY_POSES = 40
#: Rates (m/s, rad/s, and per second) below this count as rest when a plan takes over.
REST = 1e-9
#: s between the samples at which a plan among obstacles is checked for clearance (at the
#: plan's speeds, 0.05 s moves a part by 2 cm at most)
CLEARANCE_STEP = 0.05
#: Times the arm's motion or a drive among obstacles is made slower at most (each try rechecks
#: the plan), and how much slower in all at most (the QP's approach limit can ask for any
#: factor where a part ends near the safety distance).
SLOWER_TRIES = 3
SLOWEST = 4.0


@dataclass(frozen=True)
class PlanState:
    """Where a plan is at a time (:meth:`WholeBodyPlan.state`), for a new plan to start from:
    configuration ``q`` (3 + n,), feasible rates ``u`` = ``[v, w, arm rates]`` (2 + n,) and
    their rates of change ``u_dot`` (2 + n,).  The base either turns or drives (``v`` or ``w``
    is zero), as every plan's base does."""

    q: np.ndarray
    u: np.ndarray
    u_dot: np.ndarray


@dataclass(frozen=True)
class PlanTiming:
    """What a plan among obstacles chose after checking its samples (:class:`WholeBodyPlan`):
    the arm's timing (``together``, ``after``, ``before``), the least duration its profile was
    asked for (s), and the top speed of each base piece timed from rest (m/s or rad/s).  A plan
    given them is timed as they say, unchecked: the planning worker checks, and the node's
    control thread rebuilds the plan from its answer in a fraction of a millisecond.  ``via``:
    the points the base drives through around obstacles (:func:`~whole_body_control.planning.
    base_paths.detour`, tens of milliseconds among several), None to find them again."""

    arm: str
    arm_minimum: float
    speeds: tuple[float, ...]
    via: tuple[tuple[float, float], ...] | None = None


class WholeBodyPlan:
    """A timed whole-body reference from ``q_start`` to rest at ``q_goal``.

    ``q_start`` is a configuration at rest, or a :class:`PlanState`: the motion of the plan this
    one takes over (a new goal while moving).  Then the plan starts at that speed: the arm's
    timing starts from the joints' rates and accelerations, and a base that drives or turns
    goes on into the new plan's first piece when that continues the same motion (a drive ahead
    that drives on), else brakes to rest along it first (as soon as the plan's limits allow)
    and plans on from where it stopped.  The reference is continuous in pose, twist and rate.

    :meth:`sample` gives the configuration, its holonomic rates and the feasible rates
    ``[v, w, theta_dot]`` at a time ``s`` (seconds from the plan's start); the base moves only as
    a differential drive can (turns in place and straight drives), so every sample is feasible.
    """

    def __init__(self, model: WholeBody, q_start: np.ndarray | PlanState, q_goal: np.ndarray,
                 config: ControllerConfig, obstacles: np.ndarray | None = None,
                 timing: PlanTiming | None = None) -> None:
        self.model = model
        start = q_start if isinstance(q_start, PlanState) else None
        self.q_start = np.array(q_start if start is None else start.q, dtype=float)
        self.q_goal = np.array(q_goal, dtype=float)
        #: ``||vec8(1 - x~)||`` between the goal and where the plan ends
        #: (:func:`plan_whole_body`: the inverse kinematics' error; 0 for a given ``q_goal``)
        self.ik_error = 0.0
        #: the robot's least distance to an obstacle where the plan ends (m; inf: none)
        self.ik_clearance = math.inf
        #: the inverse kinematics' error without the obstacles (as ``ik_error`` without any)
        self.ik_free_error = 0.0
        c = config
        lin_acc, ang_acc, joint_acc = plan_accelerations(model, c)
        limits = {"drive": (c.plan_linear_speed, lin_acc, lin_acc / c.plan_jerk_time),
                  "turn": (c.plan_angular_speed, ang_acc, ang_acc / c.plan_jerk_time)}
        # A base under way (a plan taken over) brakes along its motion, or drives on into the
        # first piece; the pieces are planned from where it would stop.
        under_way = _base_motion(start)
        begin = self.q_start.copy()
        if under_way is not None:
            kind, sign, speed, accel = under_way
            stop = brake(speed, accel, *limits[kind])
            braking = float(stop.at_time(stop.duration)[0][0])
            x, y, phi = (float(v) for v in self.q_start[:3])
            begin[:3] = ((x + sign * braking * math.cos(phi), y + sign * braking * math.sin(phi),
                          phi) if kind == "drive" else (x, y, phi + sign * braking))
        #: Points the base drives through around obstacles (:func:`~whole_body_control.
        #: planning.base_paths.detour`), none without them.
        self.via = _via(model, begin, self.q_goal, c, obstacles, timing)
        self.pieces = base_pieces(begin[:3], self.q_goal[:3],
                                  max_reverse=c.plan_max_reverse, via=self.via)
        self._timed = []
        t = 0.0
        if under_way is not None:
            here = (float(self.q_start[0]), float(self.q_start[1]), float(self.q_start[2]))
            first = self.pieces[0] if self.pieces else None
            if first is not None and first.kind == kind and math.copysign(
                    1.0, first.amount) == sign:
                # The same motion goes on: one piece, timed from the speed it has.
                self.pieces[0] = BasePiece(kind, sign * (braking + abs(first.amount)), here)
                traj = profile(abs(self.pieces[0].amount), *limits[kind], velocity=speed,
                               start_acceleration=accel)
            else:
                self.pieces.insert(0, BasePiece(kind, sign * braking, here))
                traj = stop
            self._timed.append((0.0, self.pieces[0], traj))
            t = traj.duration
        # The heading the pieces end at (the goal's, up to whole turns): continuous in time.
        phi_end = float(self.q_start[2])
        for piece in self.pieces:
            phi_end = piece.start[2] + (piece.amount if piece.kind == "turn" else 0.0)
        self.q_goal[2] = phi_end
        among = obstacles is not None and len(obstacles) > 0
        rest = self.pieces[len(self._timed):]
        given = timing is not None and len(timing.speeds) == len(rest)
        speeds: list[float] = []
        for i, piece in enumerate(rest):
            top, acc, jerk = limits[piece.kind]
            speed = timing.speeds[i] if given and timing is not None else top
            traj = profile(abs(piece.amount), speed, acc, jerk)
            checked = among and piece.kind == "drive" and not given
            for _ in range(SLOWER_TRIES if checked else 0):
                # a drive that nears an obstacle faster than the QP lets the base: slower
                assert obstacles is not None
                slower = _drive_slowdown(model, self.q_start, piece, traj, obstacles, c)
                if slower <= 1.0 or speed <= top / SLOWEST:
                    break
                speed = max(speed / (slower * 1.1), top / SLOWEST)
                traj = profile(abs(piece.amount), speed, acc, jerk)
            speeds.append(speed)
            self._timed.append((t, piece, traj))
            t += traj.duration
        # When each piece starts, and when the last ends (the pieces follow each other).
        self._starts = [t0 for t0, _, _ in self._timed]
        self._base_end = t
        n = model.n_arm
        arm_jerk = joint_acc / c.plan_jerk_time

        def arm(minimum: float) -> Any:
            return profile(0.0, c.plan_joint_speed, joint_acc, arm_jerk,
                           minimum_duration=minimum, n=n, start=self.q_start[3:],
                           goal=self.q_goal[3:],
                           velocity=None if start is None else start.u[2:],
                           start_acceleration=None if start is None else start.u_dot[2:])

        self._arm_minimum = t
        self._arm = arm(t)
        #: When the arm's motion starts and the base's (s from the plan's start): the arm
        #: moves with the base (``together``, both 0), or, where that swings it into an
        #: obstacle, after the base has arrived or before it sets off (:attr:`arm_timing`).
        self._arm_offset = self._base_offset = 0.0
        self.arm_timing = "together"
        self._paths: dict[tuple[str, float], np.ndarray] = {}
        #: The least distance of any robot part to an obstacle along the plan (m; inf: none
        #: within the QP's ``obstacle_influence``, or not checked: a plan given its timing).
        self.clearance = math.inf
        if given and timing is not None:
            self._arm_minimum = timing.arm_minimum
            self._arm = arm(timing.arm_minimum)
            self._place_arm(timing.arm)
        elif obstacles is not None and among and start is None:
            self._time_the_arm(obstacles, arm, c)
        #: What the plan chose among obstacles (the planning worker sends it to the node).
        self.timing = PlanTiming(self.arm_timing, self._arm_minimum, tuple(speeds),
                                 tuple(self.via))
        #: Seconds from the plan's start to rest at ``q_goal``.
        self.duration = max(self._base_offset + t, self._arm_offset + self._arm.duration)

    def _time_the_arm(self, obstacles: np.ndarray, arm: Callable[[float], Any],
                      c: ControllerConfig) -> None:
        """Time the arm's motion among ``obstacles`` (``arm(minimum)``: its profile lasting at
        least ``minimum`` s).

        With the base's (the plan's way without obstacles) where that keeps every part the
        safety distance and half the margin clear; else, on its own, after the base has arrived
        or before it sets off: the first of them that is clear, or the one that comes least
        close.  Then slower where it would approach an obstacle faster than the QP lets it
        (``obstacle_gain`` times the distance beyond the safety distance): a plan the QP holds
        back is a plan the laws leave, near the obstacle.
        """
        need = c.safety_distance + 0.5 * OBSTACLE_MARGIN
        self.clearance, _ = self._check(obstacles, c)
        if self.clearance < need:
            together = (self._arm, self._arm_minimum)
            alone = arm(0.0)  # time-optimal, rest to rest
            best = ("together", self.clearance)
            for timing in ("after", "before"):
                self._arm, self._arm_minimum = alone, 0.0
                self._place_arm(timing)
                least, _ = self._check(obstacles, c)
                if least > best[1]:
                    best = (timing, least)
                if least >= need:
                    break
            if best[0] == "together":
                self._arm, self._arm_minimum = together
            else:
                self._arm, self._arm_minimum = alone, 0.0
            self._place_arm(best[0])
            self.clearance = best[1]
        longest = SLOWEST * self._arm.duration
        for _ in range(SLOWER_TRIES):
            _, slower = self._check(obstacles, c)
            if slower <= 1.0 or self._arm.duration >= longest:
                break
            self._arm_minimum = min(self._arm.duration * slower * 1.1, longest)
            self._arm = arm(self._arm_minimum)
            self._place_arm(self.arm_timing)
            self.clearance, _ = self._check(obstacles, c)

    def _place_arm(self, timing: str) -> None:
        """The arm's motion ``timing``: with the base, after it, or before it."""
        self.arm_timing = timing
        self._arm_offset = self._base_end if timing == "after" else 0.0
        self._base_offset = self._arm.duration if timing == "before" else 0.0

    def _check(self, obstacles: np.ndarray, c: ControllerConfig) -> tuple[float, float]:
        """Along the plan as timed now, sampled every :data:`CLEARANCE_STEP` s: the least
        distance of any robot part to ``obstacles`` (m; inf: none in range), and by how much the
        arm's motion would have to be slower for no part to approach an obstacle faster than
        the QP's ``obstacle_gain (d - d_safe)`` (1: it need not; the base's own approach is
        the drives' to keep, :func:`_drive_slowdown`)."""
        end = max(self._base_offset + self._base_end, self._arm_offset + self._arm.duration)
        times = np.append(np.arange(0.0, end, CLEARANCE_STEP), end)
        kin, col = self.model.kinematics, self.model.collision
        least, slower = math.inf, 1.0
        q, q_dot, _ = self.samples(times)
        for k in range(len(times)):
            d, J, _, _ = distance_rows_t(q[k], kin, col, obstacles, c.obstacle_influence)
            if not len(d):
                continue
            least = min(least, float(d.min()))
            base = J[:, :3] @ q_dot[k, :3]
            arm_rate = J[:, 3:] @ q_dot[k, 3:]
            allowed = approach_limit_t(d, c.obstacle_gain, c.safety_distance)
            room = allowed + base
            # where the base's own motion takes more than half of what the QP allows, a slower
            # arm cannot help: that is the drive's
            towards = (arm_rate < 0.0) & (room > 0.5 * allowed)
            if towards.any():
                slower = max(slower, float(np.max(-arm_rate[towards] / room[towards])))
        return least, slower

    def sample(self, s: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """``(q, q_dot, u)`` at ``s`` seconds: configuration (3 + n,), holonomic rates (3 + n,)
        and feasible rates ``[v, w, theta_dot]`` (2 + n,)."""
        q, q_dot, u = self.samples(np.array([float(s)]))
        return q[0], q_dot[0], u[0]

    def samples(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """:meth:`sample` at each of ``times`` (K,): arrays (K, 3 + n), (K, 3 + n), (K, 2 + n)."""
        times = np.asarray(times, dtype=float)
        K = len(times)
        # x, y, phi, v, w, then the holonomic x_dot, y_dot (libm's cos and sin, as one sample
        # at a time: numpy's vectorised ones may round differently on long arrays)
        base = np.zeros((K, 7))
        base[:, :3] = self.q_start[:3]
        for i, s in enumerate((times - self._base_offset).tolist()):
            under_way = self._under_way(s)
            if under_way is None:
                if self._timed and s >= self._base_end:
                    base[i, :3] = self.q_goal[:3]
                continue
            t0, piece, traj = under_way
            pos, vel, _ = traj.at_time(min(s - t0, traj.duration))
            sign = math.copysign(1.0, piece.amount)
            px, py, pphi = piece.start
            if piece.kind == "turn":
                base[i, :5] = px, py, pphi + sign * pos[0], 0.0, sign * vel[0]
            else:
                d, v = sign * pos[0], sign * vel[0]
                c, sn = math.cos(pphi), math.sin(pphi)
                base[i] = px + d * c, py + d * sn, pphi, v, 0.0, v * c, v * sn
        arm_traj, arm_end = self._arm, self._arm.duration
        arm = [arm_traj.at_time(min(max(s, 0.0), arm_end))[:2]
               for s in (times - self._arm_offset).tolist()]
        pos = np.array([p for p, _ in arm]).reshape(K, -1)
        vel = np.array([v for _, v in arm]).reshape(K, -1)
        q = np.column_stack((base[:, :3], pos))
        q_dot = np.column_stack((base[:, 5:], base[:, 4], vel))
        u = np.column_stack((base[:, 3:5], vel))
        return q, q_dot, u

    def _under_way(self, s: float) -> tuple | None:
        """``(start, piece, trajectory)`` of the base piece under way at ``s`` (the last one
        started), None before the first and from the end of the last."""
        if not self._timed or s < self._starts[0] or s >= self._base_end:
            return None
        return self._timed[bisect_right(self._starts, s) - 1]

    def state(self, s: float) -> PlanState:
        """Where the plan is at ``s`` seconds (a plan that takes over starts from it)."""
        q, _, u = self.sample(s)
        u_dot = np.zeros_like(u)
        under_way = self._under_way(s - self._base_offset)
        if under_way is not None:
            t0, piece, traj = under_way
            accel = traj.at_time(min(s - self._base_offset - t0, traj.duration))[2][0]
            u_dot[0 if piece.kind == "drive" else 1] = math.copysign(1.0, piece.amount) * accel
        s_arm = s - self._arm_offset
        if 0.0 <= s_arm < self._arm.duration:
            u_dot[2:] = self._arm.at_time(s_arm)[2]
        return PlanState(q, u, u_dot)

    def reference(self, s: float) -> Reference:
        """The reference at ``s`` seconds: pose, body twist and its rate, ``q_ref``, ``u_ref``."""
        if s >= self.duration:
            q = self.sample(s)[0]
            return Reference(self.model.fkm(q), q_ref=q, u_ref=np.zeros(self.model.dof - 1),
                             final=False)
        x, twist, rate, q, u = self.references(np.array([float(s)]))
        return Reference(x[0], twist[0], rate[0], q_ref=q[0], u_ref=u[0], final=False)

    def references(self, times: np.ndarray) -> tuple[np.ndarray, ...]:
        """:meth:`reference` at each of ``times`` (K,), all before the plan's end, as arrays:
        ``(x (K, 8), twist (K, 8), twist_rate (K, 8), q_ref (K, 3 + n), u_ref (K, 2 + n))``.

        The twist rate is a central difference of the body twist (one-sided at the start).
        """
        times = np.asarray(times, dtype=float)
        h = RATE_STEP
        q, q_dot, u = self.samples(times)
        q_hi, q_dot_hi, _ = self.samples(times + h)
        q_lo, q_dot_lo, _ = self.samples(np.maximum(times - h, 0.0))
        x, twist, rate = plan_rows_t(q, q_dot, q_hi, q_dot_hi, q_lo, q_dot_lo,
                                     h + np.minimum(h, times), self.model.kinematics)
        return x, twist, rate, q, u

    @property
    def display_step(self) -> float:
        """s between the poses of a published path: 0.05, longer for a plan that would need
        more than :data:`DISPLAY_POSES` of them."""
        return max(0.05, self.duration / (DISPLAY_POSES - 1))

    def keep_paths(self, paths: dict[tuple[str, float], np.ndarray]) -> None:
        """Paths computed elsewhere (the planner's worker process), by ``(kind, step)``."""
        self._paths.update(paths)

    def base_path(self, step: float = 0.05) -> np.ndarray:
        """Base poses ``[x, y, phi]`` (k, 3) every ``step`` seconds, for display."""
        return self._path("base", step)

    def end_effector_path(self, step: float = 0.05) -> np.ndarray:
        """End-effector poses (k, 8) every ``step`` seconds, for display."""
        return self._path("end_effector", step)

    def _path(self, kind: str, step: float) -> np.ndarray:
        # Computed once, vectorised (a node publishes them, the runner records them).
        key = (kind, step)
        if key not in self._paths:
            times = np.append(np.arange(0.0, self.duration, step), self.duration)
            q = self.samples(times)[0]
            self._paths[key] = (q[:, :3] if kind == "base"
                                else np.array([self.model.fkm(row) for row in q]))
        return self._paths[key]


@jit
def plan_rows_t(q: np.ndarray, q_dot: np.ndarray, q_hi: np.ndarray, q_dot_hi: np.ndarray,
                q_lo: np.ndarray, q_dot_lo: np.ndarray, span: np.ndarray, kin: tuple
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A plan's poses, body twists and twist rates (K, 8) from its samples: configurations and
    rates at the times (``q``, ``q_dot``), a step later and earlier (``_hi``, ``_lo``); ``span``
    (K,) the time between those two; the model's :attr:`~WholeBody.kinematics`."""
    K = q.shape[0]
    x_out, twist, rate = np.empty((K, 8)), np.empty((K, 8)), np.empty((K, 8))
    for i in range(K):
        x, Xi = whole_body_state_t(q[i], kin)
        x_hi, Xi_hi = whole_body_state_t(q_hi[i], kin)
        x_lo, Xi_lo = whole_body_state_t(q_lo[i], kin)
        for j in range(8):
            x_out[i, j] = x[j]
        twist[i] = body_twist_t(x, Xi, q_dot[i])
        rate[i] = (body_twist_t(x_hi, Xi_hi, q_dot_hi[i])
                   - body_twist_t(x_lo, Xi_lo, q_dot_lo[i])) / span[i]
    return x_out, twist, rate


def _via(model: WholeBody, begin: np.ndarray, q_goal: np.ndarray, c: ControllerConfig,
         obstacles: np.ndarray | None, timing: PlanTiming | None) -> list[tuple[float, float]]:
    """:attr:`WholeBodyPlan.via`: the timing's, else a detour from ``begin`` to ``q_goal``
    around ``obstacles`` (none without them)."""
    if timing is not None and timing.via is not None:
        return list(timing.via)
    if obstacles is None or not len(obstacles):
        return []
    col = model.config.collision
    # Half the margin the plan's end keeps: a drive to an end at the margin's edge counts as
    # clear.
    return detour(begin, q_goal, obstacles, c.safety_distance + 0.5 * OBSTACLE_MARGIN,
                  col.base_radius, col.base_height)


def _drive_slowdown(model: WholeBody, q: np.ndarray, piece: BasePiece, traj: Any,
                    obstacles: np.ndarray, c: ControllerConfig) -> float:
    """By how much the drive ``piece`` timed by ``traj`` would have to be slower for the base
    to approach no obstacle faster than the QP's ``obstacle_gain (d - d_safe)`` (1: it need
    not); sampled every :data:`CLEARANCE_STEP` s, the arm as in ``q``."""
    sign = math.copysign(1.0, piece.amount)
    px, py, phi = piece.start
    cos, sin = math.cos(phi), math.sin(phi)
    at = np.array(q, dtype=float)
    at[2] = phi
    slower = 1.0
    for s in [*np.arange(0.0, traj.duration, CLEARANCE_STEP).tolist(), traj.duration]:
        pos, vel, _ = traj.at_time(s)
        d_along, v = sign * pos[0], sign * vel[0]
        at[0], at[1] = px + d_along * cos, py + d_along * sin
        d, J, part, _ = distance_rows_t(at, model.kinematics, model.collision, obstacles,
                                        c.obstacle_influence)
        for k in range(len(d)):
            if part[k] != 0:
                continue
            rate = v * (J[k, 0] * cos + J[k, 1] * sin)
            room = approach_limit_t(d[k], c.obstacle_gain, c.safety_distance)
            if rate < 0.0 and room > 0.0:
                slower = max(slower, -rate / room)
    return slower


def plan_whole_body(model: WholeBody, q_start: np.ndarray | PlanState, x_goal: np.ndarray,
                    config: ControllerConfig, posture: Sequence[float] | None = None,
                    obstacles: np.ndarray | None = None) -> WholeBodyPlan:
    """The plan from ``q_start`` (at rest, or a :class:`PlanState` it takes over) to a
    configuration that reaches ``x_goal`` (module doc), clear of ``obstacles`` by the safety
    distance and :data:`~whole_body_control.planning.ik.OBSTACLE_MARGIN` where it can be."""
    q = q_start.q if isinstance(q_start, PlanState) else q_start
    return plan_from_ik(model, q_start, solve_ik(
        model, x_goal, q[3:] if posture is None else posture, obstacles=obstacles,
        clearance=config.safety_distance + OBSTACLE_MARGIN), config, obstacles)


def plan_from_ik(model: WholeBody, q_start: np.ndarray | PlanState, ik: IKResult,
                 config: ControllerConfig, obstacles: np.ndarray | None = None,
                 timing: PlanTiming | None = None) -> WholeBodyPlan:
    """The plan from ``q_start`` (at rest, or a :class:`PlanState` it takes over) to the
    inverse kinematics' configuration ``ik`` (its timing: a tenth of a millisecond; the inverse
    kinematics is the plan's cost), its base driving around ``obstacles``; checked along its
    samples among them (tens of milliseconds) unless ``timing`` says how it was timed."""
    plan = WholeBodyPlan(model, q_start, ik.q, config, obstacles, timing)
    plan.ik_error = ik.error
    plan.ik_clearance = ik.clearance
    plan.ik_free_error = ik.error if math.isnan(ik.free_error) else ik.free_error
    return plan


def _base_motion(start: PlanState | None) -> tuple[str, float, float, float] | None:
    """The base's motion in ``start``: ``(kind, sign, speed, acceleration)`` -- a drive or a
    turn, its direction, and its speed and acceleration along it -- or None at rest."""
    if start is None:
        return None
    for kind, i in (("drive", 0), ("turn", 1)):
        rate, accel = float(start.u[i]), float(start.u_dot[i])
        if abs(rate) > REST or abs(accel) > REST:
            sign = math.copysign(1.0, rate if abs(rate) > REST else accel)
            return kind, sign, sign * rate, sign * accel
    return None


def warm_up(model: WholeBody, config: ControllerConfig) -> None:
    """Plan once, and once from a plan's motion, and estimate a goal's twist (imports scipy
    and Ruckig, compiles or loads kernels) so that a node's first goals do not stall a tick."""
    q = model.rest_configuration()
    plan = plan_whole_body(model, q, model.fkm(q + 0.1), config)
    plan.reference(0.1)
    # and a plan that takes over from a moving one (its braking piece), as a new goal does
    plan_from_ik(model, plan.state(0.5 * plan.duration), IKResult(
        plan.q_goal, 0.0, math.inf, math.nan), config).reference(0.0)
    # and a goal's twist estimate, whose log kernel the first goal after another loaded from
    # numba's cache in a tick (2.6 ms; compiled, after an install, seconds)
    from whole_body_control.planning.motions import GoalTwistEstimator

    estimator = GoalTwistEstimator()
    for k in range(3):
        estimator.update(model.fkm(q + 0.01 * k), 0.1 * k)
