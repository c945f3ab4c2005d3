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

    @staticmethod
    def fkm(q_h: np.ndarray) -> np.ndarray:
        """``x_h = r_h + eps 1/2 p_h r_h`` (4.4), shape (8,)."""
        x, y, phi = (float(v) for v in q_h[:3])
        return np.array(base_fkm_t(x, y, phi))

    def remap_body_speeds(self, phi: float, x_dot: float, y_dot: float,
                          phi_dot: float) -> tuple[float, float]:
        """``[v, w] = C^-1 B [x_dot, y_dot, phi_dot]`` of (4.26) on plain floats: the body speeds
        that move the look-ahead point as the holonomic rates ask.

        ``B = [[1, 0, -d s], [0, 1, d c]]`` and ``C^-1 = [[c, s], [-s/d, c/d]]`` (``C = [[c, -d s],
        [s, d c]]``) give ``C^-1 B = [[c, s, 0], [-s/d, c/d, 1]]``; the wheel speeds follow from
        :meth:`wheel_speeds` (``D`` of 4.26).
        """
        c, s = math.cos(phi), math.sin(phi)
        return c * x_dot + s * y_dot, (c * y_dot - s * x_dot) / self.d + phi_dot

    def wheel_speeds(self, v: float, w: float) -> tuple[float, float]:
        """``(w_r, w_l)`` (rad/s) for body speeds ``v`` (m/s) and ``w`` (rad/s), (4.25)."""
        return (v + self.b * w) / self.r, (v - self.b * w) / self.r

    def body_speeds(self, w_right: float, w_left: float) -> tuple[float, float]:
        """``(v, w)`` from the wheel speeds: the inverse of :meth:`wheel_speeds`."""
        return 0.5 * self.r * (w_right + w_left), 0.5 * self.r * (w_right - w_left) / self.b


@jit
def base_fkm_t(x: float, y: float, phi: float) -> tuple[float, ...]:
    """``x_h = r_h + eps 1/2 p_h r_h`` (4.4) of the base pose ``(x, y, phi)`` on plain floats."""
    c, s = math.cos(0.5 * phi), math.sin(0.5 * phi)
    # 1/2 (i x + j y)(c + k s)
    return (c, 0.0, 0.0, s, 0.0, 0.5 * (x * c + y * s), 0.5 * (y * c - x * s), 0.0)
