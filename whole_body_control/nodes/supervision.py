"""The controller node's bookkeeping, in parts with one job each and no ROS.

* :class:`ModeStatus`: the node's mode (``waiting``, ``moving``, ``converged``, ``halted``) and
  its reason, the inputs it rejected, and when a status message is due and at what level;
* :class:`GoalSequence`: which goal of a sequence the robot is on, its stop criterion, and
  whether it has converged;
* :class:`InputFreshness`: when each required input last arrived, and which is missing or
  stale.

The lockstep gate is :class:`~whole_body_control.nodes.lockstep.LockstepGate`.  The node feeds
them what its callbacks parsed and the times its clock gives (seconds), and publishes what they
decide; each is tested without rclpy.
"""

from __future__ import annotations

from collections import Counter
from collections.abc import Iterable, Sequence

import numpy as np

from whole_body_control.control.common import StepResult
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.sim.runner import HoldCounter, ProgressWatch, StopCriterion

__all__ = ["MODES", "REJECTION_WARN_TIME", "GoalSequence", "InputFreshness", "ModeStatus",
           "ProgressWatch"]

#: The node's modes, and the diagnostic level each reports (0 OK, 1 WARN, 2 ERROR).
MODES = {"moving": 0, "converged": 0, "waiting": 1, "halted": 2}
#: s after a rejected input during which the status is WARN even while moving.
REJECTION_WARN_TIME = 1.0


class ModeStatus:
    """The mode and its reason, the rejected inputs, and the status message's schedule."""

    def __init__(self, status_period: float) -> None:
        self.mode, self.reason = "waiting", "no goal yet"
        #: Rejected messages per topic, and the last reason.
        self.rejected: Counter[str] = Counter()
        self.last_rejection = ""
        self._rejected_at: float | None = None
        self.status_period = status_period
        self._sent: tuple[float, str, str, int] | None = None  # t, mode, reason, rejected

    def set(self, mode: str, reason: str = "") -> bool:
        """Enter ``mode`` for ``reason``; whether that is a change."""
        if mode not in MODES:
            raise ValueError(f"unknown mode {mode!r}")
        changed = (mode, reason) != (self.mode, self.reason)
        self.mode, self.reason = mode, reason
        return changed

    def reject(self, topic: str, reason: str, now: float) -> None:
        """Count a rejected ``topic`` message at ``now`` (s, a monotonic clock)."""
        self.rejected[topic] += 1
        self.last_rejection = f"{topic}: {reason}"
        self._rejected_at = now

    def due(self, t: float) -> bool:
        """Whether a status message is due at ``t`` (s, the node's clock): a change of mode,
        reason or rejections is sent at once, otherwise every ``status_period``; marks it sent.
        """
        key = (self.mode, self.reason, sum(self.rejected.values()))
        if (self._sent is not None and key == self._sent[1:]
                and 0.0 <= t - self._sent[0] < self.status_period):
            return False
        self._sent = (t, *key)
        return True

    def level(self, now: float) -> int:
        """The diagnostic level (0 OK, 1 WARN, 2 ERROR) at ``now`` (s, the clock of
        :meth:`reject`): WARN while inputs were rejected within :data:`REJECTION_WARN_TIME`."""
        level = MODES[self.mode]
        if (level == 0 and self._rejected_at is not None
                and now - self._rejected_at < REJECTION_WARN_TIME):
            return 1
        return level

    @property
    def message(self) -> str:
        """``mode`` or ``mode: reason``."""
        return self.mode + (f": {self.reason}" if self.reason else "")

    def values(self, law: str, ticks: int, joint_names: Sequence[str],
               res: StepResult | None) -> dict[str, str]:
        """The status message's key-value pairs (the step's figures when there is a step)."""
        values = {"mode": self.mode, "reason": self.reason, "law": law, "ticks": str(ticks),
                  "rejected": ", ".join(f"{k}={v}" for k, v in sorted(self.rejected.items())),
                  "last_rejection": self.last_rejection}
        if res is not None:
            clamped = [n for n, c in zip(joint_names, res.clamped, strict=True) if c]
            values.update({"error_norm": f"{res.error_norm:.9g}", "V": f"{res.V:.9g}",
                           "V_xi": f"{res.V_xi:.9g}", "V_log": f"{res.V_log:.9g}",
                           "kp": f"{res.kp:.9g}",
                           "saturation_scale": f"{res.saturation_scale:.9g}",
                           "sigma_min": f"{res.sigma:.9g}", "clamped": ",".join(clamped)})
        return values


class GoalSequence:
    """The goals received, one stop criterion per goal of a sequence (the last repeats), and
    convergence to the current one."""

    def __init__(self, stops: Sequence[StopCriterion], hold_when_converged: bool = False
                 ) -> None:
        self.stops = list(stops)
        self.hold_when_converged = hold_when_converged
        #: The current goal pose (8,), and how many different goals have come (1 = the first).
        self.goal: np.ndarray | None = None
        self.count = 0
        self._converged = -1  # the count of the goal that converged last
        self._refused = -1  # the count of the goal that was refused
        self._hold = HoldCounter()

    def offer(self, goal: np.ndarray) -> bool:
        """A goal arrived; whether it is a new one (not the same pose as the current goal)."""
        new = self.goal is None or not dq.same_pose(goal, self.goal)
        if new:
            self.count += 1
            self._hold.reset()
        self.goal = goal
        return new

    @property
    def stop(self) -> StopCriterion:
        """The current goal's stop criterion."""
        return self.stops[min(max(0, self.count - 1), len(self.stops) - 1)]

    def update(self, res: StepResult, final: bool) -> bool:
        """Count a tick towards the goal; whether its stop criterion now holds (``final``:
        the reference is the goal itself, not a plan leading there)."""
        converged = self._hold.update(self.stop, res, final)
        if converged:
            self._converged = self.count
        return converged

    def refuse(self) -> None:
        """The current goal cannot be reached: hold still until another goal comes."""
        self._refused = self.count

    @property
    def refused(self) -> bool:
        """Whether the current goal was refused (:meth:`refuse`)."""
        return self._refused == self.count

    @property
    def holding(self) -> bool:
        """Whether the node holds still: the current goal was refused, or converged to with
        ``hold_when_converged``."""
        return self._refused == self.count or (self.hold_when_converged
                                               and self._converged == self.count)


class InputFreshness:
    """When each required input last arrived, against its timeout (s; 0: never stale)."""

    def __init__(self, timeouts: dict[str, float]) -> None:
        self.timeouts = dict(timeouts)
        self.received: dict[str, float | None] = dict.fromkeys(timeouts)

    def mark(self, topic: str, now: float) -> None:
        """``topic`` arrived at ``now`` (s, the node's clock)."""
        self.received[topic] = now

    def missing(self) -> list[str]:
        """The inputs that have not arrived yet, in the order they were named."""
        return [t for t, r in self.received.items() if r is None]

    def stale(self, now: float, topics: Iterable[str] | None = None) -> str | None:
        """The first input older than its timeout at ``now``, if any."""
        for topic in self.received if topics is None else topics:
            received, timeout = self.received[topic], self.timeouts[topic]
            if received is not None and timeout > 0 and now - received > timeout:
                return topic
        return None
