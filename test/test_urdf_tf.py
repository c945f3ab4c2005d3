"""The robot model for RViz and Foxglove (issue 13, items 3 and 4): the URDF generated from the
robot config, and the transform tree, checked against the controller's kinematics."""

from __future__ import annotations

import io
from pathlib import Path

import numpy as np
import pytest
import yourdfpy

from whole_body_control import dual_quaternion as dq
from whole_body_control.config import load_robot_config
from whole_body_control.kinematics import WholeBody
from whole_body_control.tf_tree import dynamic_transforms, frame_poses, static_transforms
from whole_body_control.urdf import robot_urdf

REPO = Path(__file__).resolve().parents[1]


def matrix(x: np.ndarray) -> np.ndarray:
    """4x4 homogeneous transform of a unit dual quaternion (an independent conversion)."""
    w, a, b, c = x[:4]
    R = np.array([[1 - 2 * (b * b + c * c), 2 * (a * b - w * c), 2 * (a * c + w * b)],
                  [2 * (a * b + w * c), 1 - 2 * (a * a + c * c), 2 * (b * c - w * a)],
                  [2 * (a * c - w * b), 2 * (b * c + w * a), 1 - 2 * (a * a + b * b)]])
    T = np.eye(4)
    T[:3, :3], T[:3, 3] = R, dq.translation(x)
    return T


@pytest.mark.parametrize("robot", ["robot.yaml", "robot_thesis_real_limits.yaml"])
def test_the_urdf_has_the_models_forward_kinematics(robot):
    config = load_robot_config(REPO / "config" / robot)
    model = WholeBody(config)
    urdf = yourdfpy.URDF.load(io.StringIO(robot_urdf(config)), load_meshes=False)
    assert set(urdf.actuated_joint_names) == {*config.arm.joint_names,
                                              *config.base.wheel_joint_names}
    for name, lo, hi in zip(config.arm.joint_names, config.arm.joint_position_min,
                            config.arm.joint_position_max, strict=True):
        limit = urdf.joint_map[name].limit
        assert (limit.lower, limit.upper) == (lo, hi)
    rng = np.random.default_rng(50)
    for _ in range(50):
        q = np.concatenate((rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 1),
                            rng.uniform(model.q_min, model.q_max)))
        urdf.update_cfg({n: float(v) for n, v in zip(config.arm.joint_names, q[3:],
                                                      strict=True)})
        in_base = urdf.get_transform("end_effector", "base_link")
        c, s = np.cos(q[2]), np.sin(q[2])
        base = np.array([[c, -s, 0, q[0]], [s, c, 0, q[1]], [0, 0, 1, 0], [0, 0, 0, 1]])
        np.testing.assert_allclose(base @ in_base, matrix(model.fkm(q)), atol=1e-9)


def test_the_installed_urdf_is_the_generated_one():
    shipped = (REPO / "urdf" / "whole_body_robot.urdf").read_text()
    assert shipped == robot_urdf(load_robot_config()), \
        "urdf/whole_body_robot.urdf is stale: run `urdf --output urdf/whole_body_robot.urdf`"


def test_the_transform_tree_composes_to_the_models_poses():
    model = WholeBody(load_robot_config())
    rng = np.random.default_rng(3)
    urdf = yourdfpy.URDF.load(io.StringIO(robot_urdf(model.config)), load_meshes=False)
    names = [c for _p, c, _x in [*static_transforms(model), *dynamic_transforms(
        model, np.zeros(model.dof))]]
    assert len(names) == len(set(names))  # a tree: every frame has one parent
    for _ in range(20):
        q = np.concatenate((rng.uniform(-2, 2, 3), rng.uniform(model.q_min, model.q_max)))
        wheels = rng.uniform(-5, 5, 2)
        poses = frame_poses(model, q, wheels)
        np.testing.assert_allclose(matrix(poses["end_effector"]), matrix(model.fkm(q)),
                                   atol=1e-12)
        # every URDF link sits where the tree puts it
        urdf.update_cfg({**{n: float(v) for n, v in zip(model.config.arm.joint_names, q[3:],
                                                         strict=True)},
                         **dict(zip(model.config.base.wheel_joint_names, map(float, wheels),
                                    strict=True))})
        base = matrix(poses["base_link"])
        for link in urdf.link_map:
            np.testing.assert_allclose(base @ urdf.get_transform(link, "base_link"),
                                       matrix(poses[link]), atol=1e-9, err_msg=link)
