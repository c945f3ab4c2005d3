"""The ROS side of ``experiment``: a context of its own and a node that follows a run's status.

The experiment itself (:mod:`whole_body_control.tools.experiment`) starts processes and reads
bags; it talks to the graph only through this module.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from whole_body_control.config import ConfigError
from whole_body_control.nodes.qos import RELIABLE_DEEP

__all__ = ["RosSession", "RunWatcher", "ros_session"]


class RosSession:
    """rclpy initialised for a tool that handles its own signals; :meth:`close` shuts it down."""

    def close(self) -> None:
        """Shut rclpy down (idempotent)."""
        rclpy.try_shutdown()


def ros_session(args: Sequence[str]) -> RosSession:
    """Initialise rclpy with ``args`` (a program name, then ``--ros-args ...``) and no signal
    handlers of its own; bad ROS arguments are a ConfigError in one line."""
    try:
        rclpy.init(args=list(args), signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:  # rcl's RCLError: malformed ROS arguments
        raise ConfigError(f"bad ROS arguments: {str(exc).split(', at ')[0]}") from None
    return RosSession()


class RunWatcher(Node):
    """Follows ``status`` to know when a run is over: ticks, error, goals converged."""

    def __init__(self, phases: int) -> None:
        super().__init__("experiment_watcher")
        self.phases = phases
        self.converged = 0
        self.ticks = 0
        #: The newest status's stamp (s; sim time in lockstep): it goes on while a refused
        #: goal holds the robot still, when ``ticks`` (the commands computed) does not.
        self.stamp = 0.0
        self.error = math.nan
        self._was_converged = False
        self.first_tick_wall: float | None = None
        self.first_tick = 0
        self.last_tick_wall = 0.0
        self.last_status_wall = time.monotonic()
        self.create_subscription(DiagnosticArray, "status", self._on_status, RELIABLE_DEEP)

    def spin_once(self, timeout: float) -> None:
        """Take the messages that arrive within ``timeout`` seconds."""
        rclpy.spin_once(self, timeout_sec=timeout)

    def _on_status(self, msg: DiagnosticArray) -> None:
        self.last_status_wall = time.monotonic()
        self.stamp = max(self.stamp, msg.header.stamp.sec + 1e-9 * msg.header.stamp.nanosec)
        if not msg.status:
            return
        values = {kv.key: kv.value for kv in msg.status[0].values}
        ticks = int(values.get("ticks", "0"))
        if "error_norm" in values:
            self.error = float(values["error_norm"])
        if ticks > self.ticks:
            now = time.monotonic()
            if self.first_tick_wall is None:
                self.first_tick_wall, self.first_tick = now, ticks
            self.last_tick_wall = now
        self.ticks = max(self.ticks, ticks)
        converged = msg.status[0].message.startswith("converged")
        if converged and not self._was_converged:
            self.converged += 1
        self._was_converged = converged

    @property
    def done(self) -> bool:
        """Whether every phase's goal has converged."""
        return self.converged >= self.phases
