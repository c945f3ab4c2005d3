"""The robot and the controller on two hosts joined by a Wi-Fi-like link (20 +- 10 ms, 5 % loss
each way): two network namespaces made by the test (test/netem_link.py).  The loop must converge
or halt safely; the test prints which, with the link it used."""

from __future__ import annotations

import json
import sys
from pathlib import Path

import pytest
from netem_link import NamespaceUnavailable, wifi_link

pytestmark = pytest.mark.ros
GOAL = "goals:\n  - {configuration: [0.4, 0.1, 0.2, 0.0, 0.1, -1.5, -1.3, 1.3]}\n"
OBSERVE = 120.0  # s; the loop converges in about 15 s over the link


def test_loop_over_a_lossy_late_link_converges_or_halts_safely(processes, tmp_path,
                                                               record_property):
    try:
        link_cm = wifi_link(delay=0.020, jitter=0.010, loss=0.05)
        link = link_cm.__enter__()
    except NamespaceUnavailable as exc:
        pytest.skip(f"network namespaces cannot be created here: {exc}")
    # A node's exit waits for its reliable subscribers' acks (ros_harness), and here they
    # cross the lossy, late link: once, on a loaded CI run, the goal publisher took longer than
    # the harness's 10 s.  SIGINT must still end every process; it may take longer here.
    processes.grace = 30.0
    try:
        goals = tmp_path / "goals.yaml"
        goals.write_text(GOAL)
        py = [sys.executable, "-m"]
        processes.start("robot", link.prefix(0) + py + [
            "whole_body_control.nodes.kinematic_robot"])
        processes.start("controller", link.prefix(1) + py + [
            "whole_body_control.nodes.controller", "--ros-args",
            "-p", "stop.threshold:=[0.005]", "-p", "stop.hold_ticks:=[50]"])
        processes.start("goal_publisher", link.prefix(1) + py + [
            "whole_body_control.nodes.goal_publisher", "--ros-args",
            "-p", f"goals_file:={goals}"])
        observer = processes.start("observer", [
            *link.prefix(1), sys.executable, str(Path(__file__).parent / "netns_observer.py"),
            str(OBSERVE)])
        observer.wait(timeout=OBSERVE + 60)
        lines = [ln for ln in processes.log("observer").splitlines() if ln.startswith("{")]
        assert lines, processes.log("observer")
        out = json.loads(lines[-1])
        report = (f"link={link.kind} ({link.stats['packets']} packets relayed, "
                  f"{link.stats['dropped']} dropped): {out['outcome']}"
                  + (f" after {out['seconds']:.1f} s" if out["seconds"] else "")
                  + f", final error {out['error_norm']}, modes {out['modes']}, "
                  f"halts {out['halt_reasons']}, {out['commands']} commands")
        print(report)
        record_property("netns", report)
        # Safe whatever the outcome: every command finite and within the robot's limits.
        assert out["commands"] > 100, report
        assert out["nonfinite"] == 0, report
        assert out["max_wheel"] <= 13.9 + 1e-9, report
        assert out["max_joint"] <= 3.0 + 1e-9, report
        # Converged, or halted on stale input and commanding zero since: never moving on
        # regardless of what the link does.
        assert out["outcome"] == "converged" or (
            out["modes"][-1] == "halted" and out["moving_commands_since_halt"] == 0), report
    finally:
        problems = processes.stop_all()
        link_cm.__exit__(None, None, None)
    assert not problems, problems
