"""Differential-drive base: holonomic model (4.4, 4.5) and the nonholonomic mappings
(4.21-4.26)."""

from __future__ import annotations

import math

import numpy as np

from whole_body_control.jit import jit

__all__ = ["DifferentialDriveBase", "base_fkm_t"]


class DifferentialDriveBase:
    """A planar base with pose ``q_h = [x, y, phi]`` (m, m, rad) driven by two wheels.

    ``r`` is the wheel radius and ``b`` half the wheel separation (m); ``d`` is the look-ahead
    distance of the displaced point of (4.22) used by the thesis's remapping.
    """

    def __init__(self, wheel_radius: float, half_wheel_separation: float,
                 lookahead_distance: float) -> None:
        self.r = float(wheel_radius)
        self.b = float(half_wheel_separation)
        self.d = float(lookahead_distance)
        #: (4.25) [w_r, w_l] = D [v, w]
        self.D = np.array([[1.0, self.b], [1.0, -self.b]]) / self.r
        self.D.setflags(write=False)

    @staticmethod
    def fkm(q_h: np.ndarray) -> np.ndarray:
        """``x_h = r_h + eps 1/2 p_h r_h`` (4.4), shape (8,)."""
        x, y, phi = (float(v) for v in q_h[:3])
        return np.array(base_fkm_t(x, y, phi))

    @staticmethod
    def pose_jacobian(q_h: np.ndarray) -> np.ndarray:
        """Holonomic Jacobian ``J_h`` (4.5), shape (8, 3), columns d/dx, d/dy, d/dphi."""
        x, y, phi = (float(v) for v in q_h[:3])
        c, s = math.cos(0.5 * phi), math.sin(0.5 * phi)
        J = np.zeros((8, 3))
        J[5, 0], J[6, 0] = 0.5 * c, -0.5 * s
        J[5, 1], J[6, 1] = 0.5 * s, 0.5 * c
        J[0, 2], J[3, 2] = -0.5 * s, 0.5 * c
        J[5, 2] = 0.25 * (-x * s + y * c)
        J[6, 2] = 0.25 * (-y * s - x * c)
        return J

    @staticmethod
    def gamma(phi: float) -> np.ndarray:
        """``[x_dot, y_dot, phi_dot] = Gamma(phi) [v, w]`` (4.21), shape (3, 2)."""
        return np.array([[math.cos(phi), 0.0], [math.sin(phi), 0.0], [0.0, 1.0]])

    def remap(self, phi: float) -> np.ndarray:
        """``D C^-1 B`` of (4.26): holonomic rates (3,) -> feasible wheel speeds (2,), shape (2,
        3)."""
        c, s, d = math.cos(phi), math.sin(phi), self.d
        # B = [[1, 0, -d s], [0, 1, d c]], C^-1 = [[c, s], [-s/d, c/d]] (C = [[c, -d s], [s, d c]])
        # give C^-1 B = [[c, s, 0], [-s/d, c/d, 1]]: see remap_body_speeds.
        return self.D @ np.array([[c, s, 0.0], [-s / d, c / d, 1.0]])

    def remap_body_speeds(self, phi: float, x_dot: float, y_dot: float,
                          phi_dot: float) -> tuple[float, float]:
        """``[v, w] = C^-1 B [x_dot, y_dot, phi_dot]`` of (4.26) on plain floats: the body speeds
        that move the look-ahead point as the holonomic rates ask."""
        c, s = math.cos(phi), math.sin(phi)
        return c * x_dot + s * y_dot, (c * y_dot - s * x_dot) / self.d + phi_dot

    def wheel_speeds(self, v: float, w: float) -> np.ndarray:
        """``[w_r, w_l]`` (rad/s) for body speeds ``v`` (m/s) and ``w`` (rad/s), (4.25)."""
        return np.array(self.wheel_speeds_t(v, w))

    def wheel_speeds_t(self, v: float, w: float) -> tuple[float, float]:
        """:meth:`wheel_speeds` on plain floats."""
        return (v + self.b * w) / self.r, (v - self.b * w) / self.r

    def body_speeds(self, wheel_speeds: np.ndarray) -> np.ndarray:
        """``[v, w]`` from ``[w_r, w_l]``: the inverse of :meth:`wheel_speeds`."""
        return np.array(self.body_speeds_t(float(wheel_speeds[0]), float(wheel_speeds[1])))

    def body_speeds_t(self, w_right: float, w_left: float) -> tuple[float, float]:
        """:meth:`body_speeds` on plain floats."""
        return 0.5 * self.r * (w_right + w_left), 0.5 * self.r * (w_right - w_left) / self.b


@jit
def base_fkm_t(x: float, y: float, phi: float) -> tuple[float, ...]:
    """``x_h = r_h + eps 1/2 p_h r_h`` (4.4) of the base pose ``(x, y, phi)`` on plain floats."""
    c, s = math.cos(0.5 * phi), math.sin(0.5 * phi)
    # 1/2 (i x + j y)(c + k s)
    return (c, 0.0, 0.0, s, 0.0, 0.5 * (x * c + y * s), 0.5 * (y * c - x * s), 0.0)
