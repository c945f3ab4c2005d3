"""``replay``: publish a rosbag2 (MCAP) bag's topics with their recorded timing, like
``ros2 bag play``.

    replay BAG [--rate R] [--loop] [--clock] [--topics T ...] [--remap FROM:=TO ...]
               [--start-offset S] [--wait-for-subscribers N] [--ros-args ...]
    replay BAG --verify [--tolerance TOL]

Messages go out as the serialized bytes recorded, on publishers with the recorded types.
``--clock`` also publishes ``/clock`` from the bag's timestamps, so nodes under ``use_sim_time``
follow the bag.  Works on bags the recorder wrote and on any rosbag2 MCAP bag whose message types
are installed.  A missing, truncated or non-bag path gives a one-line error and exit code 2.
"""

from __future__ import annotations

import argparse
import importlib
import signal
import sys
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import rclpy
import rclpy.duration
from rclpy.executors import ExternalShutdownException
from rclpy.node import Node
from rclpy.signals import SignalHandlerOptions
from rosbags.rosbag2 import Reader
from rosgraph_msgs.msg import Clock

from whole_body_control.nodes.cli import split_arguments
from whole_body_control.nodes.conversions import seconds_to_stamp
from whole_body_control.nodes.qos import RELIABLE_DEEP
from whole_body_control.records.bag_io import BagError, read_metadata
from whole_body_control.records.verify import verify_bag

__all__ = ["main", "published_name"]

_EPILOG = """\
--verify takes bags of lockstep runs (experiment's default clock): each tick's inputs carry
the tick's stamp, so the run can be recomputed exactly.  A real-time bag is refused with the
reason (its controller ticked on a timer between the recorded messages).

examples:
  replay out/experiments/thesis_comparison/nonlinear --verify
  replay bags/thesis_comparison/nonlinear/nonlinear.mcap --verify
  replay my_run --clock --rate 2 --remap base_pose:=/robot1/base_pose
  replay my_run --ros-args -r __ns:=/robot1
"""

def _message_class(msgtype: str) -> type:
    package, _, name = msgtype.split("/")
    return getattr(importlib.import_module(f"{package}.msg"), name)


def _parse(argv: Sequence[str]) -> tuple[argparse.Namespace, list[str]]:
    argv, ros_args = split_arguments(["replay", *argv])
    parser = argparse.ArgumentParser(
        prog="replay", description=__doc__.split("\n\n")[0],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=_EPILOG)
    parser.add_argument("bag", help="bag directory (or .mcap file)")
    parser.add_argument("--rate", type=float, default=1.0, help="speed factor (default 1)")
    parser.add_argument("--loop", action="store_true", help="start again at the end")
    parser.add_argument("--clock", action="store_true", help="publish /clock from the bag")
    parser.add_argument("--topics", nargs="*", help="only these topics (default: all)")
    parser.add_argument("--remap", nargs="*", default=[], metavar="FROM:=TO",
                        help="publish topic FROM as TO")
    parser.add_argument("--start-offset", type=float, default=0.0,
                        help="skip the first S seconds of the bag")
    parser.add_argument("--verify", action="store_true",
                        help="recompute the recorded run with the controller library and "
                             "compare the commands (no ROS graph; exit 1 if they differ)")
    parser.add_argument("--tolerance", type=float, default=1e-9,
                        help="largest allowed command difference for --verify (rad/s)")
    parser.add_argument("--wait-for-subscribers", type=int, default=0, metavar="N",
                        help="start once some topic has N matched subscribers (max 30 s); "
                             "without it, replay still waits for the subscribers already "
                             "discovered to match (up to 5 s, best effort)")
    args = parser.parse_args(argv)
    if not args.rate > 0:
        parser.error("--rate must be > 0")
    bad = [r for r in args.remap if ":=" not in r or not all(r.split(":=", 1))]
    if bad:
        parser.error(f"--remap takes FROM:=TO, got {bad[0]!r}")
    return args, ros_args


def published_name(recorded: str, remaps: dict[str, str]) -> str:
    """The name a recorded topic is published under.

    ``--remap FROM:=TO`` matches FROM as given (``/base_pose``) or relative (``base_pose`` is
    the recorded ``/base_pose`` or ``/ns/base_pose``).  Every name goes to rclpy relative (the
    recorded ``/base_pose`` as ``base_pose``, an absolute TO as it is), so the node's namespace
    (``--ros-args -r __ns:=/rp``) and ROS remapping rules (``-r base_pose:=/zz/base_pose``)
    apply as in any ROS tool; in the default namespace the names are the recorded ones.
    """
    for source, target in remaps.items():
        if recorded == source or (not source.startswith("/") and (
                recorded == "/" + source or recorded.endswith("/" + source))):
            return target
    return recorded.lstrip("/")


#: s: discovery is given at least this long, and a graph that has not changed for
#: :data:`SETTLE_TIME` at most :data:`DISCOVERY_TIME` before the first message goes out.
MIN_DISCOVERY_TIME, SETTLE_TIME, DISCOVERY_TIME = 1.0, 1.0, 5.0
#: s: the longest ``--wait-for-subscribers`` waits.
SUBSCRIBER_TIMEOUT = 30.0


#: The signals (SIGINT, SIGTERM) that asked the replay to stop: it stops between two messages.
#: rclpy's own handler would shut its context down under the loop, and the next spin raised
#: RCLError "the given context is not valid" instead of ending quietly (a CI run met it).
_STOP: list[int] = []


def wait_for_matches(node: Node, publishers: Sequence[Any], wanted: int) -> None:
    """Wait until every subscriber the graph knows of on each topic has matched its publisher,
    and the graph (its nodes, the topics' subscribers) has settled (:data:`SETTLE_TIME`): a
    listener that was up before the replay gets the first message too.  (Discovery of another
    process took 1.6 s on a loaded machine here: its node shows first, then its readers.)
    ``wanted`` > 0 (``--wait-for-subscribers``): also until some topic has ``wanted`` matched
    subscribers (at most :data:`SUBSCRIBER_TIMEOUT`); a topic nobody subscribes to is not
    waited for."""
    start = time.monotonic()
    last_change, last = start, None
    limit = SUBSCRIBER_TIMEOUT if wanted else DISCOVERY_TIME
    while (now := time.monotonic()) - start < limit and not _STOP:
        matched = [p.get_subscription_count() for p in publishers]
        known = [node.count_subscribers(p.topic_name) for p in publishers]
        state = (tuple(matched), tuple(known), tuple(sorted(node.get_node_names())))
        if state != last:
            last, last_change = state, now
        settled = (now - start >= MIN_DISCOVERY_TIME and now - last_change >= SETTLE_TIME
                   and all(m >= k for m, k in zip(matched, known, strict=True)))
        if settled and (not wanted or max(matched, default=0) >= wanted):
            return
        rclpy.spin_once(node, timeout_sec=0.05)
    if wanted and not _STOP:
        node.get_logger().warning(f"--wait-for-subscribers {wanted}: no topic has {wanted} "
                                  f"subscribers after {SUBSCRIBER_TIMEOUT:g} s; replaying")


def play(node: Node, bag: Path, args: argparse.Namespace) -> int:
    """Publish the bag once; returns the number of messages sent."""
    remap = dict(r.split(":=", 1) for r in args.remap)
    wanted = set(args.topics) if args.topics else None
    clock_pub = node.create_publisher(Clock, "/clock", RELIABLE_DEEP) if args.clock else None
    sent = 0
    with Reader(bag) as reader:
        conns = [c for c in reader.connections
                 if wanted is None or c.topic in wanted or c.topic.lstrip("/") in wanted]
        if not conns:
            raise BagError(f"{bag}: none of the topics {sorted(wanted or [])} is in the bag")
        pubs = {}
        for c in conns:
            try:
                cls = _message_class(c.msgtype)
            except (ImportError, AttributeError) as exc:
                raise BagError(f"{bag}: message type {c.msgtype} of {c.topic} is not "
                               f"installed") from exc
            pubs[c.id] = node.create_publisher(cls, published_name(c.topic, remap),
                                               RELIABLE_DEEP)
        everyone = [*pubs.values(), *([clock_pub] if clock_pub is not None else [])]
        wait_for_matches(node, everyone, args.wait_for_subscribers)
        start_ns = reader.start_time + int(args.start_offset * 1e9)
        wall0 = time.monotonic()
        for conn, t_ns, raw in reader.messages(connections=conns, start=start_ns):
            due = wall0 + (t_ns - start_ns) * 1e-9 / args.rate
            while (delay := due - time.monotonic()) > 0 and not _STOP:
                rclpy.spin_once(node, timeout_sec=min(delay, 0.05))
            if _STOP:
                break
            if clock_pub is not None:
                clock_pub.publish(Clock(clock=seconds_to_stamp(t_ns * 1e-9)))
            pubs[conn.id].publish(bytes(raw))
            sent += 1
    return sent


def main(argv: Sequence[str] | None = None) -> int:
    """``replay`` executable: publish a bag again, or ``--verify`` it against the library."""
    args, ros_args = _parse(sys.argv[1:] if argv is None else argv)
    bag = Path(args.bag)
    try:
        read_metadata(bag)  # a clear error for a missing, truncated or foreign path
        if args.verify:
            result = verify_bag(bag)
            print(result.report(args.tolerance))
            return 0 if result.ok(args.tolerance) else 1
    except BagError as exc:
        print(f"replay: {exc}", file=sys.stderr)
        return 2
    _STOP.clear()
    for sig in (signal.SIGINT, signal.SIGTERM):
        signal.signal(sig, lambda signum, _frame: _STOP.append(signum))
    rclpy.init(args=["replay", *ros_args], signal_handler_options=SignalHandlerOptions.NO)
    node = rclpy.create_node("replay")
    try:
        while not _STOP:
            sent = play(node, bag, args)
            node.get_logger().info(f"replayed {sent} messages from {bag}")
            if not args.loop:
                break
        # Let late subscribers take the last messages before the publishers go away.
        for pub in node.publishers:
            if not _STOP:
                pub.wait_for_all_acked(rclpy.duration.Duration(seconds=1.0))
    except BagError as exc:
        print(f"replay: {exc}", file=sys.stderr)
        return 2
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
