"""The posture from which the whole robot follows a moving goal as one rigid body.

A goal that moves with a planar rigid motion -- a line with its orientation fixed, a circle with
its orientation turning with the tangent, any twist whose rotation is about the vertical and
whose translation is horizontal -- can be followed with the arm still: the base carries the
whole robot along the goal's motion, which a differential drive can do when its wheels' axle
points at the motion's centre of rotation (for a line: when it drives along the line).  Those
configurations form a family (one dimension for the default robot: six pose equations and the
axle's, eight unknowns); the laws' minimum-norm redundancy resolution drifts through it and
beyond (the Stretch-like robot's heading on a line: until its telescoping arm met its limit).

:class:`FollowingPosture` keeps one member of that family, continued tick by tick, and gives it
to the laws with the base's feasible rates as a planned reference's configuration and rates
(``q_ref``, ``u_ref``): the solver's null-space motion then pulls the robot onto it
(``plan_tracking_gain``), as it holds a robot on a plan.  The task is untouched: only the
redundancy is resolved.  The member chosen is the one nearest mid-range (a gradient step in the
family's tangent each iteration), the joints kept off their limits.

The same object runs in the node (``ReferenceGenerator``), the runners and ``replay --verify``:
its answer depends only on the references, their times and the configuration at the first
moving tick.
"""

from __future__ import annotations

import math

import numpy as np

from whole_body_control.control.common import Reference
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.whole_body import WholeBody

__all__ = ["FollowingPosture", "planar_rigid_motion"]

#: A twist whose rotation has a horizontal part, or whose translation a vertical one, above
#: this (rad/s, m/s) is not a planar rigid motion: no still arm follows it.
PLANAR_TOLERANCE = 1e-9
#: Gauss-Newton iterations at the first moving tick and at each later one (warm-started from
#: the last tick's posture carried along the motion, which stays on the family for a constant
#: twist).
FIRST_ITERATIONS = 30
ITERATIONS = 3
#: Residual (pose and axle, ||.||) and null-space step below which a tick stops iterating.
RESIDUAL = 1e-12
#: The null-space step towards mid-range per iteration, as a fraction of a joint's half range.
CENTERING_STEP = 0.2
#: How far inside its limits (rad or m) the posture keeps each joint.
LIMIT_MARGIN = 1e-3


def planar_rigid_motion(x: np.ndarray, twist: np.ndarray) -> tuple[float, np.ndarray] | None:
    """The goal pose ``x`` (8,) moving with body ``twist`` (8,) as a planar rigid motion: its
    turn rate ``w`` (rad/s, about the vertical) and the velocity ``v_o`` (2,) (m/s) of the
    world's origin carried along with it; None when the motion is not planar."""
    xi = dq.ad(x, twist)  # the spatial twist: w + eps v_o
    if abs(xi[1]) + abs(xi[2]) + abs(xi[7]) > PLANAR_TOLERANCE:
        return None
    return float(xi[3]), np.array([xi[5], xi[6]])


def _carried(q: np.ndarray, w: float, v_o: np.ndarray, dt: float) -> np.ndarray:
    """``q`` with its base carried along the planar rigid motion ``(w, v_o)`` for ``dt`` s."""
    out = q.copy()
    if abs(w) < 1e-12:
        out[:2] = q[:2] + v_o * dt
        return out
    centre = np.array([-v_o[1] / w, v_o[0] / w])
    a = w * dt
    c, s = math.cos(a), math.sin(a)
    d = q[:2] - centre
    out[0], out[1] = centre[0] + c * d[0] - s * d[1], centre[1] + s * d[0] + c * d[1]
    out[2] = q[2] + a
    return out


class FollowingPosture:
    """The configuration and feasible rates from which the robot follows a moving goal rigidly
    (module doc).  :meth:`attach` each tick; :meth:`reset` when the goal stops moving."""

    def __init__(self, model: WholeBody) -> None:
        self.model = model
        self._q: np.ndarray | None = None
        self._t = 0.0
        finite = np.isfinite(model.q_min) & np.isfinite(model.q_max)
        self._finite = finite
        self._mid = np.where(finite, 0.5 * (np.where(finite, model.q_min, 0.0)
                                            + np.where(finite, model.q_max, 0.0)), 0.0)
        self._half = np.where(finite, 0.5 * (np.where(finite, model.q_max, 1.0)
                                             - np.where(finite, model.q_min, -1.0)), 1.0)
        self._lo = model.q_min + LIMIT_MARGIN
        self._hi = model.q_max - LIMIT_MARGIN

    def reset(self) -> None:
        """Start again from the robot's configuration at the next moving tick."""
        self._q = None

    @property
    def posture(self) -> np.ndarray | None:
        """The last tick's posture (3 + n,), None before the first moving tick."""
        return None if self._q is None else self._q.copy()

    def attach(self, ref: Reference, q: np.ndarray, t: float) -> Reference:
        """``ref`` at ``t`` (s) with the posture and rates of rigid following, the robot at
        ``q`` (3 + n,); ``ref`` itself where it does not move, already carries a
        configuration, moves otherwise than planar, or the base is fixed."""
        if not ref.moving or ref.q_ref is not None or self.model.config.base.fixed:
            return ref
        motion = planar_rigid_motion(ref.x_ref, ref.twist)
        if motion is None:
            self._q = None
            return ref
        w, v_o = motion
        if self._q is None:
            posture, iterations = np.array(q, dtype=float), FIRST_ITERATIONS
        else:
            posture, iterations = _carried(self._q, w, v_o, t - self._t), ITERATIONS
        posture = self._solve(posture, ref.x_ref, w, v_o, iterations)
        self._q, self._t = posture, t
        c, s = math.cos(posture[2]), math.sin(posture[2])
        u = np.zeros(self.model.dof - 1)
        # the base's speed along its heading: v_o + w k x p at the base's point
        u[0] = c * (v_o[0] - w * posture[1]) + s * (v_o[1] + w * posture[0])
        u[1] = w
        return Reference(ref.x_ref, ref.twist, ref.twist_rate, q_ref=posture, u_ref=u,
                         final=ref.final)

    def _solve(self, q: np.ndarray, x_ref: np.ndarray, w: float, v_o: np.ndarray,
               iterations: int) -> np.ndarray:
        """Gauss-Newton on the pose and the axle's condition from ``q``, with a step towards
        mid-range in their null space; the joints kept inside their limits."""
        dof = self.model.dof
        for _ in range(iterations):
            state = self.model.state(q)
            x, J = state.x, state.J
            if float(np.dot(x, x_ref)) < 0.0:
                x, J = -x, -J
            c, s = math.cos(q[2]), math.sin(q[2])
            vx, vy = v_o[0] - w * q[1], v_o[1] + w * q[0]  # the base point's velocity
            # no sideways velocity of the base: -sin(phi) vx + cos(phi) vy = 0
            axle = np.zeros(dof)
            axle[0], axle[1], axle[2] = c * w, s * w, -c * vx - s * vy
            A = np.vstack((J, axle))
            r = np.concatenate((x - x_ref, [-s * vx + c * vy]))
            A_pinv = np.linalg.pinv(A)
            z = np.zeros(dof)
            z[3:] = np.where(self._finite, -CENTERING_STEP * (q[3:] - self._mid) / self._half,
                             0.0)
            null = z - A_pinv @ (A @ z)
            if float(np.linalg.norm(r)) < RESIDUAL and float(np.linalg.norm(null)) < 1e-9:
                break
            q = q - A_pinv @ r + null
            q[3:] = np.clip(q[3:], self._lo, self._hi)
        return q
