"""The ``main()`` of every node: init, spin, and a clean exit on SIGINT and SIGTERM.

rclpy's own signal handler shuts the context down before ``finally`` runs, so nothing could be
published on the way out.  Here SIGINT and SIGTERM only set a flag (raising from a signal handler
could interrupt rclpy half-way through a wait); the executor wakes up at least every 0.1 s, sees
the flag and leaves the loop, ``on_exit`` runs while the context is still alive (the controller
publishes zero velocities, the recorder closes its bag), and the process exits with code 0.
"""

from __future__ import annotations

import os
import signal
import sys
import time
from collections.abc import Callable

import rclpy
import rclpy.duration
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

__all__ = ["FLUSH_TIMEOUT", "flush", "run_node"]


def _executor(kind: str):
    """rclpy's C++ events executor where this rclpy has it (far less overhead per callback,
    which sets the lockstep rate: about 1000 ticks/s instead of 300-500 here), else the
    single-threaded one; ``WBC_EXECUTOR=single`` or ``kind="single"`` forces the latter (the
    events executor is still marked experimental in Jazzy and cannot hand a callback its
    MessageInfo)."""
    if kind != "single" and os.environ.get("WBC_EXECUTOR", "events") != "single":
        try:
            from rclpy.experimental import EventsExecutor
        except ImportError:
            pass
        else:
            return EventsExecutor()
    return SingleThreadedExecutor()


#: s a node waits on exit for its subscribers to acknowledge what it published.
FLUSH_TIMEOUT = 4.0


def flush(node: Node, timeout: float = FLUSH_TIMEOUT) -> bool:
    """Wait until every matched reliable subscriber has acknowledged every message.

    A reader that discovered a writer later than the writer discovered it (discovery is not
    symmetric) gets the first messages only when reliability repairs them, at the writer's next
    heartbeat (3 s by default in Fast DDS).  A node that leaves before that takes them away: a
    recorder would miss the first commands of a short lockstep run.  True if all were acked.
    """
    if not rclpy.ok(context=node.context):
        return False
    deadline = time.monotonic() + timeout
    ok = True
    for pub in node.publishers:
        left = max(0.0, deadline - time.monotonic())
        ok = pub.wait_for_all_acked(rclpy.duration.Duration(seconds=left)) and ok
    return ok


def run_node(factory: Callable[..., Node], args: list[str] | None = None,
             on_exit: Callable[[Node], None] | None = None,
             executor_kind: str | Callable[[Node], str] = "events") -> int:
    stop: list[int] = []

    def request_stop(signum, frame):  # noqa: ARG001 - signal handler signature
        stop.append(signum)

    # Before rclpy.init, which takes a while: a signal then still ends the process cleanly.
    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    rclpy.init(args=args if args is not None else sys.argv,
               signal_handler_options=SignalHandlerOptions.NO)
    node = None
    try:
        if not stop:
            node = factory()
            executor = _executor(executor_kind(node) if callable(executor_kind)
                                 else executor_kind)
            executor.add_node(node)
            while rclpy.ok() and not stop:
                executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        if node is not None:
            if on_exit is not None:
                on_exit(node)
            flush(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
