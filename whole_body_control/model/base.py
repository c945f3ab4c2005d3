"""Differential-drive base: holonomic model (4.4, 4.5) and the nonholonomic mappings
(4.21-4.26)."""

from __future__ import annotations

import math

import numpy as np

from whole_body_control.jit import jit

__all__ = ["DifferentialDriveBase", "base_fkm_t", "body_speeds_t", "remap_body_speeds_t",
           "wheel_speeds_t", "wrap_angle", "wrap_angle_t"]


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
        return remap_body_speeds_t(float(phi), float(x_dot), float(y_dot), float(phi_dot),
                                   self.d)

    def wheel_speeds(self, v: float, w: float) -> tuple[float, float]:
        """``(w_r, w_l)`` (rad/s) for body speeds ``v`` (m/s) and ``w`` (rad/s), (4.25)."""
        return wheel_speeds_t(float(v), float(w), self.r, self.b)

    def body_speeds(self, w_right: float, w_left: float) -> tuple[float, float]:
        """``(v, w)`` from the wheel speeds: the inverse of :meth:`wheel_speeds`."""
        return body_speeds_t(float(w_right), float(w_left), self.r, self.b)


@jit
def base_fkm_t(x: float, y: float, phi: float) -> tuple[float, ...]:
    """``x_h = r_h + eps 1/2 p_h r_h`` (4.4) of the base pose ``(x, y, phi)`` on plain floats."""
    c, s = math.cos(0.5 * phi), math.sin(0.5 * phi)
    # 1/2 (i x + j y)(c + k s)
    return (c, 0.0, 0.0, s, 0.0, 0.5 * (x * c + y * s), 0.5 * (y * c - x * s), 0.0)


@jit
def remap_body_speeds_t(phi: float, x_dot: float, y_dot: float, phi_dot: float, d: float
                        ) -> tuple[float, float]:
    """:meth:`DifferentialDriveBase.remap_body_speeds` with look-ahead distance ``d``."""
    c, s = math.cos(phi), math.sin(phi)
    return c * x_dot + s * y_dot, (c * y_dot - s * x_dot) / d + phi_dot


@jit
def wheel_speeds_t(v: float, w: float, r: float, b: float) -> tuple[float, float]:
    """:meth:`DifferentialDriveBase.wheel_speeds` for wheel radius ``r``, half separation ``b``."""
    return (v + b * w) / r, (v - b * w) / r


@jit
def body_speeds_t(w_right: float, w_left: float, r: float, b: float) -> tuple[float, float]:
    """:meth:`DifferentialDriveBase.body_speeds` for wheel radius ``r``, half separation ``b``."""
    return 0.5 * r * (w_right + w_left), 0.5 * r * (w_right - w_left) / b


@jit
def wrap_angle_t(a: float) -> float:
    """``a`` wrapped to [-pi, pi]: ``math.remainder(a, 2 pi)``, exactly (numba has no
    ``math.remainder``).

    ``fmod`` is exact, and so is the one subtraction after it (Sterbenz's lemma: the
    operands are within a factor of two), so the result is the IEEE remainder to the bit; a tie
    (``|r| = pi``) goes to the even multiple, as ``math.remainder`` does.
    """
    r = float(np.fmod(a, math.tau))
    half = 0.5 * math.tau
    if abs(r) > half or (abs(r) == half and round((a - r) / math.tau) % 2 != 0):
        r -= math.copysign(math.tau, r)
    return r


def wrap_angle(a: float) -> float:
    """``a`` (rad) wrapped to [-pi, pi] (:func:`wrap_angle_t`)."""
    return float(wrap_angle_t(float(a)))
