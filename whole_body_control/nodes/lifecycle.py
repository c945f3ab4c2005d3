"""The ``main()`` of every node: init, spin, and a clean exit on SIGINT and SIGTERM.

rclpy's own signal handler shuts the context down before ``finally`` runs, so nothing could be
published on the way out.  Here SIGINT and SIGTERM only set a flag (raising from a signal handler
could interrupt rclpy half-way through a wait); the executor wakes up at least every 0.1 s, sees
the flag and leaves the loop, ``on_exit`` runs while the context is still alive (the controller
publishes zero velocities, the recorder closes its bag), and the process exits with code 0. Only
while the node is being built (its constructor may compile numba kernels for tens of seconds on the
first start after an install) does a signal end the process at once, from the handler, with code 0:
nothing has been published yet.
"""

from __future__ import annotations

import gc
import os
import signal
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import TypeVar

import rclpy
import rclpy.duration
from rclpy.exceptions import ParameterException
from rclpy.executors import ExternalShutdownException, SingleThreadedExecutor
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions

from whole_body_control.config import ConfigError
from whole_body_control.nodes.cli import (
    NodeSpec,
    Param,
    fail,
    params_file_sections,
    ros_arguments,
    split_arguments,
    warnings_for,
)
from whole_body_control.nodes.params import unknown_parameters
from whole_body_control.nodes.qos import LOCKSTEP_DEPTH

__all__ = ["ACK_WINDOW", "FLUSH_TIMEOUT", "AckWindow", "flush", "run_node", "stop_requested"]

#: Signals received by this process's :func:`run_node` (one node per process).
_STOP: list[int] = []


def stop_requested() -> bool:
    """Whether SIGINT or SIGTERM asked the node of this process to stop."""
    return bool(_STOP)


def _executor(kind: str):
    """rclpy's C++ events executor where this rclpy has it (far less overhead per callback,
    which bounds the lockstep rate; ``make bench`` measures it), else the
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


#: The lockstep nodes' parameter of :class:`AckWindow` (the robot's and the controller's).
ACK_WINDOW = Param("lockstep.ack_window", LOCKSTEP_DEPTH // 2,
                   "ticks: in lockstep, wait every this many ticks until every reliable "
                   "subscriber (a recorder) has acknowledged what was published, so that "
                   "none falls so far behind that it loses messages (0: never wait; at most "
                   f"half the writers' history, {LOCKSTEP_DEPTH} samples)",
                   read_only=True, low=0, high=LOCKSTEP_DEPTH // 2)


class AckWindow:
    """Lockstep flow control: every ``every`` ticks a node waits until each matched reliable
    subscriber has acknowledged everything it published.

    A lockstep run goes as fast as the robot and controller compute.  A recorder that falls
    behind (a loaded machine, a process stopped for a while) lost the oldest messages once more
    than a writer's history (1000 samples then) waited for it, and the bag no longer reproduced
    the run.  Lockstep writers now keep :data:`~whole_body_control.nodes.qos.LOCKSTEP_DEPTH`
    samples, and this wait, at most every half of that, makes the bound hard: a run waits for its
    slowest reliable reader instead, and simulated time only pauses.  A recorder's readers keep
    all samples (``recorder``), so an acknowledgement means the sample is in its hands.

    The window is wide because a reader acknowledges at the writer's next heartbeat (3 s in Fast
    DDS): waiting every 100 ticks cut a run to 26 ticks/s.  The wait has no limit -- a
    subscriber that is gone unmatches when its liveliness lapses -- but it is logged after
    ``warn_after`` s, and a stop request (SIGINT, SIGTERM) ends it.
    """

    def __init__(self, node: Node, every: int, warn_after: float = 2.0) -> None:
        self.node, self.every, self.warn_after = node, int(every), float(warn_after)
        self._ticks = 0

    def tick(self) -> None:
        """Count one tick; at the window's end, wait for the acknowledgements."""
        self._ticks += 1
        if self.every <= 0 or self._ticks % self.every:
            return
        start = time.monotonic()
        warned = False
        slice_ = rclpy.duration.Duration(seconds=0.1)
        for pub in self.node.publishers:
            while not pub.wait_for_all_acked(slice_):
                if stop_requested() or not rclpy.ok(context=self.node.context):
                    return
                held = time.monotonic() - start
                if not warned and held > self.warn_after:
                    self.node.get_logger().warn(
                        f"lockstep holds: a subscriber of {pub.topic_name} has not "
                        f"acknowledged for {held:.1f} s (a recorder starved or stopped?); "
                        "the run waits for it")
                    warned = True
        if warned:
            self.node.get_logger().info(
                f"lockstep goes on after {time.monotonic() - start:.1f} s")


N = TypeVar("N", bound=Node)


def run_node(factory: Callable[..., N], args: list[str] | None = None,
             on_exit: Callable[[N], None] | None = None,
             executor_kind: str | Callable[[N], str] = "events",
             spec: NodeSpec | None = None) -> int:
    """Run one node until SIGINT or SIGTERM; see the module docs.

    ``args`` is the whole command line (``sys.argv`` when None).  With a ``spec``: ``-h`` /
    ``--help`` prints its usage and returns 0 without starting ROS; params files are checked
    before rcl reads them; a bad parameter or config value prints one line and returns 2; the
    node's topics after remapping and its warnings (unknown parameter names, params-file sections
    that miss a namespaced node) are logged once it is up.
    """
    argv = list(sys.argv if args is None else args)
    prog = spec.name if spec is not None else Path(argv[0] if argv else "node").name
    sections = _check_command_line(prog, argv, spec)
    if isinstance(sections, int):
        return sections
    stop = _STOP
    stop.clear()
    building = [False]

    def request_stop(signum, frame):  # a signal handler's signature
        stop.append(signum)
        if building[0]:
            # The node is being built: its kernels may be compiling (tens of seconds on the
            # first start after an install), and an exception raised here could land inside
            # numba's LLVM callbacks.  Leave at once: nothing was sent yet, and numba writes
            # each cache file whole or not at all.
            try:
                rclpy.try_shutdown()
            finally:
                sys.stdout.flush()
                sys.stderr.flush()
                os._exit(0)

    # Before rclpy.init, which takes a while: a signal then still ends the process cleanly.
    signal.signal(signal.SIGINT, request_stop)
    signal.signal(signal.SIGTERM, request_stop)
    try:
        rclpy.init(args=argv, signal_handler_options=SignalHandlerOptions.NO)
    except RuntimeError as exc:  # rcl's RCLError: a malformed ROS argument (rcl prints it too)
        return fail(prog, f"bad ROS arguments: {str(exc).split(', at ')[0]}")
    node: N | None = None
    code = 0
    try:
        if not stop:
            building[0] = True
            try:
                node = factory()
            except (ConfigError, ParameterException) as exc:
                code = fail(prog, str(exc))
                return code
            finally:
                building[0] = False
            _log_start(node, sections)
            # What the node built (its model, kernels and libraries: some 150 000 objects)
            # stays for its life: out of the collector's reach, a full collection costs
            # microseconds instead of about 100 ms, which would stall a tick.
            gc.freeze()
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
    return code


def _check_command_line(prog: str, argv: list[str], spec: NodeSpec | None
                        ) -> dict[str, dict] | int:
    """What is decided before ROS starts: ``--help`` (exit code 0), a stray argument or an
    unusable params file (one line, exit code 2); else the params files' sections."""
    own, ros = split_arguments(argv)
    if spec is not None and ("-h" in own or "--help" in own):
        sys.stdout.write(spec.usage())
        return 0
    if own:
        return fail(prog, f"unexpected argument {own[0]!r}: ROS arguments go after --ros-args "
                          f"(see {prog} --help)")
    sections: dict[str, dict] = {}
    try:
        for path in ros_arguments(ros, "--params-file"):
            sections.update(params_file_sections(path))
    except ConfigError as exc:
        return fail(prog, str(exc))
    return sections


def _log_start(node: Node, sections: dict[str, dict]) -> None:
    """Log what the node listens and talks on (names after remapping) and what looks wrong."""
    log = node.get_logger()
    unknown = unknown_parameters(node)
    declared = node.list_parameters([], 0).names
    for line in warnings_for(node.get_fully_qualified_name(), node.get_name(), sections,
                             declared, unknown):
        log.warn(line)
    subs = sorted({s.topic_name for s in node.subscriptions})
    pubs = sorted({p.topic_name for p in node.publishers} - {"/rosout", "/parameter_events"})
    log.info(f"subscribes {', '.join(subs) or 'nothing'}; "
             f"publishes {', '.join(pubs) or 'nothing'}")
    describe = getattr(node, "describe", None)
    if describe is not None:
        for line in describe():
            log.info(line)

