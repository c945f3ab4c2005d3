"""The MuJoCo plant (issue 22 item 2, pure simulation): the Stretch-like MJCF robot with
velocity servos on its wheels and joints, driven as the kinematic plant is."""

from __future__ import annotations

import numpy as np
import pytest

from whole_body_control import WholeBody, load_robot_config
from whole_body_control.config import ConfigError, default_config_dir
from whole_body_control.sim.mujoco_plant import MujocoPlant
from whole_body_control.sim.scenarios import load_scenario, rest_configuration, run_scenario

ROBOTS = default_config_dir() / "robots"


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
    ahead (1e-3 held 50 ticks) within its 40 s."""
    scenario = load_scenario("stretch_like_physics.yaml")
    assert scenario.plant["type"] == "mujoco"
    for run in run_scenario(scenario):
        assert run.metrics["final_error"] < 1e-3, run.name
        assert run.trajectory.converged_tick is not None, run.name


def test_a_plant_that_cannot_be_built_is_named(tmp_path):
    urdf_robot = WholeBody(load_robot_config(ROBOTS / "tiago_like.yaml"))
    with pytest.raises(ConfigError, match=r"needs an MJCF file"):
        MujocoPlant(urdf_robot, rest_configuration(urdf_robot))
    bad = tmp_path / "bad.yaml"
    bad.write_text((default_config_dir() / "scenarios" / "stretch_like_physics.yaml").read_text()
                   .replace("plant: {type: mujoco}", "plant: {type: gazebo}")
                   .replace("robot: robots/", f"robot: {ROBOTS}/"))
    with pytest.raises(ConfigError, match=r"plant must be a mapping with type one of "
                                          r"kinematic, mujoco"):
        load_scenario(bad)


def test_study_refuses_a_mujoco_scenario_in_one_line(tmp_path, capsys):
    """study's loop is the compiled kinematic one: it says so rather than run the kinematic
    plant in the scenario's place (experiment runs it with the mujoco_robot node:
    test_ros_system)."""
    from whole_body_control.tools import study

    assert study.main(["--scenario", "stretch_like_physics.yaml", "--output",
                       str(tmp_path / "s")]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "study runs the compiled kinematic loop only" in err
