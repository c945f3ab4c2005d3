"""Feasible whole-body references for the nonholonomic base (the thesis's open problem, ch. 6).

The thesis's laws regulate straight to the goal; their stability holds only while the generated
twist lies in the range of the whole-body Jacobian, which for a differential drive excludes
sideways motion.  Goals behind, beside or facing away from the robot are then reached slowly or
not at all (docs/reaching_and_tracking.md).  :func:`plan_whole_body` instead builds a timed
reference that the robot can follow exactly:

1. **Final configuration** by whole-body inverse kinematics (:func:`solve_ik`): the arm as close
   as it can stay to a comfortable posture (by default the start's, kept off the joint limits),
   the planar base wherever that puts it (scipy's bounded least squares).
2. **A base path a differential drive can drive**: turn in place, drive straight (forwards or
   backwards, whichever turns less), turn in place.  Time-optimal paths of a differential drive
   with bounded wheel speeds consist of exactly such spins and straight lines (Balkcom and Mason,
   IJRR 2002), and every piece is feasible: the wheels never need a lateral velocity.
3. **Timing** with Ruckig (jerk-limited, time-optimal, rest to rest): each base piece on its own,
   within the speed, acceleration and jerk limits of the configuration; the arm, all joints
   together, synchronised to the base's duration.

:class:`ReferenceGenerator` turns a goal into the reference of each tick: in ``direct`` mode the
goal itself (the thesis's regulation, bit for bit; also for a fixed base, where nothing is
nonholonomic); in ``planned`` mode the plan's pose, its body
twist and twist rate (for the laws' feed-forward), and its configuration and feasible rates (the
solver's null-space motion), then, once the plan has run out, the goal with the plan's final
configuration (plain regulation near the goal).  A moving goal (with a twist) is tracked
directly: its pose extrapolated along its twist.  No rclpy: the node, the pure runner and
``replay --verify`` use the same object, so they agree tick for tick.
"""

from __future__ import annotations

import math
from bisect import bisect_right
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from whole_body_control import dual_quaternion as dq
from whole_body_control.config import ControllerConfig
from whole_body_control.control.common import ZERO_TWIST, Reference
from whole_body_control.jit import jit
from whole_body_control.kinematics.whole_body import WholeBody, whole_body_state_t

__all__ = ["MOTIONS", "BasePiece", "GoalMotion", "GoalTwistEstimator", "IKResult",
           "ReferenceGenerator", "SampledMotion", "WholeBodyPlan", "base_pieces",
           "body_twist", "plan_accelerations", "plan_whole_body", "solve_ik", "warm_up"]

#: Fraction of each joint's range kept free at both ends by the inverse kinematics.
LIMIT_MARGIN = 0.05
#: Below this base displacement (m) no drive is planned: the arm takes up the rest.
MIN_DRIVE = 0.01
#: Below this rotation (rad) no turn is planned.
MIN_TURN = 1e-3
#: A fixed goal that moves less than this (||vec8(1 - x~)||, about 1 cm or 1 degree) keeps the
#: current plan: a ceiling tracker's noise does not make the controller replan every frame.
REPLAN_TOLERANCE = 0.01
#: Gauss-Newton steps that finish the inverse kinematics (the pull halves the distance to the
#: posture's solution each step: 40 steps leave 1e-12 of it).
_IK_ITERATIONS = 44
# Residual evaluations of each continuation stage's trust-region solve: 30 leave the result
# within 1e-10 rad of what 100 give on 180 seeded goals, in half the time (the Gauss-Newton
# steps after them finish the solve either way); 10 put one of those goals on another branch.
_IK_EVALUATIONS = 30
#: Step (s) of the central difference that gives the plan's twist rate.
_RATE_STEP = 1e-4


@dataclass(frozen=True)
class IKResult:
    """A configuration ``q`` (3 + n,) for a goal, and the pose error ``||vec8(1 - x~)||`` left."""

    q: np.ndarray
    error: float


def _base_for_arm(model: WholeBody, x_goal: np.ndarray, arm: np.ndarray) -> np.ndarray:
    """The planar base pose ``[x, y, phi]`` that puts the end effector nearest ``x_goal`` with
    the arm at ``arm``: the goal times the inverse of the arm's pose in the base frame,
    projected on the plane (its heading from the rotated x axis)."""
    x_b_e = model.fkm(np.concatenate((np.zeros(3), arm)))
    x_w_b = dq.mult(x_goal, dq.conj(x_b_e))
    p = dq.translation(x_w_b)
    r = dq.rotation(x_w_b)
    w, a, b, c = r
    heading = math.atan2(2.0 * (w * c + a * b), 1.0 - 2.0 * (b * b + c * c))
    return np.array([p[0], p[1], heading])


@jit
def _ik_residual_t(q: np.ndarray, weight: float, arm0: np.ndarray,
                   x_goal_conj: tuple[float, ...], x_b_m: tuple[float, ...],
                   x_n_e: tuple[float, ...], links: tuple[tuple[float, ...], ...],
                   theta: tuple[float, ...]) -> np.ndarray:
    """The IK's residual (6 + n,): the body log of ``x_goal* fkm(q)`` (rotation, translation)
    and ``weight`` times the arm's distance from the posture ``arm0``."""
    x, _ = whole_body_state_t(q, x_b_m, x_n_e, links, theta)
    y = dq.dq_log_body_t(dq.mult_t(x_goal_conj, x))
    n = q.shape[0] - 3
    r = np.empty(6 + n)
    r[0], r[1], r[2], r[3], r[4], r[5] = y[1], y[2], y[3], y[5], y[6], y[7]
    for j in range(n):
        r[6 + j] = weight * (q[3 + j] - arm0[j])
    return r


@jit
def _ik_jacobian_t(q: np.ndarray, weight: float, arm0: np.ndarray,
                   x_goal_conj: tuple[float, ...], x_b_m: tuple[float, ...],
                   x_n_e: tuple[float, ...], links: tuple[tuple[float, ...], ...],
                   theta: tuple[float, ...]) -> np.ndarray:
    """The Jacobian (6 + n, 3 + n) of :func:`_ik_residual_t` by forward differences, with
    scipy's step for them (``sqrt(eps) max(1, |q_j|)``)."""
    r = _ik_residual_t(q, weight, arm0, x_goal_conj, x_b_m, x_n_e, links, theta)
    J = np.empty((r.shape[0], q.shape[0]))
    h = math.sqrt(2.220446049250313e-16)
    for j in range(q.shape[0]):
        step = h * max(1.0, abs(q[j]))
        qj = q.copy()
        qj[j] += step
        step = qj[j] - q[j]  # the step actually taken
        J[:, j] = (_ik_residual_t(qj, weight, arm0, x_goal_conj, x_b_m, x_n_e, links, theta)
                   - r) / step
    return J


def solve_ik(model: WholeBody, x_goal: np.ndarray, posture: npt.ArrayLike, *,
             posture_weight: float = 0.05) -> IKResult:
    """A whole-body configuration for the end-effector pose ``x_goal`` (8,), the arm near
    ``posture`` (n,) and inside its limits less :data:`LIMIT_MARGIN`.

    Bounded least squares (scipy's trust-region reflective method) on the pose error plus
    ``posture_weight`` times the arm's distance from ``posture``, which picks among the
    2-dimensional family of solutions one near the posture; solved again with a weight ten and a
    hundred times lighter, each from the last solution, then finished by least-norm
    Gauss-Newton steps with the posture pulled in the null space (below), so the pose error goes
    to zero without leaving that branch.  The base starts where the posture puts the end
    effector on the goal (:func:`_base_for_arm`).
    """
    from scipy.optimize import least_squares

    margin = LIMIT_MARGIN * (model.q_max - model.q_min)
    lo = np.concatenate((np.full(3, -np.inf), model.q_min + margin))
    hi = np.concatenate((np.full(3, np.inf), model.q_max - margin))
    arm0 = np.clip(np.asarray(posture, dtype=float), lo[3:], hi[3:])
    x_goal_conj = tuple(dq.conj(x_goal).tolist())
    q = np.concatenate((_base_for_arm(model, x_goal, arm0), arm0))
    # Continuation: each solve starts from the last, with a lighter pull towards the posture,
    # so the pose error vanishes while the arm stays on the branch nearest the posture.
    constants = model.kinematic_constants()
    for weight in (posture_weight, 0.1 * posture_weight, 0.01 * posture_weight):
        args = (weight, arm0, x_goal_conj, *constants)
        # Only the gradient or the evaluation budget ends a solve (relative steps and costs
        # stall near a zero cost); the Gauss-Newton steps below finish it either way.
        q = least_squares(_ik_residual_t, q, jac=_ik_jacobian_t, bounds=(lo, hi),
                          method="trf", xtol=None, ftol=None, gtol=1e-15,
                          max_nfev=_IK_EVALUATIONS, args=args).x
    # Then Gauss-Newton steps of least norm on the pose error (the residual is half the body
    # twist of the error to first order), the posture pulled in the null space, joints at a
    # bound held there: a contraction onto the solution nearest the posture, so the result
    # depends continuously on the goal.  (The trust-region solves stop where rounding leaves
    # them, up to 1e-3 apart for the same pose written with the other sign; a solve on the pose
    # error alone would wander along the 2-dimensional family of solutions.)
    for i in range(_IK_ITERATIONS):
        r = _ik_residual_t(q, 0.0, arm0, x_goal_conj, *constants)[:6]  # the pose error
        free = (q > lo + 1e-12) & (q < hi - 1e-12)
        J = body_twist_jacobian(model, q)[:, free]
        J_pinv = np.linalg.pinv(J)
        pull = np.zeros(int(free.sum()))
        if i < _IK_ITERATIONS - 4:  # the last steps on the pose error alone
            pull = -0.5 * np.where(np.arange(len(q))[free] >= 3,
                                   q[free] - np.concatenate((np.zeros(3), arm0))[free], 0.0)
        step = -2.0 * J_pinv @ r + pull - J_pinv @ (J @ pull)
        q = q.copy()
        q[free] += step
        q = np.clip(q, lo, hi)
    return IKResult(q, dq.error_norm(dq.pose_error(model.fkm(q), x_goal)))


@dataclass(frozen=True)
class BasePiece:
    """One piece of a base path: ``kind`` ``"turn"`` (``amount`` rad, in place) or ``"drive"``
    (``amount`` m along the heading, negative backwards), from base pose ``start`` [x, y, phi]."""

    kind: str
    amount: float
    start: tuple[float, float, float]


def base_pieces(start: npt.ArrayLike, goal: npt.ArrayLike, *,
                max_reverse: float = math.inf) -> list[BasePiece]:
    """Turn, drive straight, turn from ``start`` to ``goal`` (base poses ``[x, y, phi]``).

    The drive goes forwards or backwards, whichever needs less turning in all; a displacement
    under :data:`MIN_DRIVE` is left to the arm (one turn only), turns under :data:`MIN_TURN` are
    left out.
    """
    x0, y0, phi0 = (float(v) for v in np.asarray(start, dtype=float)[:3])
    xg, yg, phig = (float(v) for v in np.asarray(goal, dtype=float)[:3])
    dx, dy = xg - x0, yg - y0
    dist = math.hypot(dx, dy)
    wrap = lambda a: math.remainder(a, math.tau)  # noqa: E731
    pieces: list[BasePiece] = []
    if dist < MIN_DRIVE:
        turn = wrap(phig - phi0)
        if abs(turn) >= MIN_TURN:
            pieces.append(BasePiece("turn", turn, (x0, y0, phi0)))
        return pieces
    bearing = math.atan2(dy, dx)
    forward = (wrap(bearing - phi0), dist, wrap(phig - bearing))
    backward = (wrap(bearing + math.pi - phi0), -dist, wrap(phig - bearing - math.pi))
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


def _profile(distance: float, speed: float, acceleration: float, jerk: float,
             minimum_duration: float = 0.0, n: int = 1, start=None, goal=None):
    """A Ruckig trajectory from rest to rest: one axis over ``distance``, or ``n`` axes from
    ``start`` to ``goal``, no shorter than ``minimum_duration`` (s)."""
    from ruckig import InputParameter, Result, Ruckig, Trajectory

    inp = InputParameter(n)
    inp.current_position = [0.0] * n if start is None else list(map(float, start))
    inp.target_position = [float(distance)] * n if goal is None else list(map(float, goal))
    inp.current_velocity = inp.current_acceleration = [0.0] * n
    inp.target_velocity = inp.target_acceleration = [0.0] * n
    inp.max_velocity, inp.max_acceleration, inp.max_jerk = [speed] * n, [acceleration] * n, \
        [jerk] * n
    if minimum_duration > 0.0:
        inp.minimum_duration = minimum_duration
    traj = Trajectory(n)
    result = Ruckig(n).calculate(inp, traj)
    if result not in (Result.Working, Result.Finished):
        raise ValueError(f"no time-optimal profile for this plan: {result}")
    return traj


#: Share of the robot's acceleration limits a plan may use; the rest is for the feedback.
PLAN_ACCELERATION_SHARE = 0.8


def plan_accelerations(model: WholeBody, config: ControllerConfig
                       ) -> tuple[float, float, float]:
    """``(linear m/s^2, angular rad/s^2, joint rad/s^2)`` a plan uses: the ``plan_*`` settings,
    capped (with ``limit_acceleration``) at :data:`PLAN_ACCELERATION_SHARE` of what the wheel
    and joint acceleration limits allow (a drive needs ``a / r`` of each wheel, a turn in place
    ``alpha b / r``)."""
    lin, ang, joint = (config.plan_linear_acceleration, config.plan_angular_acceleration,
                       config.plan_joint_acceleration)
    if config.limit_acceleration:
        base, share = model.config.base, PLAN_ACCELERATION_SHARE
        lin = min(lin, share * base.wheel_acceleration_max * base.wheel_radius)
        ang = min(ang, share * base.wheel_acceleration_max * base.wheel_radius
                  / base.half_wheel_separation)
        joint = min(joint, share * min(model.config.arm.joint_acceleration_max))
    return lin, ang, joint


class WholeBodyPlan:
    """A timed whole-body reference from rest at ``q_start`` to rest at ``q_goal``.

    :meth:`sample` gives the configuration, its holonomic rates and the feasible rates
    ``[v, w, theta_dot]`` at a time ``s`` (seconds from the plan's start); the base moves only as
    a differential drive can (turns in place and straight drives), so every sample is feasible.
    """

    def __init__(self, model: WholeBody, q_start: np.ndarray, q_goal: np.ndarray,
                 config: ControllerConfig) -> None:
        self.model = model
        self.q_start = np.array(q_start, dtype=float)
        self.q_goal = np.array(q_goal, dtype=float)
        c = config
        lin_acc, ang_acc, joint_acc = plan_accelerations(model, c)
        lin_jerk = lin_acc / c.plan_jerk_time
        ang_jerk = ang_acc / c.plan_jerk_time
        self.pieces = base_pieces(self.q_start[:3], self.q_goal[:3],
                                  max_reverse=c.plan_max_reverse)
        # The heading the pieces end at (the goal's, up to whole turns): continuous in time.
        phi_end = float(self.q_start[2])
        for piece in self.pieces:
            phi_end = piece.start[2] + (piece.amount if piece.kind == "turn" else 0.0)
        self.q_goal[2] = phi_end
        self._timed = []
        t = 0.0
        for piece in self.pieces:
            if piece.kind == "turn":
                traj = _profile(abs(piece.amount), c.plan_angular_speed, ang_acc, ang_jerk)
            else:
                traj = _profile(abs(piece.amount), c.plan_linear_speed, lin_acc, lin_jerk)
            self._timed.append((t, piece, traj))
            t += traj.duration
        n = model.n_arm
        arm_jerk = joint_acc / c.plan_jerk_time
        self._arm = _profile(0.0, c.plan_joint_speed, joint_acc, arm_jerk,
                             minimum_duration=t, n=n, start=self.q_start[3:],
                             goal=self.q_goal[3:])
        #: Seconds from the plan's start to rest at ``q_goal``.
        self.duration = max(t, self._arm.duration)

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
        starts = [t0 for t0, _, _ in self._timed]
        end = self._timed[-1][0] + self._timed[-1][2].duration if self._timed else 0.0
        for i, s in enumerate(times.tolist()):
            if not self._timed or s < starts[0]:
                continue
            if s >= end:
                base[i, :3] = self.q_goal[:3]
                continue
            # The piece under way: the last one started (pieces follow each other).
            t0, piece, traj = self._timed[bisect_right(starts, s) - 1]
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
        arm = [arm_traj.at_time(min(max(s, 0.0), arm_end))[:2] for s in times.tolist()]
        pos = np.array([p for p, _ in arm]).reshape(K, -1)
        vel = np.array([v for _, v in arm]).reshape(K, -1)
        q = np.column_stack((base[:, :3], pos))
        q_dot = np.column_stack((base[:, 5:], base[:, 4], vel))
        u = np.column_stack((base[:, 3:5], vel))
        return q, q_dot, u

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
        h = _RATE_STEP
        q, q_dot, u = self.samples(times)
        q_hi, q_dot_hi, _ = self.samples(times + h)
        q_lo, q_dot_lo, _ = self.samples(np.maximum(times - h, 0.0))
        x, twist, rate = plan_rows_t(q, q_dot, q_hi, q_dot_hi, q_lo, q_dot_lo,
                                     h + np.minimum(h, times), *self.model.kinematic_constants())
        return x, twist, rate, q, u

    def base_path(self, step: float = 0.05) -> np.ndarray:
        """Base poses ``[x, y, phi]`` (k, 3) every ``step`` seconds, for display."""
        times = np.append(np.arange(0.0, self.duration, step), self.duration)
        return np.array([self.sample(s)[0][:3] for s in times])

    def end_effector_path(self, step: float = 0.05) -> np.ndarray:
        """End-effector poses (k, 8) every ``step`` seconds, for display."""
        times = np.append(np.arange(0.0, self.duration, step), self.duration)
        return np.array([self.model.fkm(self.sample(s)[0]) for s in times])


def body_twist_jacobian(model: WholeBody, q: np.ndarray) -> np.ndarray:
    """``J_b`` (6, 3 + n): the end effector's body twist ``[w; v] = J_b q_dot`` at ``q``."""
    state = model.state(q)
    return dq.twist_adjoint_apply_t(dq.conj_t(state.x_t), state.Xi)


@jit
def body_twist_t(x: tuple[float, ...], Xi: np.ndarray, q_dot: np.ndarray) -> np.ndarray:
    """The end effector's body twist ``xi = 2 x* x_dot`` (8,) at pose ``x`` with spatial twist
    Jacobian ``Xi`` (:class:`WholeBodyState`) under rates ``q_dot``."""
    J = dq.twist_adjoint_apply_t(dq.conj_t(x), Xi)
    # A loop, not BLAS: its rounding does not depend on where q_dot sits in memory, so one
    # sample and a row of many give the same bits.
    w = np.zeros(6)
    for r in range(6):
        for k in range(J.shape[1]):
            w[r] += J[r, k] * q_dot[k]
    return np.array([0.0, w[0], w[1], w[2], 0.0, w[3], w[4], w[5]])


def body_twist(model: WholeBody, q: np.ndarray, q_dot: np.ndarray) -> np.ndarray:
    """The end effector's body twist ``xi = 2 x* x_dot`` (8,) at ``q`` under rates ``q_dot``."""
    state = model.state(q)
    return body_twist_t(state.x_t, state.Xi, np.asarray(q_dot, dtype=float))


@jit
def plan_rows_t(q: np.ndarray, q_dot: np.ndarray, q_hi: np.ndarray, q_dot_hi: np.ndarray,
                q_lo: np.ndarray, q_dot_lo: np.ndarray, span: np.ndarray,
                x_b_m: tuple[float, ...], x_n_e: tuple[float, ...],
                links: tuple[tuple[float, ...], ...], theta: tuple[float, ...]
                ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """A plan's poses, body twists and twist rates (K, 8) from its samples: configurations and
    rates at the times (``q``, ``q_dot``), a step later and earlier (``_hi``, ``_lo``); ``span``
    (K,) the time between those two; the model's :meth:`~WholeBody.kinematic_constants`."""
    K = q.shape[0]
    x_out, twist, rate = np.empty((K, 8)), np.empty((K, 8)), np.empty((K, 8))
    for i in range(K):
        x, Xi = whole_body_state_t(q[i], x_b_m, x_n_e, links, theta)
        x_hi, Xi_hi = whole_body_state_t(q_hi[i], x_b_m, x_n_e, links, theta)
        x_lo, Xi_lo = whole_body_state_t(q_lo[i], x_b_m, x_n_e, links, theta)
        for j in range(8):
            x_out[i, j] = x[j]
        twist[i] = body_twist_t(x, Xi, q_dot[i])
        rate[i] = (body_twist_t(x_hi, Xi_hi, q_dot_hi[i])
                   - body_twist_t(x_lo, Xi_lo, q_dot_lo[i])) / span[i]
    return x_out, twist, rate


def plan_whole_body(model: WholeBody, q_start: np.ndarray, x_goal: np.ndarray,
                    config: ControllerConfig, posture: Sequence[float] | None = None
                    ) -> WholeBodyPlan:
    """The plan from ``q_start`` to a configuration that reaches ``x_goal`` (module doc)."""
    ik = solve_ik(model, x_goal, q_start[3:] if posture is None else posture)
    return WholeBodyPlan(model, q_start, ik.q, config)


def warm_up(model: WholeBody, config: ControllerConfig) -> None:
    """Plan once (imports scipy and Ruckig, fills caches) so that a node's first plan does
    not stall its first tick."""
    q = np.concatenate((np.zeros(3), 0.5 * (model.q_min + model.q_max)))
    plan_whole_body(model, q, model.fkm(q + 0.1), config).reference(0.1)


class ReferenceGenerator:
    """Per-tick references for a goal: direct, planned, or a moving goal (module doc).

    ``set_goal`` whenever a goal arrives (a pose equal to the current goal changes nothing);
    ``reference(q, t)`` at each tick.  A new goal, or :meth:`reset` (after a halt: the robot
    stopped), makes the next tick plan from the configuration it is at.
    """

    def __init__(self, model: WholeBody, config: ControllerConfig) -> None:
        self.model = model
        self.config = config
        self.goal: np.ndarray | None = None
        #: The goal the current plan was made for.
        self.planned_goal: np.ndarray | None = None
        self.plan: WholeBodyPlan | None = None
        self._plan_start = 0.0
        self._replan = True
        self._static: Reference | None = None
        self._twist: np.ndarray | None = None
        self._goal_time = 0.0
        #: How many plans were made (a node reports it).
        self.plans = 0

    def reconfigure(self, config: ControllerConfig) -> None:
        """New settings; a change of reference mode or of the plan's limits plans anew."""
        if config != self.config:
            self._replan = True
        self.config = config

    def reset(self) -> None:
        """The robot stopped (halt): plan again from where it is at the next tick."""
        self._replan = True

    def set_goal(self, x_goal: np.ndarray, t: float, twist: np.ndarray | None = None) -> bool:
        """A goal pose (8,) valid at ``t`` (s), moving with body ``twist`` (8,) if given.

        Returns whether it is a new goal (a different pose, or a moving goal's new sample).
        """
        moving = twist is not None and bool(np.any(twist))
        if not moving and self._twist is None and self.goal is not None and dq.same_pose(
                x_goal, self.goal):
            return False
        x_goal = np.asarray(x_goal, dtype=float)
        if (not moving and self.plan is not None and not self._replan and self._twist is None
                and self.planned_goal is not None
                and dq.error_norm(dq.pose_error(x_goal, self.planned_goal)) < REPLAN_TOLERANCE):
            # A fixed goal that moved by less than a tracker's noise: keep the plan, regulate
            # to the new pose at its end (no replanning at the tracker's rate).
            self.goal = x_goal
            self._static = None
            return True
        self.goal = x_goal
        self._goal_time = t
        self._twist = np.asarray(twist, dtype=float) if moving else None
        self._static = None
        if not moving:
            self._replan = True
        return True

    @property
    def moving(self) -> bool:
        """Whether the goal moves (it was given with a non-zero twist)."""
        return self._twist is not None

    def reference(self, q: np.ndarray, t: float) -> Reference:
        """The reference for the tick at ``t`` (s) with the robot at ``q`` (3 + n,)."""
        if self.goal is None:
            raise ValueError("no goal yet")
        if self._twist is not None:
            # A moving goal: extrapolate the last sample along its body twist to now.
            dt = t - self._goal_time
            x = dq.mult(self.goal, dq.twist_motion(self._twist, dt))
            return Reference(x, self._twist)
        if self.config.reference == "direct" or self.model.config.base.fixed:
            if self._static is None:
                self._static = Reference(self.goal)
            return self._static
        if self._replan or self.plan is None:
            self.plan = plan_whole_body(self.model, q, self.goal, self.config)
            self.planned_goal = self.goal
            self._plan_start = t
            self._replan = False
            self.plans += 1
        s = t - self._plan_start
        if s >= self.plan.duration:
            if self._static is None:
                q_goal = self.plan.q_goal
                self._static = Reference(self.goal, ZERO_TWIST, ZERO_TWIST, q_ref=q_goal,
                                         u_ref=np.zeros(self.model.dof - 1))
            return self._static
        return self.plan.reference(s)


# ------------------------------------------------------------------------------ moving goals
MOTIONS = ("line", "circle", "figure_eight")


@dataclass(frozen=True)
class GoalMotion:
    """A goal that moves at ``speed`` (m/s) from the pose ``x0`` (8,), for scenarios and
    ``goal_publisher``.

    ``line``: straight along the heading ``direction`` (rad, in the world's xy plane),
    orientation fixed.  ``circle``: around the vertical axis ``radius`` m to the left of that
    heading (negative: to the right), the orientation turning with the tangent -- a rigid
    rotation, which the whole robot can follow with its arm still (feasible, see
    docs/reaching_and_tracking.md).  Both have a constant body twist.  ``figure_eight``: a
    lemniscate of Gerono ``radius`` m across each loop, starting along ``direction``, the
    orientation turning with the tangent, ``speed`` its mean speed; its twist varies (a
    differential drive follows it too: every planar path with the heading along its tangent is
    feasible for the base).  :meth:`reference` gives the pose, body twist and twist rate at
    ``t`` seconds (exact for line and circle, central differences for the figure eight).
    """

    kind: str
    x0: np.ndarray
    speed: float
    direction: float = 0.0
    radius: float = 0.5

    def __post_init__(self) -> None:
        if self.kind not in MOTIONS:
            raise ValueError(f"motion must be one of {', '.join(MOTIONS)}, got {self.kind!r}")
        if self.kind != "line" and self.radius == 0.0:
            raise ValueError(f"a {self.kind} needs a non-zero radius")

    def spatial_twist(self) -> np.ndarray:
        """The constant spatial twist ``w + eps m`` (8,) of a line or circle (``dx/dt =
        1/2 xi_s x``)."""
        c, s = math.cos(self.direction), math.sin(self.direction)
        if self.kind == "line":
            return np.array([0.0, 0.0, 0.0, 0.0, 0.0, self.speed * c, self.speed * s, 0.0])
        if self.kind != "circle":
            raise ValueError(f"a {self.kind} has no constant twist")
        w = self.speed / self.radius
        p = dq.translation(self.x0)
        cx, cy = p[0] - self.radius * s, p[1] + self.radius * c  # centre, left of the heading
        # rotation about the vertical line through the centre: moment c x (w k)
        return np.array([0.0, 0.0, 0.0, w, 0.0, w * cy, -w * cx, 0.0])

    def pose(self, t: float) -> np.ndarray:
        """The goal's pose (8,) at ``t`` s."""
        if self.kind != "figure_eight":
            xi_s = self.spatial_twist()
            return dq.mult(self.x0, dq.twist_motion(dq.ad(dq.conj(self.x0), xi_s), t))
        # Gerono: (a sin u, a sin u cos u), u = w t, whose mean speed over a period is
        # 0.9701 a w (the perimeter, numerically), so w = speed / (0.9701 a).  It starts at 45
        # degrees: turned by -45 degrees so that it leaves along ``direction``.
        a = self.radius
        w = self.speed / (0.9701 * a)
        u = w * t
        lx, ly = a * math.sin(u), a * math.sin(u) * math.cos(u)
        tx, ty = math.cos(u), math.cos(2.0 * u)  # tangent direction (up to a w factor)
        yaw = math.atan2(ty, tx) - math.atan2(1.0, 1.0)  # 0 at the start
        c, s = math.cos(self.direction - 0.25 * math.pi), math.sin(self.direction - 0.25 * math.pi)
        offset = np.array([c * lx - s * ly, s * lx + c * ly, 0.0])
        r = dq.rotation_quaternion(yaw, np.array([0.0, 0.0, 1.0]))
        rot = dq.dual_quaternion_from_translation_rotation(np.zeros(3), r)
        p0 = dq.translation(self.x0)
        moved = dq.mult(rot, dq.dual_quaternion_from_translation_rotation(np.zeros(3),
                                                                           self.x0[:4]))
        return dq.dual_quaternion_from_translation_rotation(p0 + offset, moved[:4])

    def reference(self, t: float) -> Reference:
        """The reference at time ``t`` (s): pose and body twist."""
        x = self.pose(t)
        if self.kind != "figure_eight":
            return Reference(x, dq.ad(dq.conj(x), self.spatial_twist()))
        return differentiated_reference(self.pose, t)


def differentiated_reference(pose: Callable[[float], np.ndarray], t: float,
                             start: float = -math.inf, end: float = math.inf) -> Reference:
    """The reference of a goal moving along ``pose(t)`` (8,), defined on ``[start, end]``:
    the pose at ``t``, its body twist ``2 x* x_dot`` and the twist's rate by central differences
    (one-sided at the ends, zero twist where the interval is empty)."""
    h = _RATE_STEP

    def twist(s: float) -> np.ndarray:
        a, b = max(s - h, start), min(s + h, end)
        if b <= a:
            return np.zeros(8)
        return 2.0 * dq.mult(dq.conj(pose(s)), (pose(b) - pose(a)) / (b - a))

    return Reference(pose(t), twist(t), (twist(t + h) - twist(t - h)) / (2.0 * h))


class SampledMotion:
    """A goal moving along recorded samples: times ``t`` (k,) s, increasing, and poses (k, 8).

    Positions are interpolated linearly and rotations along the short great arc (slerp); the
    twist and its rate come from central differences.  Before the first sample the goal waits at
    it, after the last it stays at the last (a fixed goal again).
    """

    def __init__(self, t: np.ndarray, poses: np.ndarray) -> None:
        self.t = np.asarray(t, dtype=float)
        self.poses = np.asarray(poses, dtype=float)
        if self.t.ndim != 1 or len(self.t) < 2 or self.poses.shape != (len(self.t), 8):
            raise ValueError(f"need k >= 2 times and (k, 8) poses, got {self.t.shape} and "
                             f"{self.poses.shape}")
        if not np.all(np.diff(self.t) > 0):
            raise ValueError("sample times must increase")

    @classmethod
    def from_csv(cls, path: str) -> SampledMotion:
        """Rows ``t, x, y, z, qw, qx, qy, qz`` (s, m, unit quaternion); ``#`` comments."""
        rows = np.loadtxt(path, delimiter=",", comments="#", ndmin=2)
        if rows.shape[1] != 8:
            raise ValueError(f"{path}: rows must be t, x, y, z, qw, qx, qy, qz; got "
                             f"{rows.shape[1]} columns")
        poses = np.array([dq.dual_quaternion_from_pose(r[1:4], r[4:8], tol=1e-3) for r in rows])
        return cls(rows[:, 0], poses)

    def pose(self, t: float) -> np.ndarray:
        """The pose (8,) at time ``t`` (s), interpolated between samples (clamped to the span)."""
        t = min(max(t, float(self.t[0])), float(self.t[-1]))
        i = min(int(np.searchsorted(self.t, t, side="right")) - 1, len(self.t) - 2)
        s = (t - self.t[i]) / (self.t[i + 1] - self.t[i])
        a, b = self.poses[i], self.poses[i + 1]
        ra, rb = a[:4], b[:4] if float(a[:4] @ b[:4]) >= 0.0 else -b[:4]
        rel = dq.qmult(dq.qconj(ra), rb)  # the rotation from a to b
        angle = 2.0 * math.atan2(float(np.linalg.norm(rel[1:])), float(rel[0]))
        axis = rel[1:] / np.linalg.norm(rel[1:]) if angle > 1e-12 else np.array([0.0, 0.0, 1.0])
        r = dq.qmult(ra, dq.rotation_quaternion(s * angle, axis))
        p = (1.0 - s) * dq.translation(a) + s * dq.translation(b)
        return dq.dual_quaternion_from_translation_rotation(p, r)

    def reference(self, t: float) -> Reference:
        """The reference at time ``t`` (s): pose and body twist."""
        return differentiated_reference(self.pose, t, float(self.t[0]), float(self.t[-1]))



class GoalTwistEstimator:
    """The body twist of a goal from its successive stamped poses, for goals that come without
    one (a tracked object, a person's hand).

    A least-squares line through the goal's displacements over the last ``window`` s (body
    log of each sample relative to the newest, which is first order in the displacement): for
    ``k`` samples of noise ``s`` over a window ``W`` its slope has a spread of about
    ``s sqrt(12 / k) / W``, against ``s sqrt(2) / dt`` for a difference of two samples (5 mm of
    tracker noise at 30 Hz: 0.01 m/s instead of 0.2).  The goal counts as moving only while the
    estimate exceeds ``min_speed`` m/s or ``min_rate`` rad/s; below, :meth:`update` returns None
    (a fixed goal: plan and regulate).  A step faster than ``max_speed`` m/s or ``max_rate``
    rad/s is a new goal, not a motion (the next goal of a sequence): the estimate starts again
    from it.
    """

    def __init__(self, window: float = 0.5, min_speed: float = 0.02, min_rate: float = 0.05,
                 max_speed: float = 1.0, max_rate: float = 3.0) -> None:
        self.window = window
        self.min_speed = min_speed
        self.min_rate = min_rate
        self.max_speed = max_speed
        self.max_rate = max_rate
        self.reset()

    def reset(self) -> None:
        """Forget the samples (a new goal)."""
        self._samples: list[tuple[np.ndarray, float]] = []
        self.twist = np.zeros(8)

    def update(self, x: np.ndarray, t: float) -> np.ndarray | None:
        """Feed the pose ``x`` (8,) stamped ``t`` (s); the estimated body twist, or None."""
        x = np.asarray(x, dtype=float)
        if self._samples:
            x_prev, t_prev = self._samples[-1]
            dt = t - t_prev
            if dt <= 0.0:
                return self._moving()
            step = 2.0 * dq.dq_log_body(dq.pose_error(x, x_prev)) / dt
            if (np.linalg.norm(step[5:8]) > self.max_speed
                    or np.linalg.norm(step[1:4]) > self.max_rate):
                self.reset()
        self._samples.append((x, t))
        self._samples = [(xs, ts) for xs, ts in self._samples if ts >= t - self.window]
        if len(self._samples) < 3:
            self.twist = np.zeros(8)
            return None
        times = np.array([ts - t for _, ts in self._samples])
        disp = np.array([2.0 * dq.dq_log_body(dq.pose_error(xs, x)) for xs, _ in self._samples])
        tc = times - times.mean()
        self.twist = (tc @ (disp - disp.mean(axis=0))) / float(tc @ tc)
        return self._moving()

    def _moving(self) -> np.ndarray | None:
        w, v = self.twist[1:4], self.twist[5:8]
        if np.linalg.norm(v) > self.min_speed or np.linalg.norm(w) > self.min_rate:
            return self.twist.copy()
        return None
