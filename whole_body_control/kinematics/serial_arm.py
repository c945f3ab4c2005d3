"""Serial arm by standard Denavit-Hartenberg parameters, all joints revolute (4.1-4.3)."""

from __future__ import annotations

import math

import numpy as np

from whole_body_control import dual_quaternion as dq

__all__ = ["SerialArm"]

_K = np.array([0.0, 0, 0, 1.0, 0, 0, 0, 0])  # the z axis of a joint frame, as a line


class SerialArm:
    """An n-DOF revolute arm by standard DH: ``x_{i-1,i} = Rz(theta) Tz(d) Tx(a) Rx(alpha)``.

    Immutable once built.  ``q`` holds the joint angles (n,) in radians; the DH ``theta`` row is an
    offset added to them.
    """

    def __init__(self, theta: np.ndarray, d: np.ndarray, a: np.ndarray, alpha: np.ndarray) -> None:
        self.theta = np.array(theta, dtype=float)
        self.d = np.array(d, dtype=float)
        self.a = np.array(a, dtype=float)
        self.alpha = np.array(alpha, dtype=float)
        n = self.theta.shape
        if len(n) != 1 or not (self.d.shape == self.a.shape == self.alpha.shape == n):
            raise ValueError("DH rows must be 1-D and of equal length")
        for arr in (self.theta, self.d, self.a, self.alpha):
            arr.setflags(write=False)
        self.dof = int(n[0])
        # Python floats for the per-step scalar math (numpy scalars are far slower).
        self._rows = [tuple(float(v) for v in row)
                      for row in zip(self.theta, self.d, self.a, self.alpha, strict=True)]

    def link(self, i: int, angle: float) -> np.ndarray:
        """Pose of frame i+1 in frame i (0-based link i) at joint angle ``angle``, shape (8,)."""
        theta, d, a, alpha = self._rows[i]
        th = 0.5 * (float(angle) + theta)
        al = 0.5 * alpha
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
        # r = (ct + k st)(ca + i sa); D = 1/2 t r with t = a (cos theta i + sin theta j) + d k,
        # the translation Rz(theta) Tz(d) Tx(a) puts between the frames.
        r0, r1, r2, r3 = ct * ca, ct * sa, st * sa, st * ca
        t1, t2, t3 = a * math.cos(2 * th), a * math.sin(2 * th), d
        return np.array([r0, r1, r2, r3,
                         0.5 * (-t1 * r1 - t2 * r2 - t3 * r3),
                         0.5 * (t1 * r0 + t2 * r3 - t3 * r2),
                         0.5 * (-t1 * r3 + t2 * r0 + t3 * r1),
                         0.5 * (t1 * r2 - t2 * r1 + t3 * r0)])

    def frames(self, q: np.ndarray) -> list[np.ndarray]:
        """Poses of frames 0..n in frame 0 (n + 1 entries, the first the identity)."""
        out = [dq.IDENTITY]
        x = dq.IDENTITY
        for i in range(self.dof):
            x = dq.mult(x, self.link(i, q[i]))
            out.append(x)
        return out

    def fkm(self, q: np.ndarray) -> np.ndarray:
        """Pose of the last DH frame in the arm's base frame, shape (8,)."""
        return self.frames(q)[-1]

    def pose_jacobian(self, q: np.ndarray, frames: list[np.ndarray] | None = None) -> np.ndarray:
        """``J`` with ``vec8(dx/dt) = J q_dot`` (4.3), shape (8, n).

        Joint i turns about the z axis of frame i-1, so ``dx/dtheta_i = 1/2 (x_{0,i-1} k
        x_{0,i-1}*)
        x_{0,n}``.
        """
        frames = frames if frames is not None else self.frames(q)
        x = frames[-1]
        J = np.empty((8, self.dof))
        for i in range(self.dof):
            axis = dq.ad(frames[i], _K)
            J[:, i] = 0.5 * dq.mult(axis, x)
        return J
