"""Serial arm by standard Denavit-Hartenberg parameters, all joints revolute (4.1-4.3)."""

from __future__ import annotations

import math
from collections.abc import Sequence

import numpy as np
import numpy.typing as npt

from whole_body_control.jit import jit
from whole_body_control.model import dual_quaternion as dq

__all__ = ["SerialArm", "dh_chain_t"]

class SerialArm:
    """An n-DOF revolute arm by standard DH: ``x_{i-1,i} = Rz(theta) Tz(d) Tx(a) Rx(alpha)``.

    Immutable once built.  ``q`` holds the joint angles (n,) in radians; the DH ``theta`` row is an
    offset added to them.
    """

    def __init__(self, theta: npt.ArrayLike, d: npt.ArrayLike, a: npt.ArrayLike,
                 alpha: npt.ArrayLike) -> None:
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
        # x_{i-1,i} = Rz(theta) C_i with the constant C_i = Tz(d) Tx(a) Rx(alpha), whose
        # primary part is ca + i sa and dual part 1/2 (a i + d k)(ca + i sa).
        consts = []
        for _theta, d_i, a_i, alpha_i in self._rows:
            ca, sa = math.cos(0.5 * alpha_i), math.sin(0.5 * alpha_i)
            consts.append((ca, sa, -0.5 * a_i * sa, 0.5 * a_i * ca, 0.5 * d_i * sa,
                           0.5 * d_i * ca))
        #: Per link, the constants :func:`dh_chain_t` takes (tuples: the compiled kernels' input).
        self.link_constants = tuple(consts)
        #: The DH ``theta`` offsets as a tuple of floats.
        self.theta_offsets = tuple(row[0] for row in self._rows)

    def link(self, i: int, angle: float) -> np.ndarray:
        """Pose of frame i+1 in frame i (0-based link i) at joint angle ``angle``, shape (8,)."""
        return np.array(self.chain(dq.IDENTITY_T, i, float(angle)))

    def chain(self, frame: Sequence[float], i: int, angle: float) -> tuple[float, ...]:
        """``frame x_{i-1,i}(angle)`` on plain floats: the link and the product in one."""
        return dh_chain_t(frame, self.link_constants[i], self.theta_offsets[i], angle)

    def frames(self, q: np.ndarray) -> list[np.ndarray]:
        """Poses of frames 0..n in frame 0 (n + 1 entries, the first the identity)."""
        out = [dq.IDENTITY]
        x: tuple[float, ...] = dq.IDENTITY_T
        for i, angle in enumerate(np.asarray(q, dtype=float).tolist()):
            x = self.chain(x, i, angle)
            out.append(np.array(x))
        return out

    def fkm(self, q: np.ndarray) -> np.ndarray:
        """Pose of the last DH frame in the arm's base frame, shape (8,)."""
        return self.frames(q)[-1]


@jit
def dh_chain_t(frame: Sequence[float], link: Sequence[float], theta: float,
               angle: float) -> tuple[float, ...]:
    """``frame Rz(angle + theta) C`` on plain floats, for a link's constant
    ``C = Tz(d) Tx(a) Rx(alpha)`` given as ``link = (cos alpha/2, sin alpha/2, e0..e3)``
    (:class:`SerialArm` computes them; ``e`` is the dual part of ``C``).

    Uses the sparsity of ``Rz`` and of ``C``: 48 multiplications instead of 64 plus the link's
    own.
    """
    th = 0.5 * (angle + theta)
    c, s = math.cos(th), math.sin(th)
    p0, p1, p2, p3, d0, d1, d2, d3 = frame
    # frame Rz(theta): (q0 + q1 i + q2 j + q3 k)(c + k s), primary and dual alike
    a0, a1, a2, a3 = c * p0 - s * p3, c * p1 + s * p2, c * p2 - s * p1, c * p3 + s * p0
    b0, b1, b2, b3 = c * d0 - s * d3, c * d1 + s * d2, c * d2 - s * d1, c * d3 + s * d0
    ca, sa, e0, e1, e2, e3 = link
    # (a + eps b)(ca + i sa + eps e) = a (ca + i sa) + eps (a e + b (ca + i sa))
    return (a0 * ca - a1 * sa, a0 * sa + a1 * ca, a2 * ca + a3 * sa, a3 * ca - a2 * sa,
            a0 * e0 - a1 * e1 - a2 * e2 - a3 * e3 + b0 * ca - b1 * sa,
            a0 * e1 + a1 * e0 + a2 * e3 - a3 * e2 + b0 * sa + b1 * ca,
            a0 * e2 - a1 * e3 + a2 * e0 + a3 * e1 + b2 * ca + b3 * sa,
            a0 * e3 + a1 * e2 - a2 * e1 + a3 * e0 + b3 * ca - b2 * sa)
