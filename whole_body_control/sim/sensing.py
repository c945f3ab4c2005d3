"""The base pose as the thesis's robot sensed it, and a simple latency compensation.

The thesis's real robot took its base pose from a ceiling Kinect: such a tracker runs at about
30 Hz, tens of milliseconds late, with noise, while the controller runs at 100 Hz (its other open
point besides the range space: a continuous design implemented in discrete time).
:class:`TrackerModel` makes those measurements from the true pose in the pure runner (the
kinematic robot node has the same settings: ``base_pose_rate``, ``delay``, ``noise.*``).

:class:`BasePosePredictor` is the compensation: the controller knows the commands it sent, so it
integrates them (the unicycle's exact arcs) from the measurement's stamp to now, over the
tracker's latency and between its frames.  It needs measurements stamped at capture time on the
controller's clock; it predicts at most ``horizon`` s ahead.  No rclpy.
"""

from __future__ import annotations

import math
from collections import deque
from dataclasses import dataclass, field

import numpy as np

from whole_body_control.jit import jit

__all__ = ["BasePosePredictor", "TrackerModel", "unicycle_step_t"]


@jit
def unicycle_step_t(x: float, y: float, phi: float, v: float, w: float,
                    dt: float) -> tuple[float, float, float]:
    """``(x, y, phi)`` after ``dt`` s at body speeds ``v`` (m/s), ``w`` (rad/s): the exact
    arc."""
    if abs(w) > 1e-9:
        x += v / w * (math.sin(phi + w * dt) - math.sin(phi))
        y -= v / w * (math.cos(phi + w * dt) - math.cos(phi))
    else:
        x += v * dt * math.cos(phi + 0.5 * w * dt)
        y += v * dt * math.sin(phi + 0.5 * w * dt)
    return x, y, phi + w * dt


@dataclass
class TrackerModel:
    """Base-pose measurements at ``rate`` Hz, ``latency`` s late, with Gaussian noise.

    :meth:`observe` is called every control tick with the true base pose; it returns the
    newest measurement that has arrived by then, ``(pose, stamp)`` (stamp = capture time), or
    None before the first.
    """

    rate: float = 30.0
    latency: float = 0.05
    position_std: float = 0.0
    heading_std: float = 0.0
    seed: int = 0
    _rng: np.random.Generator = field(init=False, repr=False)
    _queue: deque = field(init=False, repr=False, default_factory=deque)
    _next_frame: float = field(init=False, default=0.0)
    _latest: tuple[np.ndarray, float] | None = field(init=False, default=None)

    def __post_init__(self) -> None:
        self._rng = np.random.default_rng(self.seed)

    def observe(self, true_base: np.ndarray, t: float) -> tuple[np.ndarray, float] | None:
        """``(pose [x, y, phi], capture time)`` when a frame is due at ``t`` (s), else None."""
        if t + 1e-12 >= self._next_frame:
            pose = np.array(true_base[:3], dtype=float)
            pose[:2] += self._rng.normal(0.0, self.position_std, 2)
            pose[2] += self._rng.normal(0.0, self.heading_std)
            self._queue.append((pose, t))
            self._next_frame += 1.0 / self.rate
        while self._queue and self._queue[0][1] + self.latency <= t + 1e-12:
            self._latest = self._queue.popleft()
        return self._latest


class BasePosePredictor:
    """Dead reckoning with the controller's own commands from a measurement's stamp to now.

    :meth:`command` records the body speeds sent at ``t`` (held until the next command);
    :meth:`predict` integrates them from the measurement to ``now`` (at most ``horizon`` s).
    """

    def __init__(self, horizon: float = 0.25) -> None:
        self.horizon = horizon
        self._commands: deque[tuple[float, float, float]] = deque()  # t, v, w

    def reset(self) -> None:
        """Forget the commands sent (the robot is at rest)."""
        self._commands.clear()

    def command(self, t: float, v: float, w: float) -> None:
        """Remember the body speeds ``v`` (m/s), ``w`` (rad/s) sent at ``t`` (s)."""
        self._commands.append((t, v, w))
        while len(self._commands) > 1 and self._commands[1][0] <= t - 2.0 * self.horizon:
            self._commands.popleft()

    def predict(self, pose: np.ndarray, stamp: float, now: float) -> np.ndarray:
        """The base pose ``[x, y, phi]`` at ``now`` from ``pose`` measured at ``stamp``."""
        start = max(stamp, now - self.horizon)
        if now <= start:
            return np.array(pose[:3], dtype=float)
        state = (float(pose[0]), float(pose[1]), float(pose[2]))
        cmds = list(self._commands)
        for i, (t_c, v, w) in enumerate(cmds):
            t_end = cmds[i + 1][0] if i + 1 < len(cmds) else now
            a, b = max(t_c, start), min(t_end, now)
            if b > a:
                state = unicycle_step_t(state[0], state[1], state[2], v, w, b - a)
        return np.array(state)
