"""The MuJoCo plant (issue 22 items 2 and 3, pure simulation): robots from their MJCF or URDF
(or a DH robot's own URDF) with velocity servos on their wheels and joints, driven as the
kinematic plant is, and what physics does to the controller (docs/physics.md)."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest

from whole_body_control import WholeBody, load_robot_config
from whole_body_control.config import ConfigError, default_config_dir
from whole_body_control.sim.mujoco_plant import MujocoPlant
from whole_body_control.sim.scenarios import load_scenario, rest_configuration, run_scenario

ROBOTS = default_config_dir() / "robots"
REPO = default_config_dir().parent


@pytest.fixture(scope="module")
def model():
    return WholeBody(load_robot_config(ROBOTS / "stretch_like.yaml"))


def test_the_plant_starts_where_asked_and_rests(model):
    q0 = rest_configuration(model) + np.array([0.3, -0.2, 0.5, 0, 0, 0, 0, 0])
    plant = MujocoPlant(model, q0)
    # Settled on the floor under zero commands: where it was put, to contact depth.
    np.testing.assert_allclose(plant.q, q0, atol=1e-4)
    for _ in range(100):
        plant.step(np.zeros(7), 0.01)
    np.testing.assert_allclose(plant.q, q0, atol=1e-4)  # gravity compensated, no creep


def test_the_servos_follow_the_commands(model):
    """Straight ahead at 3 rad/s per wheel and the lift at 0.05 m/s for 2 s: the wheels turn at
    the command, the base rolls at r w within 3 % (wheel-floor contact), the lift moves by the
    integrated command within 2 mm."""
    q0 = rest_configuration(model)
    plant = MujocoPlant(model, q0)
    wheels0 = plant.wheel_positions
    u = np.array([3.0, 3.0, 0.05, 0.0, 0.0, 0.0, 0.0])
    for _ in range(200):
        plant.step(u, 0.01)
    r = model.config.base.wheel_radius
    turned = plant.wheel_positions - wheels0
    np.testing.assert_allclose(turned, 6.0, rtol=0.02)  # the servo's lag from rest
    assert plant.body_speeds[0] == pytest.approx(3.0 * r, rel=0.03)
    assert abs(plant.q[3] - (q0[3] + 0.1)) < 2e-3  # 1.35 mm measured: a velocity servo
    travelled = np.hypot(plant.q[0] - q0[0], plant.q[1] - q0[1])
    assert travelled == pytest.approx(turned.mean() * r, rel=0.03)


def test_pi_wheel_servos_take_away_the_lag_a_turn_leaves():
    """tiago_like turning in place, its wheels commanded +-3 rad/s (docs/physics.md, "Moving
    goals": the P servo's lag in a turn): after 2 s the P servos' wheels turn measurably slower
    than commanded (the turn's scrub loads them); with the integral term
    (``wheel_integral``) the lag is under a tenth of that."""
    tiago = WholeBody(load_robot_config(ROBOTS / "tiago_like.yaml"))
    u = np.zeros(2 + tiago.n_arm)
    u[:2] = [3.0, -3.0]

    def lag(integral: float) -> float:
        plant = MujocoPlant(tiago, rest_configuration(tiago), wheel_integral=integral)
        for _ in range(200):
            plant.step(u, 0.01)
        before = plant.wheel_positions
        for _ in range(50):
            plant.step(u, 0.01)
        speed = (plant.wheel_positions - before) / 0.5
        return float(np.max(np.abs(speed - u[:2])))

    p_lag = lag(0.0)
    assert p_lag > 0.02
    assert lag(20.0) < 0.1 * p_lag


def test_a_command_beyond_the_servo_range_is_held_to_it(model):
    """The wheels' velocity servos take at most robot.base.wheel_speed_max."""
    plant = MujocoPlant(model, rest_configuration(model))
    wheels0 = plant.wheel_positions
    for _ in range(100):
        plant.step(np.array([50.0, 50.0, 0, 0, 0, 0, 0]), 0.01)
    speed = (plant.wheel_positions - wheels0) / 1.0
    assert np.all(speed <= model.config.base.wheel_speed_max + 1e-6)


@pytest.mark.slow
def test_both_laws_reach_a_goal_in_physics():
    """The shipped physics scenario: both laws, the kinematic plant's settings, reach the goal
    ahead and then the one beside the robot (1e-3 held 50 ticks, each within its 40 s)."""
    scenario = load_scenario("stretch_like_physics.yaml")
    assert scenario.plant["type"] == "mujoco"
    for run in run_scenario(scenario):
        assert run.metrics["final_error"] < 1e-3, run.name
        assert None not in run.trajectory.phase_converged, run.name
        assert len(run.trajectory.phase_converged) == 2


def test_a_plant_that_cannot_be_built_is_named(tmp_path):
    urdf_robot = WholeBody(load_robot_config(ROBOTS / "tiago_like.yaml"))
    with pytest.raises(ConfigError, match=r"the model must be an MJCF file \(.xml\)"):
        MujocoPlant(urdf_robot, rest_configuration(urdf_robot), ROBOTS / "tiago_like.urdf")
    bad = tmp_path / "bad.yaml"
    bad.write_text((default_config_dir() / "scenarios" / "stretch_like_physics.yaml").read_text()
                   .replace("plant: {type: mujoco}", "plant: {type: gazebo}")
                   .replace("robot: robots/", f"robot: {ROBOTS}/"))
    with pytest.raises(ConfigError, match=r"plant must be a mapping with type one of "
                                          r"kinematic, mujoco"):
        load_scenario(bad)


@pytest.mark.parametrize(("plant", "message"), [
    ("{type: mujoco, wheel_integral: 5}", None),
    ("{type: mujoco, wheel_integral: 0}", None),
    ("{type: mujoco}", None),  # the documented default: PI, 20 1/s
    ("{type: mujoco, wheel_integral: -1}", r"plant.wheel_integral must be a number >= 0"),
    ("{type: kinematic, wheel_integral: 5}", r"only a mujoco plant has wheel servos"),
    ("{type: mujoco, wheel_integrl: 5}", r"unknown key 'wheel_integrl'; allowed: type, model, "
                                         r"wheel_integral"),
])
def test_a_scenario_chooses_pi_wheel_servos(tmp_path, plant, message):
    """``plant: {wheel_integral: K}`` reaches the scenario's plant (and so simulate, study and
    experiment's mujoco_robot), 0 the P servos (the default is PI); a bad value or a misspelt
    key is one line naming it."""
    path = tmp_path / "pi.yaml"
    path.write_text((default_config_dir() / "scenarios" / "stretch_like_physics.yaml")
                    .read_text().replace("plant: {type: mujoco}", f"plant: {plant}")
                    .replace("robot: robots/", f"robot: {ROBOTS}/"))
    if message is not None:
        with pytest.raises(ConfigError, match=message):
            load_scenario(path)
        return
    scenario = load_scenario(path)
    wanted = float(plant.split(": ")[-1].rstrip("}")) if "integral" in plant else 20.0
    assert scenario.make_plant().wheel_integral == wanted
    from whole_body_control.tools.experiment import node_params

    (run,) = scenario.runs[:1]
    params = node_params(scenario, run, lockstep=True, bag=tmp_path / "bag",
                         goals_file=tmp_path / "goals.yaml", topics=None, max_time=None,
                         obstacles_file=None)
    assert params["mujoco_robot"]["wheel_integral"] == wanted


def test_study_runs_a_mujoco_scenario_and_refuses_a_plant_it_does_not_bring(tmp_path, capsys):
    """study runs a physics scenario's goals stepwise in MuJoCo (the compiled loop holds the
    kinematic plant); --plant against a scenario's own plant is refused in one line."""
    from whole_body_control.tools import study

    out = tmp_path / "s"
    assert study.main(["--scenario", "stretch_like_physics.yaml", "--law", "linear",
                       "--output", str(out)]) == 0
    table = (out / "study.md").read_text()
    assert "| law=linear | 2 | 100 % |" in table  # the goal ahead, the one beside
    capsys.readouterr()
    assert study.main(["--scenario", "thesis_comparison.yaml", "--plant", "mujoco",
                       "--output", str(out)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "thesis_comparison's plant is kinematic" in err


def _robot(name):
    return WholeBody(load_robot_config(None if name == "dh" else ROBOTS / f"{name}.yaml"))


#: The robots the plant builds: the DH robot (its own URDF), two URDFs, one MJCF.
PHYSICS_ROBOTS = ["dh", "default_from_urdf", "tiago_like", "stretch_like"]


@pytest.mark.parametrize("name", PHYSICS_ROBOTS)
def test_mujocos_body_poses_are_the_controllers_kinematics(name):
    """The model MuJoCo compiled (a URDF through MuJoCo's own reader, with the free base and
    casters added) puts the tip body where the controller's chain puts the end effector, to
    1e-9, at seeded configurations with the base anywhere."""
    from whole_body_control.model import dual_quaternion as dq
    from whole_body_control.model.urdf import EFFECTOR_FRAME

    model = _robot(name)
    plant = MujocoPlant(model, rest_configuration(model), settle=0.0)
    tip = plant.mj_model.body(model.config.tip_link or EFFECTOR_FRAME).id
    rng = np.random.default_rng(22)
    lo, hi = model.q_min, model.q_max
    for _ in range(10):
        q = np.concatenate((rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 1),
                            rng.uniform(np.maximum(lo, -3), np.minimum(hi, 3))))
        plant._place(q)
        x = model.fkm(q)
        np.testing.assert_allclose(plant.data.xpos[tip], dq.translation(x), atol=1e-9)
        r = dq.rotation(x)
        quat = plant.data.xquat[tip] * np.sign(np.dot(plant.data.xquat[tip], r))
        np.testing.assert_allclose(quat, r, atol=1e-9)


@pytest.mark.parametrize("name", ["dh", "stretch_like"])
def test_the_base_rolls_as_its_wheels_turn_while_they_accelerate(name):
    """The right wheel ramped at 12 rad/s^2 to 3 rad/s, the left held: the base turns as far as
    its wheels roll (r / 2b of the turned angle) within 10 %.  Without the rotor inertia the
    plant adds (a light wheel's velocity servo stiffer than the 2 ms step resolves) it turned
    80 % further."""
    model = _robot(name)
    plant = MujocoPlant(model, rest_configuration(model))
    u = np.zeros(2 + model.n_arm)
    turned = 0.0
    for k in range(55):
        u[0] = min(0.12 * k, 3.0)
        plant.step(u, 0.01)
        turned += u[0] * 0.01
    b = model.config.base
    expected = turned * b.wheel_radius / (2 * b.half_wheel_separation)
    assert plant.q[2] == pytest.approx(expected, rel=0.1)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["dh", "tiago_like", "stretch_like"])
def test_seeded_goals_are_reached_in_physics(name):
    """The first goal of each seeded set (ahead, any heading, behind; seed 2026, the study's)
    reached in MuJoCo within 60 s with the default settings, the kinematic plant's
    (docs/physics.md has the 50-goal sets)."""
    from whole_body_control import ControllerConfig
    from whole_body_control.tools.study import Case, fixed_goal_sets, run_case

    model = _robot(name)
    start = tuple(rest_configuration(model).tolist())
    config = ControllerConfig()
    for kind, goal in fixed_goal_sets(("ahead", "any-heading", "behind"), 1, 2026,
                                      model.config, start):
        result = run_case(Case(controller=config, robot=model.config, start=start,
                               plant="mujoco", group=kind, **goal))
        assert result["reached"] == 1.0, (name, kind, result["final_error"])
        assert result["peak_wheel_speed"] <= model.config.base.wheel_speed_max + 1e-9


def test_replanning_reaches_a_goal_physics_left_the_robot_off():
    """Stretch-like's third any-heading goal of the study's set (seed 2027): without replanning
    (plan_replan_time 0) the plan ends with the base off it in physics and feedback alone
    stalls (the error stays above 1e-2 for the whole 60 s); the default 3 s plans again from
    where the robot is and reaches it."""
    from whole_body_control import ControllerConfig
    from whole_body_control.sim.scenarios import goal_set
    from whole_body_control.tools.study import Case, run_case

    model = _robot("stretch_like")
    start = rest_configuration(model)
    q_goal = goal_set(model, start, "any-heading", 3, seed=2027)[2]
    case = Case(goal=tuple(model.fkm(q_goal).tolist()),
                controller=ControllerConfig(plan_replan_time=0.0), robot=model.config,
                start=tuple(start.tolist()), plant="mujoco")
    stalled = run_case(case)
    assert stalled["reached"] == 0.0
    assert stalled["final_error"] > 1e-2
    replanned = run_case(replace(case, controller=ControllerConfig()))  # the default: 3 s
    assert replanned["reached"] == 1.0


def test_a_controller_on_odometry_reaches_what_it_believes_and_misses_by_the_drift(tmp_path):
    """The base pose from wheel odometry (sensing: {source: odom}, the node's
    base_pose_source: odom): the controller converges on the pose it believes, and the true
    end effector ends off the goal by what the wheels slipped (docs/physics.md's table)."""
    from whole_body_control import ControllerConfig
    from whole_body_control.control import make_controller
    from whole_body_control.model import dual_quaternion as dq
    from whole_body_control.sim.runner import run_closed_loop
    from whole_body_control.sim.scenarios import goal_set

    model = _robot("tiago_like")
    start = rest_configuration(model)
    goal = model.fkm(goal_set(model, start, "any-heading", 1, seed=2026)[0])
    plant = MujocoPlant(model, start)
    traj = run_closed_loop(make_controller(model, ControllerConfig()), plant, goal,
                           max_time=30.0, odometry=True)
    believed = np.concatenate((plant.odometry_pose, plant.q[3:]))
    assert dq.error_norm(dq.pose_error(model.fkm(believed), goal)) < 1e-3
    slipped = np.hypot(*(plant.odometry_pose - plant.q[:3])[:2])
    assert slipped > 5e-3
    assert traj.goal_error[-1] > 1e-3  # the trajectory's error is the true one
    assert dq.error_norm(dq.pose_error(model.fkm(plant.q), goal)) > 1e-3
    # The run keeps where the controller saw the base beside the truth, and its animation
    # draws both.
    assert len(traj.q_seen) == len(traj.q)
    assert np.hypot(*(traj.q_seen[-1] - traj.q[-1][:3])[:2]) > 5e-3
    from PIL import Image

    from whole_body_control.report.animation import animate_run

    gif = animate_run(traj, model, tmp_path / "odom.gif", "odometry", max_frames=4)
    with Image.open(gif) as image:
        assert image.n_frames == 4


def test_a_scenario_takes_its_base_pose_from_odometry_or_a_tracker_not_both(tmp_path):
    text = (default_config_dir() / "scenarios" / "stretch_like_physics.yaml").read_text() \
        .replace("robot: robots/", f"robot: {ROBOTS}/")
    odom = tmp_path / "odom.yaml"
    odom.write_text(text + "sensing: {source: odom}\n")
    assert load_scenario(odom).odometry
    both = tmp_path / "both.yaml"
    both.write_text(text + "sensing: {source: odom, rate: 30.0}\n")
    with pytest.raises(ConfigError, match=r"source: odom takes no tracker keys \(rate\)"):
        load_scenario(both)
    wrong = tmp_path / "wrong.yaml"
    wrong.write_text(text + "sensing: {source: gps}\n")
    with pytest.raises(ConfigError, match=r"sensing.source must be tracker or odom"):
        load_scenario(wrong)


def test_a_urdf_whose_base_link_is_at_the_axle_stands_on_its_wheels_and_casters():
    """Many URDFs put base_link at the wheels' axle, not on the floor: the plant stands the
    base that high, with the casters it adds on the floor, and it rests where it was put."""
    from whole_body_control.config import robot_config_from_flat

    dh = load_robot_config(None)
    text = (REPO / "urdf" / "whole_body_robot.urdf").read_text()
    assert text.count(" 0.036\" rpy=\"0 0 0\"/><axis xyz=\"0 1 0\"/>") == 2  # wheel joints
    text = text.replace(" 0.036\" rpy=\"0 0 0\"/><axis xyz=\"0 1 0\"/>",
                        " 0\" rpy=\"0 0 0\"/><axis xyz=\"0 1 0\"/>")
    model = WholeBody(robot_config_from_flat({
        "robot.description": text, "robot.tip_link": "end_effector",
        "robot.arm.joint_names": list(dh.arm.joint_names),
        "robot.base.wheel_joint_names": ["right_wheel_joint", "left_wheel_joint"],
        "robot.base.wheel_speed_max": 13.9, "robot.base.wheel_acceleration_max": 25.0}))
    q0 = rest_configuration(model)
    plant = MujocoPlant(model, q0)
    for _ in range(100):
        plant.step(np.zeros(2 + model.n_arm), 0.01)
    np.testing.assert_allclose(plant.q, q0, atol=1e-4)
    assert plant.true_pose[2] == pytest.approx(model.config.base.wheel_radius, abs=1e-3)
    touching = {plant.mj_model.geom(g).name for c in plant.data.contact[:plant.data.ncon]
                for g in (c.geom1, c.geom2)}
    assert {"caster_front", "caster_back"} <= touching


@pytest.mark.slow
def test_tiago_like_tracks_a_tight_fast_circle_in_physics():
    """Issue 22 item 3: the start's end effector carried 0.3 m ahead, then a circle of 0.5 m at
    0.15 m/s (0.3 rad/s), nonlinear law, tiago_like in MuJoCo: below 1e-2 from 15 s on.  It was
    9.1e-2: the P wheel servos lagged their commands in the turn (the default servos are PI
    now) and the arm drifted into arm_1_joint's limit (the following posture keeps it off)."""
    from whole_body_control import ControllerConfig
    from whole_body_control.tools.study import Case, run_case

    tiago = WholeBody(load_robot_config(ROBOTS / "tiago_like.yaml"))
    start = tuple(rest_configuration(tiago).tolist())
    summary = run_case(Case(goal=None, motion=("circle", 0.15, 0.0, 0.5),
                            controller=ControllerConfig(law="nonlinear"), robot=tiago.config,
                            start=start, plant="mujoco"))
    assert summary["max_error_after_15s"] < 1e-2, summary
