"""The ``main()`` of every node: init, spin, and a clean exit on SIGINT and SIGTERM.

rclpy's own signal handler shuts the context down before ``finally`` runs, so nothing could be
published on the way out.  Here SIGINT and SIGTERM raise KeyboardInterrupt instead (the executor
wakes up at least every 0.1 s so the Python handler runs), the spin ends, ``on_exit`` runs while
the context is still alive (the controller publishes zero velocities, the recorder closes its
bag), and the process exits with code 0.
"""

from __future__ import annotations

import signal
import sys
from collections.abc import Callable

import rclpy
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

__all__ = ["run_node"]


def _raise_interrupt(signum, frame):  # noqa: ARG001 - signal handler signature
    raise KeyboardInterrupt


def run_node(factory: Callable[..., Node], args: list[str] | None = None,
             on_exit: Callable[[Node], None] | None = None) -> int:
    rclpy.init(args=args if args is not None else sys.argv,
               signal_handler_options=SignalHandlerOptions.NO)
    signal.signal(signal.SIGINT, _raise_interrupt)
    signal.signal(signal.SIGTERM, _raise_interrupt)
    node = None
    try:
        node = factory()
        executor = SingleThreadedExecutor()
        executor.add_node(node)
        while rclpy.ok():
            executor.spin_once(timeout_sec=0.1)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        # A second signal during the clean-up must not leave a traceback behind.
        signal.signal(signal.SIGINT, signal.SIG_IGN)
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        if node is not None:
            if on_exit is not None:
                on_exit(node)
            node.destroy_node()
        rclpy.try_shutdown()
    return 0
