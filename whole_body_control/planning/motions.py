"""Goals that move: lines, circles and figures of eight at a set speed, sampled motions from a
CSV file, references differentiated from a pose function, and the estimate of a goal's twist
from its stamped poses."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from whole_body_control.control.common import Reference
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.planning.plan import RATE_STEP

__all__ = ["MOTIONS", "GoalMotion", "GoalTwistEstimator", "SampledMotion",
           "differentiated_reference"]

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
    h = RATE_STEP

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

    #: Samples the fit keeps per window at most: goals faster than that (motion capture at
    #: 300 Hz to 1 kHz) cost a comparison of stamps, not a fit over hundreds of samples, which
    #: starved the control loop (issue 25: 38 Hz with a goal at 300 Hz, 0.4 Hz at 1 kHz).
    SAMPLES_PER_WINDOW = 25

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
            if dt < self.window / self.SAMPLES_PER_WINDOW:
                # Denser than the fit needs (or not later): the estimate stands; a jump to a
                # new goal shows at the next sample kept, window / SAMPLES_PER_WINDOW s later.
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

    @property
    def sample_count(self) -> int:
        """How many samples the fit holds (at most :data:`SAMPLES_PER_WINDOW` + 1)."""
        return len(self._samples)

    def _moving(self) -> np.ndarray | None:
        w, v = self.twist[1:4], self.twist[5:8]
        if np.linalg.norm(v) > self.min_speed or np.linalg.norm(w) > self.min_rate:
            return self.twist.copy()
        return None
