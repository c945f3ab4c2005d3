"""The floor of a lockstep tick: an rclpy publish -> echo in a second process -> receive.

A lockstep tick is two such hops (the robot's state to the controller, its command back) plus
the work at both ends, so ``1 / lockstep_ticks_per_s`` over this round trip says how much of the
tick is the middleware and how much the nodes.  Prints ``rclpy_roundtrip_us p50=<n> p99=<n>``.

    python bench/roundtrip.py [--count 3000]      (the bench process)
    python bench/roundtrip.py --echo              (the second process, started by the first)
"""

from __future__ import annotations

import argparse
import os
import signal
import sys
import time

import numpy as np
import rclpy
from rclpy.executors import ExternalShutdownException
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

from whole_body_control.tools.children import popen

QOS = QoSProfile(depth=10, reliability=ReliabilityPolicy.RELIABLE)


def echo() -> int:
    """Send every ``ping`` back as ``pong``, until interrupted."""
    rclpy.init()
    node = rclpy.create_node("roundtrip_echo")
    pub = node.create_publisher(Float64MultiArray, "pong", QOS)
    node.create_subscription(Float64MultiArray, "ping", pub.publish, QOS)
    try:
        rclpy.spin(node)
    except (KeyboardInterrupt, ExternalShutdownException):
        pass
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
    return 0


def measure(count: int) -> tuple[float, float]:
    """p50 and p99 (us) of ``count`` round trips of an 8-double message (a command's size)."""
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    child = popen([sys.executable, __file__, "--echo"])
    rclpy.init()
    node = rclpy.create_node("roundtrip_bench")
    got: list[float] = []
    node.create_subscription(Float64MultiArray, "pong", lambda m: got.append(m.data[0]), QOS)
    pub = node.create_publisher(Float64MultiArray, "ping", QOS)
    try:
        deadline = time.monotonic() + 30.0
        while pub.get_subscription_count() < 1 or node.count_publishers("pong") < 1:
            rclpy.spin_once(node, timeout_sec=0.05)
            if time.monotonic() > deadline:
                raise RuntimeError("the echo process did not appear")
        times = []
        msg = Float64MultiArray(data=[0.0] * 8)
        for i in range(count + 200):  # the first 200 warm the path up
            msg.data[0] = float(i)
            t0 = time.perf_counter()
            pub.publish(msg)
            while not got or got[-1] != float(i):
                rclpy.spin_once(node, timeout_sec=1.0)
            if i >= 200:
                times.append(time.perf_counter() - t0)
        return float(np.percentile(times, 50) * 1e6), float(np.percentile(times, 99) * 1e6)
    finally:
        node.destroy_node()
        rclpy.try_shutdown()
        child.send_signal(signal.SIGINT)
        child.wait(10)


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--echo", action="store_true")
    parser.add_argument("--count", type=int, default=3000)
    args = parser.parse_args()
    if args.echo:
        return echo()
    p50, p99 = measure(args.count)
    print(f"rclpy_roundtrip_us p50={p50:.0f} p99={p99:.0f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
