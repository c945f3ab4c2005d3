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

    def link(self, i: int, angle: float) -> np.ndarray:
        """Pose of frame i+1 in frame i (0-based link i) at joint angle ``angle``, shape (8,)."""
        th = 0.5 * (angle + self.theta[i])
        al = 0.5 * self.alpha[i]
        ct, st, ca, sa = math.cos(th), math.sin(th), math.cos(al), math.sin(al)
        # Rz(theta) Rx(alpha) and half the translation d k + a i rotated by Rz: closed form of
        # r = (ct + k st)(ca + i sa), D = 1/2 (Rz t Rz*) r with t = a i + d k.
        r = np.array([ct * ca, ct * sa, st * sa, st * ca])
        c2, s2 = math.cos(2 * th), math.sin(2 * th)
        p = (0.0, self.a[i] * c2, self.a[i] * s2, self.d[i])
        return np.concatenate((r, 0.5 * dq.qmult(np.array(p), r)))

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
