"""Run inside the controller's namespace by test_netns: watches status and the commands and
prints one JSON line when the controller reports convergence or the time is up.

    python test/netns_observer.py SECONDS
"""

from __future__ import annotations

import json
import math
import sys
import time

import rclpy
from diagnostic_msgs.msg import DiagnosticArray
from rclpy.qos import QoSProfile, ReliabilityPolicy
from std_msgs.msg import Float64MultiArray


def main() -> int:
    seconds = float(sys.argv[1])
    rclpy.init()
    node = rclpy.create_node("netns_observer")
    qos = QoSProfile(depth=1000, reliability=ReliabilityPolicy.RELIABLE)
    out = {"outcome": "timeout", "modes": [], "halt_reasons": [], "commands": 0,
           "nonfinite": 0, "max_wheel": 0.0, "max_joint": 0.0, "error_norm": None,
           "seconds": None, "moving_commands_since_halt": 0}
    start = time.monotonic()

    def on_status(msg: DiagnosticArray) -> None:
        if not msg.status:
            return
        values = {kv.key: kv.value for kv in msg.status[0].values}
        mode = values.get("mode", "")
        if not out["modes"] or out["modes"][-1] != mode:
            out["modes"].append(mode)
        if mode == "halted":
            out["moving_commands_since_halt"] = 0
            if values.get("reason") not in out["halt_reasons"]:
                out["halt_reasons"].append(values.get("reason"))
        if "error_norm" in values:
            out["error_norm"] = float(values["error_norm"])
        if mode == "converged" and out["outcome"] == "timeout":
            out["outcome"] = "converged"
            out["seconds"] = time.monotonic() - start

    def on_command(msg: Float64MultiArray, key: str) -> None:
        out["commands"] += 1
        if not all(math.isfinite(v) for v in msg.data):
            out["nonfinite"] += 1
        else:
            out[key] = max(out[key], max((abs(v) for v in msg.data), default=0.0))
            if any(msg.data):
                out["moving_commands_since_halt"] += 1

    node.create_subscription(DiagnosticArray, "status", on_status, qos)
    node.create_subscription(Float64MultiArray, "wheel_velocities",
                             lambda m: on_command(m, "max_wheel"), qos)
    node.create_subscription(Float64MultiArray, "arm_joint_velocities",
                             lambda m: on_command(m, "max_joint"), qos)
    while time.monotonic() - start < seconds and out["outcome"] == "timeout":
        rclpy.spin_once(node, timeout_sec=0.1)
    print(json.dumps(out), flush=True)
    node.destroy_node()
    rclpy.try_shutdown()
    return 0


if __name__ == "__main__":
    sys.exit(main())
