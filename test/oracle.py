"""Test-only oracles: the thesis's matrices, written out as printed.

The package computes these quantities once, inside its kernels (the whole-body state, the
solver's inline mappings). The forms here exist only to check those kernels against an
independent reading of the equations, so they live with the tests, not in the package
(the benchmark's DQ Robotics baseline uses ``remap`` too).
"""

from __future__ import annotations

import math

import numpy as np


def base_pose_jacobian(q_h: np.ndarray) -> np.ndarray:
    """Holonomic Jacobian ``J_h`` (8, 3) of (4.5), columns d/dx, d/dy, d/dphi."""
    x, y, phi = (float(v) for v in q_h[:3])
    c, s = math.cos(0.5 * phi), math.sin(0.5 * phi)
    J = np.zeros((8, 3))
    J[5, 0], J[6, 0] = 0.5 * c, -0.5 * s
    J[5, 1], J[6, 1] = 0.5 * s, 0.5 * c
    J[0, 2], J[3, 2] = -0.5 * s, 0.5 * c
    J[5, 2] = 0.25 * (-x * s + y * c)
    J[6, 2] = 0.25 * (-y * s - x * c)
    return J


def gamma(phi: float) -> np.ndarray:
    """``[x_dot, y_dot, phi_dot] = Gamma(phi) [v, w]`` (4.21), shape (3, 2)."""
    return np.array([[math.cos(phi), 0.0], [math.sin(phi), 0.0], [0.0, 1.0]])


def remap(base, phi: float) -> np.ndarray:
    """``D C^-1 B`` of (4.26), shape (2, 3): holonomic rates -> the wheel speeds that move the
    look-ahead point at distance ``base.d`` as asked, for a base of wheel radius ``base.r`` and
    half separation ``base.b``."""
    c, s, d = math.cos(phi), math.sin(phi), base.d
    B = np.array([[1.0, 0.0, -d * s], [0.0, 1.0, d * c]])
    C = np.array([[c, -d * s], [s, d * c]])
    return wheel_matrix(base) @ np.linalg.solve(C, B)


def wheel_matrix(base) -> np.ndarray:
    """``D`` of (4.25), shape (2, 2): ``[w_r, w_l] = D [v, w]``."""
    return np.array([[1.0, base.b], [1.0, -base.b]]) / base.r
