"""The kinematic plant: a unicycle base and single-integrator arm joints with hard limits (a
joint stops at its limit, a wheel turns no faster than its limit).  The kinematic robot node
wraps the same plant, so multi-process experiments and pure runs share its math tick for tick.
"""

from __future__ import annotations

from typing import NamedTuple, Protocol

import numpy as np
import numpy.typing as npt

from whole_body_control.jit import jit, pack
from whole_body_control.model.base import body_speeds_t
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.sim.sensing import unicycle_step_t

__all__ = ["KinematicPlant", "Plant", "PlantLimits", "plant_step_t"]


class Plant(Protocol):
    """What the runner drives: :class:`KinematicPlant`, or MuJoCo physics
    (:class:`~whole_body_control.sim.mujoco_plant.MujocoPlant`)."""

    model: WholeBody

    @property
    def q(self) -> np.ndarray:
        """The true configuration ``[x, y, phi, q_1..q_n]``."""

    @property
    def odometry_pose(self) -> np.ndarray:
        """``[x, y, phi]`` as wheel odometry has it."""

    def step(self, u_f: np.ndarray, dt: float) -> None:
        """Apply ``u_f = [w_right, w_left, q_dot...]`` for ``dt`` s."""


class KinematicPlant:
    """Unicycle base plus single-integrator arm joints, with hard speed and position limits.

    ``q = [x, y, phi, theta...]``.  The base moves on the exact arc of constant ``v, w`` over a
    step, so the plant is not the controller's first-order model.
    """

    def __init__(self, model: WholeBody, q0: npt.ArrayLike) -> None:
        self.model = model
        self.q = model.check_q(q0).copy()
        self.wheel_positions = np.zeros(2)
        #: The plant's limits as :func:`plant_step_t` takes them (packed).
        self.limits = pack(PlantLimits.of(model))
        #: ``(v, w)`` of the last step (m/s, rad/s): what wheel odometry measures.
        self.body_speeds = (0.0, 0.0)

    def step(self, u_f: np.ndarray, dt: float) -> None:
        """Apply ``u_f = [w_right, w_left, theta_dot...]`` (rad/s) for ``dt`` seconds."""
        self.q, wheels, v, w = plant_step_t(self.q, np.asarray(u_f, dtype=float), float(dt),
                                            self.limits)
        self.body_speeds = (v, w)
        self.wheel_positions += wheels * dt

    @property
    def odometry_pose(self) -> np.ndarray:
        """Wheel odometry ``[x, y, phi]``: its wheels never slip, so the true pose."""
        return self.q[:3].copy()


class PlantLimits(NamedTuple):
    """The plant's hard limits and wheel geometry, as :func:`plant_step_t` takes them."""

    wheel_speed_max: float
    #: a base that cannot move (its wheels are held)
    fixed: bool
    wheel_radius: float
    half_wheel_separation: float
    joint_velocity_max: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray

    @classmethod
    def of(cls, model: WholeBody) -> PlantLimits:
        """The limits of ``model``'s robot."""
        b = model.config.base
        return cls(float(b.wheel_speed_max), bool(b.fixed), float(b.wheel_radius),
                   float(b.half_wheel_separation), model.joint_velocity_max.copy(),
                   model.q_min.copy(), model.q_max.copy())


@jit
def plant_step_t(q: np.ndarray, u_f: np.ndarray, dt: float, limits: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """``(q', wheels, v, w)``: the configuration after applying ``u_f`` for ``dt`` s, the wheel
    speeds applied (clipped to their limit, zero for a fixed base) and the body speeds;
    ``limits``: :class:`PlantLimits` :func:`~whole_body_control.jit.pack`-ed.

    Joint rates are clipped to their speed limits and positions to the joint limits; the base
    moves on the exact arc of constant ``v, w``.
    """
    lim = limits[0]
    n = q.shape[0] - 3
    wheels = np.zeros(2)
    if not lim.fixed:
        for i in range(2):
            wheels[i] = min(max(u_f[i], -lim.wheel_speed_max), lim.wheel_speed_max)
    v, w = body_speeds_t(wheels[0], wheels[1], lim.wheel_radius, lim.half_wheel_separation)
    out = np.empty_like(q)
    out[0], out[1], out[2] = unicycle_step_t(q[0], q[1], q[2], v, w, dt)
    for j in range(n):
        vmax = lim.joint_velocity_max[j]
        rate = min(max(u_f[2 + j], -vmax), vmax)
        out[3 + j] = min(max(q[3 + j] + rate * dt, lim.q_min[j]), lim.q_max[j])
    return out, wheels, v, w
