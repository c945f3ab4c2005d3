"""System tests: the experiment across separate processes, lockstep determinism, bag readers."""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import pytest
from mcap.reader import make_reader
from mcap_ros2.decoder import DecoderFactory
from ros_harness import wait_for

from whole_body_control.records.bag_io import read_messages, read_metadata
from whole_body_control.sim.scenarios import load_scenario, run_scenario

pytestmark = pytest.mark.ros
CONFIG = Path(__file__).resolve().parents[1] / "config"


def run_experiment_cli(processes, out, *args, timeout=300):
    proc = processes.start("experiment", [sys.executable, "-m",
                                          "whole_body_control.tools.experiment", *args,
                                          "--output", str(out)])
    wait_for(lambda: proc.poll() is not None, timeout, "the experiment to finish")
    assert proc.returncode == 0, processes.log("experiment")
    return json.loads((out / "metrics.json").read_text())


@pytest.fixture(scope="module")
def pure_comparison():
    return {r.name: r.metrics for r in run_scenario(load_scenario("thesis_comparison.yaml"))}


def test_comparison_across_processes_equals_the_pure_simulation(processes, tmp_path,
                                                                 pure_comparison):
    out = tmp_path / "exp"
    report = run_experiment_cli(processes, out, "thesis_comparison.yaml")["thesis_comparison"]
    for name in ("nonlinear", "linear"):
        got, want = report[name], pure_comparison[name]
        for key, value in want.items():
            if key.startswith("phase"):
                continue  # per-phase ticks are the pure runner's extra
            assert got[key] == pytest.approx(value, abs=1e-9, rel=0), (name, key)
        assert got["final_error"] < 1e-3
        assert got["dropped_messages"] == 0  # the recorder's own count, beside the bag check
    assert report["nonlinear"]["effort"] < 0.8 * report["linear"]["effort"]
    # The report beside the bags shows the ratio next to Table 5.1's and the thesis's figures.
    md = (out / "thesis_comparison" / "report" / "report.md").read_text()
    ratio = report["nonlinear"]["effort"] / report["linear"]["effort"]
    assert f"effort ratio nonlinear / linear: {ratio:.4f} (thesis Table 5.1: 0.5293)" in md
    assert "| nonlinear |" in md
    assert "| 4.8729 | 650 |" in md
    # Both bags read back with rosbags and with the independent mcap + mcap_ros2 reader.
    for name in ("nonlinear", "linear"):
        bag = out / "thesis_comparison" / name
        meta = read_metadata(bag)
        assert meta["custom_data"]["controller"] == name
        assert meta["custom_data"]["scenario"] == "thesis_comparison"
        drops = json.loads(meta["custom_data"]["dropped_messages"])
        assert (drops["total"], drops["method"]) == (0, "DDS lost events")  # lockstep: verified
        ours = [np.asarray(m.data) for _t, _s, m in
                ((t, s, m) for s, t, m in read_messages(bag, ["wheel_velocities"]))]
        (mcap_file,) = bag.glob("*.mcap")
        theirs = []
        with mcap_file.open("rb") as f:
            reader = make_reader(f, decoder_factories=[DecoderFactory()])
            for _schema, channel, _message, decoded in reader.iter_decoded_messages():
                if channel.topic.endswith("wheel_velocities"):
                    theirs.append(np.asarray(decoded.data))
        # One command per tick, then the zero command the controller sends as it shuts down.
        assert len(ours) == len(theirs) == int(report[name]["ticks"]) + 1
        np.testing.assert_array_equal(np.array(ours), np.array(theirs))
        np.testing.assert_array_equal(ours[-1], [0.0, 0.0])


def test_two_lockstep_runs_publish_identical_commands(processes, tmp_path):
    streams = []
    for i in range(2):
        out = tmp_path / f"run{i}"
        run_experiment_cli(processes, out, "thesis_comparison.yaml", "--runs", "linear")
        bag = out / "thesis_comparison" / "linear"
        per_topic: dict[str, list[tuple[float, ...]]] = {}
        for topic, _t, m in read_messages(bag, ["wheel_velocities", "arm_joint_velocities"]):
            per_topic.setdefault(topic, []).append(tuple(m.data))
        streams.append(per_topic)
    assert len(streams[0]["wheel_velocities"]) > 1000
    # Bit for bit, on each topic (the interleaving of two topics in a bag is not defined).
    assert streams[0] == streams[1]


def test_reach_anywhere_across_processes_equals_the_pure_simulation(processes,
                                                                    tmp_path):
    """Issue 11: planned references across processes in lockstep, three goals in sequence
    (behind, beside, heading reversed); every bag verifies (the experiment checks it) and the
    figures are the pure runner's."""
    scenario = load_scenario("reach_anywhere.yaml")
    pure = {r.name: r for r in run_scenario(scenario, runs=["nonlinear", "linear"])}
    out = tmp_path / "exp"
    report = run_experiment_cli(processes, out, "reach_anywhere.yaml", "--runs", "nonlinear",
                                "linear")["reach_anywhere"]
    for name in ("nonlinear", "linear"):
        got, want = report[name], pure[name].metrics
        assert got["converged"] == 1.0
        assert got["final_error"] < 1e-3
        # The goal crosses as a pose message, rounded in its last bits, which the inverse
        # kinematics carries to about 3e-11 rad in the plan (perturbing goals by 2e-16 moves
        # their IK by that much): effort and speed equal to 1e-9, relative; the final error
        # (7.8e-4, a difference of errors) to 1e-10 absolute, where 2-3e-12 have been seen.
        assert got["ticks"] == want["ticks"]
        for key in ("effort", "peak_wheel_speed"):
            assert got[key] == pytest.approx(want[key], rel=1e-9), (name, key)
        assert got["final_error"] == pytest.approx(want["final_error"], rel=0, abs=1e-10), name
        # The plans were published for a viewer: one per goal, the last ending at the goal.
        paths = [m for _topic, _t, m in read_messages(out / "reach_anywhere" / name,
                                                      ["planned_base_path"])]
        assert len(paths) == 3
        last = paths[-1].poses[-1].pose.position
        q_end = pure[name].trajectory.q[-1]
        assert abs(last.x - q_end[0]) < 0.01
        assert abs(last.y - q_end[1]) < 0.01


def test_moving_goal_is_tracked_across_processes(processes, tmp_path):
    """Issue 11: the goal on a circle (0.15 m/s, 0.3 rad/s) and on a line, with its twist on
    goal_twist: error below 1e-3 from 15 s on, both laws, in lockstep."""
    out = tmp_path / "exp"
    report = run_experiment_cli(processes, out, "moving_goal.yaml", "--runs",
                                "nonlinear_circle", "linear_line")["moving_goal"]
    for name in ("nonlinear_circle", "linear_line"):
        assert report[name]["ticks"] >= 3000  # no stop criterion: the whole 30 s
        assert report[name]["max_error_after_15s"] < 1e-3, (name, report[name])


def test_tracker_rate_and_latency_in_real_time_across_processes(processes,
                                                                tmp_path):
    """Issue 11 item 4 across processes, in real time: the kinematic robot publishes its base
    pose at 30 Hz and 50 ms late; the controller, at 100 Hz, carries each pose to the tick and
    holds the moving goal (the circle) from 15 s on: half the ticks below 1e-3, 90 % below 1e-2,
    none above 2e-2.  On a busy machine (issue 24 item 6) this failed twice on CI (median 2.2e-3,
    90th percentile 1.7e-2): the kinematic robot integrated a fixed step per timer call, so each
    late timer left it behind the wall clock and the moving goal ran away from it.  It now
    integrates the time that passed; with two busy loops on both cores beside the test: median
    3.5e-6, 90th percentile 1.2e-5, worst 3.3e-5.  Without noise: the bag records the pose the
    controller saw, so with noise its error would be the tracker's noise, not the robot's (the
    pure test measures that)."""
    import yaml

    from whole_body_control.config import default_config_dir

    tree = yaml.safe_load((default_config_dir() / "scenarios" / "tracker_sensing.yaml")
                          .read_text())
    tree["sensing"] = {"rate": 30.0, "latency": 0.05, "seed": 3}
    scenario = tmp_path / "tracker_rate.yaml"
    scenario.write_text(yaml.safe_dump(tree))
    out = tmp_path / "exp"
    report = run_experiment_cli(processes, out, str(scenario), "--clock", "realtime",
                                "--runs", "nonlinear_circle", "--no-report",
                                timeout=240)["tracker_sensing"]
    m = report["nonlinear_circle"]
    # A loaded machine drops timer calls (CI: 2897 of 3000 once): the run covers its 30 s at
    # no less than 90 Hz (checked on the stamps below); the rate itself is the bench's figure.
    assert m["ticks"] >= 2700
    from whole_body_control.records.state_layout import fields_of

    rows, labels = [], None
    for _topic, _t, msg in read_messages(out / "tracker_sensing" / "nonlinear_circle",
                                         ["controller_state"]):
        labels = labels or fields_of(msg)
        rows.append(np.asarray(msg.data))
    states = np.array(rows)
    assert states[-1, 0] - states[0, 0] >= 29.0
    late = states[states[:, 0] >= states[0, 0] + 15.0, labels.index("goal_error")]
    assert np.percentile(late, 50) < 1e-3, np.percentile(late, [50, 90, 99])
    assert np.percentile(late, 90) < 1e-2, np.percentile(late, [50, 90, 99])
    assert m["max_error_after_15s"] < 2e-2, m
    # The robot really sent a tracker's stream: about 30 base poses a second, not 100.
    stamps = [t for _topic, t, _m in read_messages(out / "tracker_sensing" / "nonlinear_circle",
                                                   ["base_pose"])]
    seconds = (stamps[-1] - stamps[0]) * 1e-9
    assert 25 <= len(stamps) / seconds <= 35


def _linear_run_equals_the_pure_one(processes, tmp_path, name, run="linear"):
    """Scenario ``name``'s run ``run`` across processes in lockstep has the pure run's ticks,
    effort, peak wheel speed and final error (1e-9); its bag and figures."""
    scenario = load_scenario(f"{name}.yaml")
    pure = {r.name: r.metrics for r in run_scenario(scenario, runs=[run])}
    out = tmp_path / "exp"
    got = run_experiment_cli(processes, out, f"{name}.yaml", "--runs", run)[name][run]
    want = pure[run]
    assert got["ticks"] == want["ticks"]
    for key in ("effort", "peak_wheel_speed", "final_error"):
        assert got[key] == pytest.approx(want[key], rel=1e-9, abs=1e-10), key
    return out / name / run, got


def test_the_qp_solve_across_processes_equals_the_pure_simulation(processes, tmp_path):
    """Issue 23: ``solver: qp`` (daqp inside the controller node) on thesis 5.2.3.2 in lockstep
    gives the pure run's figures, and its bag verifies (the experiment checks it)."""
    bag, got = _linear_run_equals_the_pure_one(processes, tmp_path, "thesis_real_limits",
                                               run="with_qp")
    assert got["limit_excess"] <= 1e-9
    assert json.loads(read_metadata(bag)["custom_data"]["gains"])["solver"] == "qp"


def test_a_described_robot_across_processes_equals_the_pure_simulation(processes, tmp_path):
    """Issue 22: the TIAGo-like URDF robot (8 controlled joints, a prismatic torso) as ROS
    parameters (robot.description and the rest) to the controller and the kinematic robot, in
    lockstep: the pure runner's figures, bags that verify (the experiment checks them), and
    joint_states under the URDF's joint names."""
    bag, _got = _linear_run_equals_the_pure_one(processes, tmp_path, "tiago_like_reach")
    (_topic, _t, state), *_ = read_messages(bag, ["joint_states"])
    assert list(state.name)[:2] == ["torso_lift_joint", "arm_1_joint"]
    robot = json.loads(read_metadata(bag)["custom_data"]["robot"])
    assert robot["robot.description"].endswith("tiago_like.urdf")


def test_a_mujoco_scenario_across_processes_equals_the_pure_simulation(processes, tmp_path):
    """Issue 22: ``plant: {type: mujoco}`` runs the mujoco_robot node; in lockstep the
    physics, the controller and the recorder across processes give the pure run's figures (to
    1e-9: MuJoCo is deterministic for the same commands), and the bag verifies (the
    experiment checks it); odometry from the encoders drifts from the true pose."""
    bag, got = _linear_run_equals_the_pure_one(processes, tmp_path, "stretch_like_physics")
    assert got["final_error"] < 1e-3
    def by_stamp(topic, pose_of):
        return {(m.header.stamp.sec, m.header.stamp.nanosec): pose_of(m).position
                for _topic, _t, m in read_messages(bag, [topic])}

    poses = by_stamp("base_pose", lambda m: m.pose)
    odom = by_stamp("odom", lambda m: m.pose.pose)
    common = sorted(set(poses) & set(odom))  # a tick's true pose beside its odometry
    assert len(common) > 0.9 * len(poses)
    drift = max(math.hypot(poses[k].x - odom[k].x, poses[k].y - odom[k].y) for k in common)
    # 0.29 m measured over the run's turns and drives: the wheels touch the floor at their
    # edges and scrub while turning, so odometry is not the truth; a sign or unit error in the
    # dead reckoning would put it metres off.  (Paired by stamp: a bag may end with one topic's
    # last message and not the other's.)
    assert 1e-3 < drift < 1.0


def test_a_controller_on_odometry_across_processes_records_and_verifies(processes, tmp_path):
    """``sensing: {source: odom}``: experiment runs the controller with ``base_pose_source:
    odom`` on the mujoco_robot's wheel encoders (the robot starts its lockstep on that
    subscription: it waited for base_pose's for ever once); the bag says where the controller
    took its base pose from, and verify recomputes the run from the recorded odometry (from
    base_pose it differed by 0.07 rad/s)."""
    from whole_body_control.config import default_config_dir
    from whole_body_control.records.verify import verify_bag

    scenario = tmp_path / "odom_physics.yaml"
    scenario.write_text(f"""
name: odom_physics
robot: {default_config_dir() / "robots" / "stretch_like.yaml"}
plant: {{type: mujoco}}
sensing: {{source: odom}}
start: [0.0, 0.0, 0.0, 0.5, 0.25, 1.125, -0.505, 0.0]
phases:
  - goal: {{configuration: [0.9, 0.3, 0.3, 0.7, 0.35, 1.0, -0.3, 0.2]}}
    stop: {{threshold: 1.0e-3, hold_ticks: 50}}
    max_time: 20.0
runs:
  - {{name: linear, controller: {{law: linear}}}}
""")
    out = tmp_path / "exp"
    got = run_experiment_cli(processes, out, str(scenario))["odom_physics"]["linear"]
    assert got["final_error"] < 1e-3  # as the controller saw it
    bag = out / "odom_physics" / "linear"
    assert read_metadata(bag)["custom_data"]["base_pose_source"] == "odom"
    assert verify_bag(bag).ok(1e-9)
    poses = {(m.header.stamp.sec, m.header.stamp.nanosec): m.pose.position
             for _topic, _t, m in read_messages(bag, ["base_pose"])}
    odom = {(m.header.stamp.sec, m.header.stamp.nanosec): m.pose.pose.position
            for _topic, _t, m in read_messages(bag, ["odom"])}
    last = max(set(poses) & set(odom))
    assert math.hypot(poses[last].x - odom[last].x, poses[last].y - odom[last].y) > 1e-4


AMONG_OBSTACLES = """\
name: among_obstacles
description: A goal behind a pillar, then one inside it (refused)
robot: {robot}
start: [0.0, 0.0, 0.0, 0.0, 0.3, -1.2, -1.0, 1.0]
obstacles:
  - {{type: cylinder, center: [0.8, 0.0], radius: 0.15, label: pillar}}
  - {{type: plane, point: [0.0, 0.0, 0.0], normal: [0.0, 0.0, 1.0], label: floor}}
phases:
  - goal: {{position: [1.46, -0.02, 0.36], orientation: [1.0, 0.0, 0.0, 0.0]}}
    stop: {{threshold: 1.0e-3, hold_ticks: 50}}
    max_time: 20.0
  - goal: {{position: [0.8, 0.0, 0.3], orientation: [1.0, 0.0, 0.0, 0.0]}}
    stop: {{threshold: 1.0e-3, hold_ticks: 50}}
    max_time: 1.0
controller: {{solver: qp, safety_distance: 0.05}}
runs:
  - {{name: nonlinear, controller: {{law: nonlinear}}}}
"""


def test_obstacles_across_processes_equal_the_pure_simulation(processes, tmp_path):
    """Issue 23: a scenario's obstacles reach the controller node (its obstacles_file): in
    lockstep the run around the pillar has the pure run's commands tick by tick (1e-9), keeps
    the safety distance (min_clearance in metrics.json), its bag verifies (the experiment checks
    it) and shows the obstacles (obstacle_markers); the goal inside the pillar is refused and
    the robot stays where it was."""
    from whole_body_control.records.bag_io import trajectory_from_bag

    path = tmp_path / "among_obstacles.yaml"
    path.write_text(AMONG_OBSTACLES.format(robot=CONFIG / "robot.yaml"))
    scenario = load_scenario(path)
    (pure,) = run_scenario(scenario)
    reached = pure.trajectory.phase_converged[0]
    assert reached is not None
    assert pure.trajectory.refused.startswith("the goal is inside an obstacle")
    out = tmp_path / "exp"
    got = run_experiment_cli(processes, out, str(path))["among_obstacles"]["nonlinear"]
    bag = out / "among_obstacles" / "nonlinear"
    traj = trajectory_from_bag(bag, period=0.01, q_min=None, q_max=None)
    # The ticks computed are the first goal's; the second is refused before any.
    assert len(traj.u_f) == reached
    np.testing.assert_allclose(np.array(traj.u_f), np.array(pure.trajectory.u_f[:reached]),
                               rtol=0, atol=1e-9)
    clear = np.array(pure.trajectory.clearance[:reached])
    assert got["min_clearance"] == pytest.approx(float(np.nanmin(clear)), abs=1e-9)
    assert got["min_clearance"] >= 0.05 - 1e-3
    # Refused, said so, and the robot still: its last base pose is where the first goal left it.
    reasons = [m.status[0].message for _t, _s, m in read_messages(bag, ["status"])]
    assert any("goal refused: the goal is inside an obstacle" in r for r in reasons)
    bases = [m.pose.position for _t, _s, m in read_messages(bag, ["base_pose"])]
    at_goal = np.array(pure.trajectory.q[reached - 1][:2])
    assert len(bases) > reached + 50
    np.testing.assert_allclose([bases[-1].x, bases[-1].y], at_goal, atol=1e-3)
    # (the first goal's last commands still move it by microns; then it stands still)
    last = np.array([[b.x, b.y] for b in bases[-50:]])
    np.testing.assert_array_equal(last, np.repeat(last[-1:], 50, axis=0))
    # The bag shows what the controller kept clear of, and records it for verify.
    (_t, _s, shown), *_ = read_messages(bag, ["obstacle_markers"])
    kinds = sorted(m.type for m in shown.markers)
    assert kinds == [1, 3]  # CUBE (the floor's square), CYLINDER
    assert len(json.loads(read_metadata(bag)["custom_data"]["obstacles"])) == 2
    # ... and the closest points (issue 23 item 5): lines from the robot to the pillar and the
    # floor, each ending on the obstacle's surface, never shorter than the run's clearance.
    lengths, on_surface = [], []
    for _t, _s, m in read_messages(bag, ["clearance_markers"]):
        for marker in m.markers:
            if marker.type != 5:  # LINE_LIST (the DELETEALL before it)
                continue
            ends = np.array([[p.x, p.y, p.z] for p in marker.points]).reshape(-1, 2, 3)
            lengths += list(np.linalg.norm(ends[:, 0] - ends[:, 1], axis=1))
            for end in ends[:, 1]:  # on the pillar (r 0.15 at (0.8, 0)) or on the floor
                on_surface.append(min(abs(np.hypot(end[0] - 0.8, end[1]) - 0.15),
                                      abs(end[2])))
    assert len(lengths) >= 10
    assert min(lengths) >= got["min_clearance"] - 1e-9
    assert max(on_surface) < 1e-9
