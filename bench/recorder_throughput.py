"""Recorder throughput: a publisher sends Float64MultiArray messages (8 doubles, like a command)
at a fixed rate to a ``recorder`` process; after SIGINT the bag is read back.  Prints per rate,
with and without the recorder's sequence check, the messages recorded, the drops the recorder
reported and the messages missing from the bag (sent - recorded: the independent count).

    python bench/recorder_throughput.py [--rates 5000 10000 20000] [--seconds 3]
"""

from __future__ import annotations

import argparse
import json
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import rclpy
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

from whole_body_control.records.bag_io import read_messages, read_metadata
from whole_body_control.tools.children import popen


def run(rate: float, seconds: float, work: Path, sequence_check: bool) -> str:
    bag = work / f"rate_{int(rate)}_{int(sequence_check)}"
    rec = popen(
        [sys.executable, "-m", "whole_body_control.nodes.recorder", "--ros-args",
         "-p", f"output:={bag}", "-p", "topics:=[blast]",
         "-p", f"sequence_check:={str(sequence_check).lower()}"],
        stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    node = rclpy.create_node("blaster")
    pub = node.create_publisher(Float64MultiArray, "blast",
                                QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    deadline = time.monotonic() + 30
    while pub.get_subscription_count() < 1 and time.monotonic() < deadline:
        time.sleep(0.01)
    time.sleep(1.5)  # the recorder subscribes to an unknown type once discovery shows it, and
    # its check of single publishers (1 Hz) has run
    msg = Float64MultiArray()
    msg.data = [float(i) for i in range(8)]
    n = int(rate * seconds)
    start = time.perf_counter()
    for i in range(n):
        target = start + i / rate
        while time.perf_counter() < target:
            pass
        pub.publish(msg)
    sent_for = time.perf_counter() - start
    pub.wait_for_all_acked(rclpy.duration.Duration(seconds=5))
    node.destroy_node()
    rec.send_signal(signal.SIGINT)
    rec.wait(timeout=60)
    recorded = sum(1 for _ in read_messages(bag))
    custom = read_metadata(bag)["custom_data"]
    dropped = json.loads(custom.get("dropped_messages", "{\"total\": -1}"))["total"]
    return (f"recorder_throughput sequence_check={int(sequence_check)} "
            f"target_msgs_per_s={rate:.0f} sent={n} "
            f"sent_msgs_per_s={n / sent_for:.0f} recorded={recorded} dropped_reported={dropped} "
            f"missing={n - recorded}")


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rates", type=float, nargs="*", default=[5000.0, 10000.0, 20000.0])
    parser.add_argument("--seconds", type=float, default=3.0)
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    work = Path(tempfile.mkdtemp(prefix="wbc_rec_"))
    rclpy.init()
    try:
        for sequence_check in (False, True):
            for rate in args.rates:
                print(run(rate, args.seconds, work, sequence_check), flush=True)
    finally:
        rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
