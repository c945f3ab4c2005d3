"""Robots from their descriptions (issue 22 item 1): URDF and MJCF read into one chain kernel,
checked against independent implementations -- pinocchio for URDF (forward kinematics and the
joints' twist Jacobian), yourdfpy for URDF's forward kinematics, MuJoCo's own kinematics for
MJCF -- and the default robot's DH table against its own URDF."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from whole_body_control import WholeBody, load_robot_config
from whole_body_control.config import ConfigError, default_config_dir, robot_config_from_flat
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.sim.scenarios import rest_configuration

ROBOTS = default_config_dir() / "robots"
URDF_ROBOTS = ("default_from_urdf", "tiago_like")


def _model(name: str) -> WholeBody:
    return WholeBody(load_robot_config(ROBOTS / f"{name}.yaml"))


def _configurations(model: WholeBody, count: int, seed: int) -> list[np.ndarray]:
    rng = np.random.default_rng(seed)
    lo = np.where(np.isfinite(model.q_min), model.q_min, -np.pi)
    hi = np.where(np.isfinite(model.q_max), model.q_max, np.pi)
    return [np.concatenate((rng.uniform(-2, 2, 2), rng.uniform(-np.pi, np.pi, 1),
                            rng.uniform(lo, hi))) for _ in range(count)]


def _pose_matrix(x: np.ndarray) -> np.ndarray:
    T = np.eye(4)
    T[:3, :3] = np.array(dq.rotation_matrix_t(tuple(x.tolist()))).reshape(3, 3)
    T[:3, 3] = dq.translation(x)
    return T


def _base_matrix(q: np.ndarray) -> np.ndarray:
    c, s = np.cos(q[2]), np.sin(q[2])
    return np.array([[c, -s, 0, q[0]], [s, c, 0, q[1]], [0, 0, 1, 0], [0, 0, 0, 1]])


def test_the_default_robot_from_its_urdf_is_its_dh_table():
    dh, described = WholeBody(load_robot_config()), _model("default_from_urdf")
    assert described.config.description.endswith("whole_body_robot.urdf")
    assert described.config.base.wheel_radius == dh.config.base.wheel_radius  # the collision
    assert described.config.base.half_wheel_separation == pytest.approx(
        dh.config.base.half_wheel_separation, abs=1e-15)
    np.testing.assert_array_equal(described.q_min, dh.q_min)
    np.testing.assert_array_equal(described.joint_velocity_max, dh.joint_velocity_max)
    for q in _configurations(dh, 30, 1):
        a, b = dh.state(q), described.state(q)
        np.testing.assert_allclose(b.x, a.x, atol=1e-14)
        np.testing.assert_allclose(b.Xi, a.Xi, atol=1e-14)


@pytest.mark.parametrize("name", URDF_ROBOTS)
def test_urdf_robots_equal_pinocchio(name):
    """FK of the tip and the arm's twist Jacobian columns, base anywhere (pinocchio's planar
    root joint carries it), to 1e-12."""
    import pinocchio as pin

    model = _model(name)
    cfg = model.config
    robot = pin.buildModelFromXML(Path(cfg.description).read_text(), pin.JointModelPlanar())
    data = robot.createData()
    tip = robot.getFrameId(cfg.tip_link)
    for q in _configurations(model, 25, 2):
        pq = pin.neutral(robot)
        pq[:4] = q[0], q[1], np.cos(q[2]), np.sin(q[2])
        for name_, value in zip(cfg.arm.joint_names, q[3:], strict=True):
            pq[robot.joints[robot.getJointId(name_)].idx_q] = value
        pin.framesForwardKinematics(robot, data, pq)
        expected = data.oMf[tip].homogeneous
        np.testing.assert_allclose(_pose_matrix(model.fkm(q)), expected, atol=1e-12)
        J = pin.computeFrameJacobian(robot, data, pq, tip, pin.ReferenceFrame.WORLD)
        Xi = model.state(q).Xi
        for k, name_ in enumerate(cfg.arm.joint_names):
            col = J[:, robot.joints[robot.getJointId(name_)].idx_v]  # [v at the origin; w]
            np.testing.assert_allclose(Xi[3:, 3 + k], col[:3], atol=1e-12)
            np.testing.assert_allclose(Xi[:3, 3 + k], col[3:], atol=1e-12)


@pytest.mark.parametrize("name", URDF_ROBOTS)
def test_urdf_robots_equal_yourdfpy(name, tmp_path):
    """yourdfpy moves a prismatic joint by its axis as written; URDF means the unit axis
    (pinocchio and this package normalise it): its copy of the file gets the torso's axis
    written as a unit vector."""
    import yourdfpy

    model = _model(name)
    cfg = model.config
    copy = tmp_path / "robot.urdf"
    copy.write_text(Path(cfg.description).read_text().replace('<axis xyz="0 0 2"/>',
                                                              '<axis xyz="0 0 1"/>'))
    urdf = yourdfpy.URDF.load(str(copy), build_scene_graph=True, load_meshes=False)
    for q in _configurations(model, 10, 3):
        urdf.update_cfg({n: float(v) for n, v in zip(cfg.arm.joint_names, q[3:], strict=True)})
        expected = _base_matrix(q) @ urdf.get_transform(cfg.tip_link, cfg.base_link)
        np.testing.assert_allclose(_pose_matrix(model.fkm(q)), expected, atol=1e-12)


def test_mjcf_robot_equals_mujoco():
    """The Stretch-like MJCF: MuJoCo's pose of the tip body and its Jacobian (the point
    velocity of the body's origin and the angular velocity) with the free joint anywhere."""
    import mujoco

    model = _model("stretch_like")
    cfg = model.config
    mj = mujoco.MjModel.from_xml_path(cfg.description)
    data = mujoco.MjData(mj)
    tip = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_BODY, cfg.tip_link)
    free = mj.jnt_qposadr[mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, "base_free")]
    for q in _configurations(model, 25, 4):
        data.qpos[:] = mj.qpos0
        data.qpos[free:free + 7] = [q[0], q[1], 0.0, np.cos(q[2] / 2), 0, 0, np.sin(q[2] / 2)]
        for name_, value in zip(cfg.arm.joint_names, q[3:], strict=True):
            j = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, name_)
            data.qpos[mj.jnt_qposadr[j]] = value
        mujoco.mj_kinematics(mj, data)
        mujoco.mj_comPos(mj, data)
        x = model.fkm(q)
        np.testing.assert_allclose(dq.translation(x), data.xpos[tip], atol=1e-12)
        np.testing.assert_allclose(_pose_matrix(x)[:3, :3], data.xmat[tip].reshape(3, 3),
                                   atol=1e-12)
        jacp, jacr = np.zeros((3, mj.nv)), np.zeros((3, mj.nv))
        mujoco.mj_jacBody(mj, data, jacp, jacr, tip)
        Xi = model.state(q).Xi
        for k, name_ in enumerate(cfg.arm.joint_names):
            j = mujoco.mj_name2id(mj, mujoco.mjtObj.mjOBJ_JOINT, name_)
            w, v = jacr[:, mj.jnt_dofadr[j]], jacp[:, mj.jnt_dofadr[j]]
            np.testing.assert_allclose(Xi[:3, 3 + k], w, atol=1e-12)
            # Xi's moment is the velocity of the point at the world origin: v - w x p.
            np.testing.assert_allclose(Xi[3:, 3 + k], v - np.cross(w, data.xpos[tip]),
                                       atol=1e-12)


def test_the_descriptions_give_limits_and_wheels():
    tiago, stretch = _model("tiago_like"), _model("stretch_like")
    assert tiago.arm.kinds[0] == "prismatic"
    assert tiago.n_arm == 8
    assert tiago.q_max[0] == 0.35  # the torso's <limit>
    assert tiago.joint_velocity_max[0] == 0.07
    assert tiago.config.base.wheel_radius == 0.0985  # the wheels' collision cylinders
    assert tiago.config.base.half_wheel_separation == pytest.approx(0.2022, abs=1e-15)
    assert stretch.arm.kinds[:2] == ("prismatic", "prismatic")
    np.testing.assert_array_equal(stretch.q_min, [0.0, 0.0, -1.75, -1.57, -3.0])  # MJCF ranges
    assert stretch.config.base.wheel_radius == 0.0508
    assert stretch.config.base.half_wheel_separation == pytest.approx(0.17, abs=1e-15)


def test_a_locked_joint_is_held_at_its_value():
    """arm_7_joint left out of the controlled joints and locked at 0.4: the chain's tip is where
    the full chain puts it with that joint at 0.4."""
    from whole_body_control.config import load_yaml

    flat = load_yaml(ROBOTS / "tiago_like.yaml")
    full = _model("tiago_like")
    names = list(full.config.arm.joint_names)
    flat["robot.arm.joint_names"] = names[:-1]
    flat["robot.arm.joint_acceleration_max"] = flat["robot.arm.joint_acceleration_max"][:-1]
    flat["robot.locked_joints.arm_7_joint"] = 0.4
    locked = WholeBody(robot_config_from_flat(flat, ROBOTS))
    assert locked.n_arm == 7
    for q in _configurations(locked, 5, 5):
        np.testing.assert_allclose(locked.fkm(q), full.fkm(np.append(q, 0.4)), atol=1e-14)


def _flat(**changes):
    from whole_body_control.config import load_yaml

    flat = load_yaml(ROBOTS / "tiago_like.yaml")
    flat.update(changes)
    return flat


@pytest.mark.parametrize(("changes", "message"), [
    ({"robot.tip_link": "hand"}, r"no link 'hand'"),
    ({"robot.tip_link": "gripper_right_finger_link",
      "robot.arm.joint_names": ["torso_lift_joint", "gripper_right_finger_joint"],
      "robot.arm.joint_acceleration_max": [1.0, 1.0]}, r"mimics or is coupled"),
    ({"robot.arm.joint_names": ["arm_1_joint", "torso_lift_joint"],
      "robot.arm.joint_acceleration_max": [1.0, 1.0]}, r"must follow the chain"),
    ({"robot.arm.joint_names": ["head_1_joint"], "robot.arm.joint_acceleration_max": [1.0]},
     r"'head_1_joint' is not a movable joint between 'base_link' and 'arm_tool_link'"),
    ({"robot.locked_joints.arm_1_joint": 0.2}, r"'arm_1_joint' is a controlled joint"),
    ({"robot.base.wheel_joint_names": ["wheel_right_joint", "caster_joint"]},
     r"no joint 'caster_joint'"),
    ({"robot.arm.dh_a": [0.1]}, r"has no DH table"),
    ({"robot.description": "missing.urdf"}, r"no file .*missing.urdf"),
    ({"robot.tip_link": None}, r"robot.tip_link: a robot from a description needs the link"),
    ({"robot.base.wheel_speed_max": None}, r"missing robot parameter robot.base.wheel_speed_max"),
    ({"robot.collision.link_radii": [0.03] * 8 + [-0.01]},
     r"robot.collision.link_radii must be radii >= 0"),
    ({"robot.collision.link_radii": "thick"},
     r"robot.collision.link_radii must be a list of 9 radii"),
    ({"robot.collision.floor": "yes"}, r"robot.collision.floor must be true or false"),
])
def test_a_bad_description_or_key_is_named(changes, message):
    flat = {k: v for k, v in _flat(**changes).items() if v is not None}  # None: key left out
    with pytest.raises(ConfigError, match=message):
        robot_config_from_flat(flat, ROBOTS)


def test_urdf_text_and_faults_in_it(tmp_path):
    text = (ROBOTS / "tiago_like.urdf").read_text()
    # /robot_description's string works as the file does.
    from_text = robot_config_from_flat(_flat(**{"robot.description": text}))
    assert WholeBody(from_text).fkm(np.zeros(11)).tolist() == \
        _model("tiago_like").fkm(np.zeros(11)).tolist()
    bad = text.replace('<origin xyz="0 0 0.597"/>', '<origin xyz="0 0.597"/>')
    with pytest.raises(ConfigError, match=r"joint 'torso_lift_joint' <origin xyz> must be 3"):
        robot_config_from_flat(_flat(**{"robot.description": bad}))
    no_velocity = tmp_path / "no_velocity.yaml"
    no_velocity.write_text((ROBOTS / "stretch_like.yaml").read_text().replace(
        "    joint_velocity_max: [0.15, 0.15, 1.5, 1.5, 1.5]\n", "").replace(
        "description: stretch_like.xml", f"description: {ROBOTS / 'stretch_like.xml'}"))
    with pytest.raises(ConfigError, match=r"gives no velocity limit for joint_lift"):
        load_robot_config(no_velocity)


@pytest.mark.slow
@pytest.mark.parametrize("name", ["tiago_like", "stretch_like"])
def test_described_robots_reach_seeded_goals(name):
    """Both laws drive the described robots (prismatic joints, off-axis origins) to seeded goals
    ahead, at any heading and behind, with the default settings, in the compiled closed loop."""
    from whole_body_control.tools.study import cases_for, fixed_goal_sets, grid_cells, run_cases

    model = _model(name)
    start = tuple(rest_configuration(model).tolist())
    from whole_body_control.config import load_controller_config

    base = load_controller_config()
    goals = fixed_goal_sets(["ahead", "any-heading", "behind"], 4, 11, model.config, start)
    cases = cases_for(goals, grid_cells(["nonlinear", "linear"], {}), base, model.config,
                      threshold=1e-3, max_time=60.0, start=start)
    results = run_cases(cases, workers=1)
    reached = [r["reached"] for r in results]
    assert np.mean(reached) == 1.0, [(c.group, c.cell, r["final_error"])
                                     for c, r in zip(cases, results, strict=True)
                                     if not r["reached"]]


#: A small arm whose links carry collision geometry of every kind URDF has (its comment).
COLLIDING_URDF = Path(__file__).parent / "data" / "colliding_arm.urdf"


def _colliding(tmp_path, **collision):
    (tmp_path / "colliding.urdf").write_text(COLLIDING_URDF.read_text())
    flat = {"robot.description": "colliding.urdf", "robot.base_link": "base_link",
            "robot.tip_link": "tip", "robot.arm.joint_names": ["j1", "j2", "j3"],
            "robot.base.wheel_joint_names": ["wheel_right_joint", "wheel_left_joint"],
            "robot.base.wheel_speed_max": 5.0,
            **{f"robot.collision.{k}": v for k, v in collision.items()}}
    return WholeBody(robot_config_from_flat(flat, tmp_path))


def test_link_capsules_hold_the_urdfs_collision_geometry(tmp_path):
    """Issue 23 item 3: each link's capsule radius comes from the URDF's collision geometry.
    yourdfpy (an independent parser and forward kinematics, test-only) places every shape's
    surface (trimesh's primitives: box corners, 256-sided cylinders, spheres) at seeded
    configurations: no point is farther from its capsule's segment (robot_points_t) than the
    capsule's radius, and the farthest comes within 3 mm of it (the capsule is not loose).
    The prismatic link's capsule holds over its whole range; a mesh adds nothing, and the last
    capsule (to the tool point), which stands for no link, keeps link_radius."""
    import trimesh
    import yourdfpy

    from whole_body_control.model.collision import robot_points_t

    model = _colliding(tmp_path, link_radius=0.01)
    radii = model.config.collision.link_radii
    assert len(radii) == 4
    assert radii[3] == 0.01
    urdf = yourdfpy.URDF.load(str(tmp_path / "colliding.urdf"), build_scene_graph=True,
                              load_meshes=False)
    groups = {0: ["l1", "l1_cover"], 1: ["l2"], 2: ["l3"]}  # the links each capsule holds
    rng = np.random.default_rng(5)
    farthest = np.zeros(3)
    for _ in range(30):
        q = np.concatenate((rng.normal(0.0, 0.5, 2), rng.uniform(-np.pi, np.pi, 1),
                            rng.uniform(model.q_min, model.q_max)))
        urdf.update_cfg({n: float(v) for n, v in zip(model.config.arm.joint_names, q[3:],
                                                     strict=True)})
        P, _ = robot_points_t(q, model.kinematics)
        for c, links in groups.items():
            a, b = P[c], P[c + 1]
            for link in links:
                for collision in urdf.link_map[link].collisions:
                    g = collision.geometry
                    if g.box is not None:
                        mesh = trimesh.creation.box(extents=g.box.size)
                    elif g.cylinder is not None:
                        mesh = trimesh.creation.cylinder(radius=g.cylinder.radius,
                                                         height=g.cylinder.length, sections=256)
                    elif g.sphere is not None:
                        mesh = trimesh.creation.icosphere(subdivisions=4, radius=g.sphere.radius)
                    else:
                        continue  # the mesh
                    origin = np.eye(4) if collision.origin is None else collision.origin
                    pose = _base_matrix(q) @ urdf.get_transform(link, "base_link") @ origin
                    pts = trimesh.transform_points(mesh.vertices, pose)
                    ab = b - a
                    t = np.clip((pts - a) @ ab / (ab @ ab), 0.0, 1.0)
                    d = np.linalg.norm(pts - (a + t[:, None] * ab), axis=1).max()
                    assert d <= radii[c] + 1e-9, (c, link, d, radii[c])
                    farthest[c] = max(farthest[c], d)
    np.testing.assert_array_less(radii[:3] - farthest, 3e-3)


def test_link_radii_from_the_robot_file_and_their_distances(tmp_path):
    """``robot.collision.link_radii`` in the robot file overrides the geometry's; a list of the
    wrong length is named in one line.  The distance rows take each capsule's own radius: a
    part's distance to the floor is the bare segment's less its radius."""
    from whole_body_control.model.collision import FLOOR_ROW, distance_rows_t

    given = [0.02, 0.05, 0.08, 0.11]
    model = _colliding(tmp_path, link_radii=given)
    assert model.config.collision.link_radii == tuple(given)
    bare = _colliding(tmp_path, link_radii=[0.0] * 4, tool_radius=0.0)
    q = np.array([0.0, 0.0, 0.0, 0.3, 0.4, 0.1])
    d, _, part, _ = distance_rows_t(q, model.kinematics, model.collision, FLOOR_ROW[None, :],
                                    10.0)
    d0, _, part0, _ = distance_rows_t(q, bare.kinematics, bare.collision, FLOOR_ROW[None, :],
                                      10.0)
    assert list(part) == list(part0)
    assert len(part) >= 3
    for j, a, b in zip(part, d, d0, strict=True):
        want = model.config.collision.tool_radius if j == 5 else given[j - 1]
        assert b - a == pytest.approx(want, abs=1e-12), j
    with pytest.raises(ConfigError, match=r"robot.collision.link_radii must have 4 entries"):
        _colliding(tmp_path, link_radii=[0.02, 0.05])


def test_a_shape_without_its_size_is_not_measured(tmp_path):
    """A cylinder with no length (or a box with no size) cannot bound its link: it counts as a
    mesh, and its capsule keeps link_radius (it used to end the robot's load in an
    IndexError)."""
    from whole_body_control.description import read_description

    text = COLLIDING_URDF.read_text().replace(
        '<cylinder radius="0.04" length="0.3"/>', '<cylinder radius="0.04"/>').replace(
        '<box size="0.05 0.12 0.08"/>', '<box/>')
    desc = read_description(text)
    assert [s.kind for s in desc.shapes["l1"]] == ["mesh", "mesh"]
    assert [s.kind for s in desc.shapes["l1_cover"]] == ["mesh"]
    (tmp_path / "colliding.urdf").write_text(text)
    flat = {"robot.description": "colliding.urdf", "robot.base_link": "base_link",
            "robot.tip_link": "tip", "robot.arm.joint_names": ["j1", "j2", "j3"],
            "robot.base.wheel_joint_names": ["wheel_right_joint", "wheel_left_joint"],
            "robot.base.wheel_speed_max": 5.0, "robot.collision.link_radius": 0.01}
    radii = robot_config_from_flat(flat, tmp_path).collision.link_radii
    assert radii[0] == 0.01
    # the other links' shapes are read as from the whole file
    whole = tmp_path / "whole"
    whole.mkdir()
    assert radii[1:] == _colliding(whole, link_radius=0.01).config.collision \
        .link_radii[1:]
