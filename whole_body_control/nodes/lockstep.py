"""Pairing a lockstep controller's inputs by stamp: one tick per stamp that has both.

In lockstep (experiments on sim time) the robot publishes its base pose and joint states with the
tick's stamp and waits for the command.  The two topics arrive in either order, and a bag replayed
faster than the controller runs delivers several stamps before the first is computed: inputs are
kept per stamp until both halves are there, so no tick is lost and none is computed twice.  No ROS
here: the controller node feeds it what its callbacks parsed.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

__all__ = ["LockstepBuffer", "LockstepGate"]


class LockstepBuffer:
    """Base poses and joint positions by stamp (s), until a tick takes both of one stamp."""

    def __init__(self) -> None:
        self._base: dict[float, np.ndarray] = {}
        self._joints: dict[float, np.ndarray] = {}
        #: The stamp of the last tick taken (None before the first).
        self.last: float | None = None

    def _fresh(self, stamp: float) -> bool:
        return self.last is None or stamp > self.last

    def add_base(self, stamp: float, q_base: np.ndarray) -> None:
        """Keep a base pose ``[x, y, phi]``; a stamp already computed is ignored."""
        if self._fresh(stamp):
            self._base[stamp] = q_base

    def add_joints(self, stamp: float, q_arm: np.ndarray) -> None:
        """Keep arm joint positions; a stamp already computed is ignored."""
        if self._fresh(stamp):
            self._joints[stamp] = q_arm

    def ready(self) -> float | None:
        """The earliest stamp that has both inputs (None: none has yet)."""
        common = self._base.keys() & self._joints.keys()
        return min(common) if common else None

    def take(self, stamp: float) -> tuple[np.ndarray, np.ndarray]:
        """``(q_base, q_arm)`` of ``stamp`` (from :meth:`ready`); every older input is dropped:
        a tick cannot go back in time."""
        q_base, q_arm = self._base.pop(stamp), self._joints.pop(stamp)
        self.last = stamp
        for store in (self._base, self._joints):
            for older in [s for s in store if s <= stamp]:
                del store[older]
        return q_base, q_arm

    def __len__(self) -> int:
        """How many inputs are kept (both kinds)."""
        return len(self._base) + len(self._joints)


class LockstepGate:
    """Whether a lockstep tick may be computed: a stamp with both inputs
    (:class:`LockstepBuffer`), and, before the first tick, every publisher a run waits for
    matched by its subscribers (a recorder that joined: ``lockstep.wait_subscribers``)."""

    def __init__(self, wait_subscribers: dict[str, int] | None = None) -> None:
        self.inputs = LockstepBuffer()
        #: ``{topic: subscribers}`` to wait for before the first tick.
        self.wait_subscribers = dict(wait_subscribers or {})
        self._subscribed = not self.wait_subscribers

    @classmethod
    def from_entries(cls, entries: list[str]) -> LockstepGate:
        """A gate from ``TOPIC=COUNT`` entries (empty entries ignored)."""
        wait = {}
        for entry in entries:
            if entry:
                topic, _, count = entry.partition("=")
                wait[topic.strip()] = int(count)
        return cls(wait)

    def subscribed(self, subscribers: Callable[[str], int]) -> bool:
        """Whether the awaited subscribers are there (``subscribers(topic)``: how many a
        publisher has matched); once they were, it stays so."""
        if not self._subscribed:
            self._subscribed = all(subscribers(topic) >= count
                                   for topic, count in self.wait_subscribers.items())
        return self._subscribed
