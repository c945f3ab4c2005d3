"""Real-time loop timing: the controller at 1 / period Hz on the wall clock, with the kinematic
robot and a goal, as separate processes.  Prints the controller's own loop figures from its
status (period error of its timer and callback-to-publish latency, p50 / p99 / max in ms over its
last 2000 ticks) and, for comparison, the period of the commands as a listener in a third process
receives them (which adds the listener's own scheduling jitter).

    python bench/realtime_jitter.py [--rate 50] [--seconds 20]
"""

from __future__ import annotations

import argparse
import os
import signal
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np
import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray

from whole_body_control.tools.children import popen


def main() -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("--rate", type=float, default=50.0)
    parser.add_argument("--seconds", type=float, default=20.0)
    args = parser.parse_args()
    os.environ.setdefault("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    period = 1.0 / args.rate
    work = Path(tempfile.mkdtemp(prefix="wbc_jitter_"))
    goals = work / "goals.yaml"
    goals.write_text("goals:\n  - {configuration: [1.0, 0.4, 0.3, 0.0, 0.1, -1.5, -1.3, 1.3]}\n")
    cmds = [["kinematic_robot", "-p", f"period:={period}"],
            ["goal_publisher", "-p", f"goals_file:={goals}"],
            ["controller", "-p", f"controller.period:={period}"]]
    procs = [popen([sys.executable, "-m", f"whole_body_control.nodes.{c[0]}", "--ros-args",
                    *c[1:]], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
             for c in cmds]
    rclpy.init()
    node = rclpy.create_node("jitter_listener")
    stamps: list[float] = []
    loop: dict[str, str] = {}

    def on_status(msg: DiagnosticArray) -> None:
        values = {kv.key: kv.value for kv in msg.status[0].values} if msg.status else {}
        if "loop.period_error_p99_ms" in values and values.get("mode") == "moving":
            loop.clear()
            loop.update({k[5:]: v for k, v in values.items() if k.startswith("loop.")})

    node.create_subscription(DiagnosticArray, "status", on_status, 10)
    node.create_subscription(Float64MultiArray, "wheel_velocities",
                             lambda _m: stamps.append(time.perf_counter()),
                             QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE))
    try:
        deadline = time.monotonic() + 30.0
        while not stamps and time.monotonic() < deadline:
            rclpy.spin_once(node, timeout_sec=0.05)
        stamps.clear()
        end = time.monotonic() + args.seconds
        while time.monotonic() < end:
            rclpy.spin_once(node, timeout_sec=0.05)
    finally:
        for p in procs:
            p.send_signal(signal.SIGINT)
        for p in procs:
            p.wait(timeout=10)
        node.destroy_node()
        rclpy.try_shutdown()
    d = np.diff(stamps) * 1e3
    err = np.abs(d - period * 1e3)
    print(f"realtime_controller_hz={args.rate:g} "
          f"period_error_ms p50={loop.get('period_error_p50_ms')} "
          f"p99={loop.get('period_error_p99_ms')} max={loop.get('period_error_max_ms')} "
          f"callback_to_publish_ms p50={loop.get('latency_p50_ms')} "
          f"p99={loop.get('latency_p99_ms')} max={loop.get('latency_max_ms')}")
    print(f"realtime_listener_hz={args.rate:g} samples={len(d)} "
          f"period_ms p50={np.percentile(d, 50):.3f} p99={np.percentile(d, 99):.3f} "
          f"max={d.max():.3f} period_error_ms p50={np.percentile(err, 50):.3f} "
          f"p99={np.percentile(err, 99):.3f} achieved_hz={len(d) / (sum(d) / 1e3):.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
