"""Issue 23 items 2, 3 and the QP's obstacle rows: obstacles, the robot's collision model, the
distances and their Jacobians (against brute force and finite differences), and the QP solve
keeping the robot clear of a wall and a table."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

from whole_body_control.config import ConfigError
from whole_body_control.model import WholeBody
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import (
    ObstacleError,
    closest_points,
    distance_rows_t,
    obstacle_rows,
    obstacles_at,
    point_distance_t,
    robot_points_t,
    segment_distance_t,
)
from whole_body_control.sim.scenarios import load_scenario, run_scenario

MODEL = WholeBody.from_yaml()
OBSTACLES = [
    {"type": "sphere", "center": [0.4, 0.1, 0.4], "radius": 0.1},
    {"type": "cylinder", "center": [0.5, -0.3], "radius": 0.15},
    {"type": "box", "center": [0.6, 0.0, 0.2], "size": [0.3, 0.5, 0.4], "yaw": 0.4},
    {"type": "plane", "point": [0.0, 0.0, 0.0], "normal": [0.0, 0.0, 1.0]},
    {"type": "plane", "point": [0.8, 0.0, 0.0], "normal": [-1.0, 0.0, 0.2]},
]
ROWS = obstacle_rows(OBSTACLES)


def _brute_distance(p: np.ndarray, entry: dict) -> float:
    """Signed distance from ``p`` to an obstacle, written out independently of the kernels."""
    kind = entry["type"]
    if kind == "sphere":
        return float(np.linalg.norm(p - entry["center"]) - entry["radius"])
    if kind == "cylinder":
        return float(np.linalg.norm(p[:2] - entry["center"]) - entry["radius"])
    if kind == "plane":
        n = np.asarray(entry["normal"], float)
        return float((p - entry["point"]) @ n / np.linalg.norm(n))
    c, s = np.cos(entry["yaw"]), np.sin(entry["yaw"])
    R = np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])
    local = R.T @ (p - entry["center"])
    half = 0.5 * np.asarray(entry["size"], float)
    outside = np.linalg.norm(np.maximum(np.abs(local) - half, 0.0))
    return float(outside if outside > 0 else np.max(np.abs(local) - half))


def test_point_and_segment_distances_match_brute_force():
    rng = np.random.default_rng(3)
    for row, entry in zip(ROWS, OBSTACLES, strict=True):
        for _ in range(200):
            p = rng.normal(0.5, 0.5, 3)
            d, n = point_distance_t(p, row)
            assert d == pytest.approx(_brute_distance(p, entry), abs=1e-12)
            assert np.linalg.norm(n) == pytest.approx(1.0)
        for _ in range(50):
            a, b = rng.normal(0.5, 0.5, 3), rng.normal(0.5, 0.5, 3)
            d, t, _ = segment_distance_t(a, b, row)
            ts = np.linspace(0.0, 1.0, 4001)
            brute = min(_brute_distance(a + s * (b - a), entry) for s in ts)
            assert d == pytest.approx(brute, abs=2e-4)  # the grid's own spacing
            assert d <= brute + 1e-9  # never above the sampled minimum
            assert _brute_distance(a + t * (b - a), entry) == pytest.approx(d, abs=1e-12)


def test_the_robots_points_are_its_frames_and_their_jacobians_are_the_derivatives():
    rng = np.random.default_rng(4)
    for _ in range(10):
        q = MODEL.rest_configuration() + rng.normal(0.0, 0.5, MODEL.dof)
        P, JP = robot_points_t(q, MODEL.kinematics)
        # the first joint frame, the frames after each joint (the chain's own frames), the tool
        base = dq.mult(dq.dual_quaternion_from_translation_rotation(
            np.array([q[0], q[1], 0.0]), dq.rotation_quaternion(q[2], np.array([0, 0, 1.0]))),
            dq.mult(MODEL.x_b_m, MODEL.arm.origin))
        frames = [dq.translation(dq.mult(base, f)) for f in MODEL.arm.frames(q[3:])]
        np.testing.assert_allclose(P[:-1], frames, atol=1e-12)
        np.testing.assert_allclose(P[-1], dq.translation(MODEL.fkm(q)), atol=1e-12)
        h = 1e-6
        for i in range(MODEL.dof):
            e = np.zeros(MODEL.dof)
            e[i] = h
            fd = (robot_points_t(q + e, MODEL.kinematics)[0]
                  - robot_points_t(q - e, MODEL.kinematics)[0]) / (2 * h)
            np.testing.assert_allclose(JP[:, :, i], fd, atol=1e-8)


def test_distance_jacobians_are_the_derivatives_of_the_distances():
    """Against central differences, at configurations where every part is clear of every
    obstacle (where the controller works: inside one the distance has kinks)."""
    rng = np.random.default_rng(5)
    checked = 0
    while checked < 15:
        q = MODEL.rest_configuration() + rng.normal(0.0, 0.5, MODEL.dof)
        D, J, part, _ = distance_rows_t(q, MODEL.kinematics, MODEL.collision, ROWS, 10.0)
        keep = D > 0.01
        if keep.sum() < 10:
            continue
        h = 1e-7
        for i in range(MODEL.dof):
            e = np.zeros(MODEL.dof)
            e[i] = h
            Dp, _, pp, _ = distance_rows_t(q + e, MODEL.kinematics, MODEL.collision, ROWS, 10.0)
            Dm, _, pm, _ = distance_rows_t(q - e, MODEL.kinematics, MODEL.collision, ROWS, 10.0)
            assert np.array_equal(pp, part)
            assert np.array_equal(pm, part)
            fd = (Dp - Dm) / (2 * h)
            np.testing.assert_allclose(J[keep, i], fd[keep], atol=1e-5)
        checked += 1


def test_a_moving_obstacles_rate_is_the_time_derivative_of_the_distance():
    """The distance's rate from an obstacle's own motion (the QP's feed-forward) against
    central differences in time of the distance to the obstacle moved along its velocity."""
    moving = [dict(e, velocity=[0.3, -0.2, 0.1]) for e in OBSTACLES]
    rows = obstacle_rows(moving)
    assert np.array_equal(obstacles_at(rows, 0.0), rows)
    q = MODEL.rest_configuration() + 0.2
    D, _, part, rate = distance_rows_t(q, MODEL.kinematics, MODEL.collision, rows, 10.0)
    assert np.any(rate != 0.0)
    h = 1e-6
    Dp, _, pp, _ = distance_rows_t(q, MODEL.kinematics, MODEL.collision,
                                   obstacles_at(rows, h), 10.0)
    Dm, _, pm, _ = distance_rows_t(q, MODEL.kinematics, MODEL.collision,
                                   obstacles_at(rows, -h), 10.0)
    assert np.array_equal(pp, part)
    assert np.array_equal(pm, part)
    keep = D > 0.01
    np.testing.assert_allclose(rate[keep], ((Dp - Dm) / (2 * h))[keep], atol=1e-6)
    # a still obstacle: no rate, and obstacles_at leaves it where it is
    still = distance_rows_t(q, MODEL.kinematics, MODEL.collision, ROWS, 10.0)[3]
    assert not np.any(still)
    assert obstacles_at(ROWS, 5.0) is ROWS
    # a cylinder's radius stays its radius when it moves
    assert obstacles_at(rows, 2.0)[1, 3] == rows[1, 3]


def test_the_closest_points_lie_on_both_surfaces_at_the_distance():
    """Issue 23 item 5 (what markers and animations show): each pair's point on the robot lies
    on its part's capsule surface (sampled along the segment), the one on the obstacle on the
    obstacle's surface (the brute-force distance above: 0), and they are the pair's distance
    apart; the pairs are the QP's rows.  A box the segment is inside has no such point pair (its
    gradient there is a face's)."""
    rng = np.random.default_rng(8)
    kin, collision = MODEL.kinematics, MODEL.collision
    ts = np.linspace(0.0, 1.0, 20001)
    checked = 0
    for _ in range(40):
        q = np.concatenate((rng.normal(0.0, 0.2, 2), rng.uniform(-np.pi, np.pi, 1),
                            rng.uniform(MODEL.q_min, MODEL.q_max)))
        P, _ = robot_points_t(q, kin)
        for row, entry in zip(ROWS, OBSTACLES, strict=True):
            pairs = closest_points(q, kin, collision, row[None, :], 0.3)
            D, _, part, _ = distance_rows_t(q, kin, collision, row[None, :], 0.3)
            assert sorted((int(j), round(float(d), 12)) for j, d in zip(part, D, strict=True)) \
                == sorted((j, round(d, 12)) for j, _, _, d in pairs)
            for j, on_robot, on_obstacle, d in pairs:
                if entry["type"] == "box" and d < 0:
                    continue
                a, b = _segment(q, P, j)
                along = np.linalg.norm(on_robot - (a + ts[:, None] * (b - a)), axis=1).min()
                assert along == pytest.approx(_radius(j, P), abs=1e-6)
                assert _brute_distance(on_obstacle, entry) == pytest.approx(0.0, abs=1e-9)
                assert np.linalg.norm(on_robot - on_obstacle) == pytest.approx(abs(d),
                                                                               abs=1e-9)
                checked += 1
    assert checked > 100


def _segment(q, P, j):
    n_pts = P.shape[0]
    if j == 0:
        return np.array([q[0], q[1], 0.0]), np.array([q[0], q[1], MODEL.collision[1]])
    i0 = j - 1 if j < n_pts else n_pts - 1
    return P[i0], P[i0 + 1 if j < n_pts else n_pts - 1]


def _radius(j, P):
    c = MODEL.config.collision
    return c.base_radius if j == 0 else (c.radii(MODEL.n_arm)[j - 1] if j < P.shape[0]
                                         else c.tool_radius)


def test_the_base_against_the_floor_is_left_out_and_parts_are_named():
    """The base stands on the floor: a distance it cannot change is no row of the program;
    nor is a link's whose nearest point is one no joint can raise or lower (the first two
    links, from the mount up the vertical first joint)."""
    q = MODEL.rest_configuration()
    floor = obstacle_rows([OBSTACLES[3]])
    D, J, part, _ = distance_rows_t(q, MODEL.kinematics, MODEL.collision, floor, 10.0)
    assert set(part) == set(range(3, MODEL.n_arm + 3))  # the later links, and the tool
    assert np.all(D > 0.0)
    assert np.all(np.linalg.norm(J, axis=1) > 1e-9)


@pytest.mark.parametrize("xy", [(1.2, 0.05), (1.1, 0.25), (0.9, -0.3), (0.6, 0.1), (1.3, 0.5)])
def test_a_base_under_a_table_is_inside_it_and_its_way_out_is_sideways(xy):
    """A box that spans part of the base's height (a table 0.2 m high) is met sideways: the
    base's distance is its footprint's (a box of the same plan and any height, brute force),
    negative deep inside, with the horizontal gradient of finite differences.  The base's own
    segment put one far under the table through its top: a vertical gradient, a pair left out,
    and plans that drove the base through the table (bench/constraints.py)."""
    table = {"type": "box", "center": [1.25, 0.0, 0.1], "size": [0.6, 0.8, 0.2], "yaw": 0.3}
    rows = obstacle_rows([table])
    prism = dict(table, size=[0.6, 0.8, 1e3])
    q = MODEL.rest_configuration()
    q[:2] = xy

    def base_row(q):
        D, J, part, _ = distance_rows_t(q, MODEL.kinematics, MODEL.collision, rows, 10.0)
        assert part[0] == 0, part  # the base's pair is there
        return D[0], J[0]

    d, g = base_row(q)
    expected = _brute_distance(np.array([xy[0], xy[1], 0.05]), prism)
    assert d == pytest.approx(expected - MODEL.config.collision.base_radius, abs=1e-12)
    h = 1e-7
    for i in (0, 1):
        e = np.zeros(MODEL.dof)
        e[i] = h
        assert g[i] == pytest.approx((base_row(q + e)[0] - base_row(q - e)[0]) / (2 * h),
                                     abs=1e-6)
    assert np.all(g[2:] == 0.0)
    # A shelf above the base (0.45-0.55 m up) never meets it: under it no pair of the base (a
    # distance the base cannot change), beside it a positive one.
    shelf = obstacle_rows([dict(table, center=[1.25, 0.0, 0.5], size=[0.6, 0.8, 0.1])])
    D, _, part, _ = distance_rows_t(q, MODEL.kinematics, MODEL.collision, shelf, 10.0)
    assert np.all(D[part == 0] > 0.0)
    if expected < 0.0:
        assert 0 not in part


@pytest.mark.parametrize(("entry", "message"), [
    ({"type": "cone"}, "type must be one of sphere, cylinder, box, plane"),
    ({"type": "sphere", "center": [0, 0], "radius": 0.1}, "center must be 3 finite numbers"),
    ({"type": "box", "center": [0, 0, 0], "size": [1, -1, 1]}, "size must be a number > 0"),
    ({"type": "plane", "point": [0, 0, 0], "normal": [0, 0, 0]}, "normal must not be zero"),
    ({"type": "cylinder", "center": [0, 0], "radius": 0.1, "height": 2},
     "unknown key(s) height for a cylinder"),
])
def test_bad_obstacles_are_named(entry, message):
    with pytest.raises(ObstacleError) as exc:
        obstacle_rows([entry])
    assert message in str(exc.value)
    assert str(exc.value).startswith("obstacles[0]: ")


def _scenario(tmp_path, obstacles: str, goal: str, solver: str = "qp", reference="planned"):
    path = tmp_path / "layout.yaml"
    path.write_text(f"""
name: layout
robot: robot.yaml
start: [0.0, 0.0, 0.0, 0.0, 0.3, -1.2, -1.0, 1.0]
obstacles: {obstacles}
phases:
  - goal: {goal}
    stop: {{threshold: 1.0e-3, hold_ticks: 50}}
    max_time: 20.0
controller: {{solver: {solver}, reference: {reference}}}
runs:
  - {{name: nonlinear, controller: {{law: nonlinear}}}}
  - {{name: linear, controller: {{law: linear}}}}
""")
    return load_scenario(path)


def test_a_goal_behind_a_wall_is_refused_and_straight_at_it_the_qp_stops_at_the_wall(tmp_path):
    """A wall 0.9 m ahead, the goal 0.2 m behind it.  Planned (the default), the goal is refused
    at once: no configuration reaches it clear of the wall.  Regulated straight to (the thesis's
    way, no plan to refuse it), the robot reaches towards it and stops with its tool at the
    safety distance (0.05 m), every part at least that far from the wall, less what a tick can
    take (the vector-field inequality is first order)."""
    wall = "[{type: plane, point: [0.9, 0.0, 0.0], normal: [-1, 0, 0]}]"
    goal = "{position: [1.1, 0.0, 0.3], orientation: [1.0, 0.0, 0.0, 0.0]}"
    for run in run_scenario(_scenario(tmp_path, wall, goal)):
        assert run.trajectory.refused is not None, run.name
        q = np.asarray(run.trajectory.q)
        assert np.abs(q - q[0]).max() < 1e-9
    for run in run_scenario(_scenario(tmp_path, wall, goal, reference="direct")):
        clearance = np.asarray(run.trajectory.clearance)
        assert np.nanmin(clearance) > 0.05 - 1e-3, run.name
        assert run.metrics["converged"] == 0.0
        assert clearance[-1] < 0.06  # it went as close as the wall let it, and stopped there


@pytest.mark.parametrize("goal", ["[1.0, 0.0, 0.33]", "[1.211, 0.262, 0.319]"])
def test_a_goal_above_a_table_is_reached_with_the_base_kept_out_from_under_it(tmp_path, goal):
    """A table 0.2 m high whose near edge is 0.95 m ahead, the goal above its top: the plan
    ends at a configuration clear of the table (the inverse kinematics moves the base back, the
    arm reaches further), the goal itself is reached, no part comes closer than the safety
    distance less 1 mm, and the base's rim stays before the table's edge.

    The second goal, far over the table, is one the branch nearest the start posture reaches
    only through the table: the inverse kinematics finds a clear configuration from other
    postures (it was refused as "no configuration reaches the goal clear of the obstacles").
    (The test's goals were out of the arm's reach until they were checked on the goal itself,
    above a table 0.35 m high: the runs had converged on the nearest pose.)"""
    scenario = _scenario(
        tmp_path, "[{type: box, center: [1.25, 0.0, 0.1], size: [0.6, 0.8, 0.2]}]",
        f"{{position: {goal}, orientation: [1.0, 0.0, 0.0, 0.0]}}")
    model = WholeBody.from_yaml()
    for run in run_scenario(scenario):
        assert run.trajectory.refused is None, (run.name, run.trajectory.refused)
        assert run.metrics["converged"] == 1.0, run.name
        end = np.asarray(run.trajectory.q[-1])
        assert dq.error_norm(dq.pose_error(model.fkm(end), scenario.phases[0].goal)) < 1e-3
        assert np.nanmin(run.trajectory.clearance) > 0.049, run.name
        q = np.asarray(run.trajectory.q)
        assert np.all(q[:, 0] < 0.95 - 0.17), run.name


def test_a_base_turning_along_a_table_keeps_the_safety_distance():
    """The linear law, from rest, to a goal over a table 0.2 m high: at the table's edge the base
    turned on the spot at full wheel speed, then drove off along the edge while still turning
    towards it.  The row at its present heading let it gather speed that the acceleration limit
    could not take off in time: it came 13 mm inside the safety distance (0.037 m).  The base's
    rows now also hold at the headings it turns through before it can stop.  Since the plans
    keep the base out from under tables, this run's base stays 0.22 m from the table: the run
    is kept as a closed-loop check, and the turned rows are checked on their own
    (test_the_base_rows_at_the_braking_turn_read_the_drive_along_the_turned_heading)."""
    from whole_body_control import ControllerConfig
    from whole_body_control.control import make_controller
    from whole_body_control.sim.plant import KinematicPlant
    from whole_body_control.sim.runner import StopCriterion, run_closed_loop

    model = WholeBody.from_yaml()
    controller = make_controller(model, ControllerConfig(law="linear", solver="qp"))
    assert controller.config.limit_acceleration
    controller.obstacles = obstacle_rows([{"type": "box", "center": [1.25, 0.0, 0.1],
                                           "size": [0.6, 0.8, 0.2]}])
    goal = dq.dual_quaternion_from_translation_rotation(np.array([1.2453, 0.1417, 0.3942]),
                                                         np.array([1.0, 0.0, 0.0, 0.0]))
    traj = run_closed_loop(controller, KinematicPlant(model, model.rest_configuration()), goal,
                           max_time=20.0, stop=StopCriterion(1e-3, 50))
    assert np.nanmin(traj.clearance) > controller.config.safety_distance - 1e-3


def test_the_base_rows_at_the_braking_turn_read_the_drive_along_the_turned_heading():
    """The braking turn's extra rows (qp_rows_t with ``turn`` a): for each base row, two more,
    at the headings half and all of a ahead.  A drive ``v`` along heading phi + a changes the
    base's distance at ``g . (cos(phi + a), sin(phi + a)) v`` (g its gradient in x, y): each
    turned row, mapped to [v, w, theta_dot] at the present heading, is the base row mapped at
    the turned heading.  The arm's rows are not repeated, nor are their bounds changed."""
    from whole_body_control.control.qp import qp_rows_t

    model = WholeBody.from_yaml()
    kin, collision = model.kinematics, model.collision
    rows = obstacle_rows([{"type": "cylinder", "center": [0.45, 0.1], "radius": 0.15},
                          {"type": "box", "center": [-0.2, -0.5, 0.1],
                           "size": [0.3, 0.2, 0.2], "yaw": 0.4}])
    rng = np.random.default_rng(7)
    checked = 0
    for _ in range(50):
        q = model.rest_configuration() + np.concatenate(
            (rng.uniform(-0.15, 0.15, 2), rng.uniform(-np.pi, np.pi, 1),
             rng.uniform(-0.3, 0.3, model.n_arm)))
        a = rng.uniform(-1.0, 1.0)
        J0, lo0, d0 = qp_rows_t(q, kin, collision, rows, 0.5, 2.0, 0.05, 0.0, False)
        J, lo, d = qp_rows_t(q, kin, collision, rows, 0.5, 2.0, 0.05, a, False)
        _, _, part, _ = distance_rows_t(q, kin, collision, rows, 0.5)
        base = np.flatnonzero(part == 0)
        k = len(d0)
        assert len(d) == k + 2 * len(base)
        np.testing.assert_array_equal(J[:k], J0)
        np.testing.assert_array_equal(lo[:k], lo0)
        for turn, block in ((0.5 * a, 0), (a, 1)):
            for i, b in enumerate(base):
                r = k + block * len(base) + i
                e_now = np.array([np.cos(q[2]), np.sin(q[2])])
                e_turned = np.array([np.cos(q[2] + turn), np.sin(q[2] + turn)])
                assert J[r, :2] @ e_now == pytest.approx(J0[b, :2] @ e_turned, abs=1e-12)
                np.testing.assert_array_equal(J[r, 2:], J0[b, 2:])
                assert lo[r] == lo0[b]
                assert d[r] == d0[b]
                checked += 1
    assert checked >= 40


def test_a_goal_inside_an_obstacle_is_refused_and_the_robot_does_not_move(tmp_path):
    scenario = _scenario(tmp_path, "[{type: box, center: [1.0, 0.0, 0.3], size: [0.4, 0.4, 0.4]}]",
                         "{position: [1.0, 0.0, 0.3], orientation: [1.0, 0.0, 0.0, 0.0]}")
    for run in run_scenario(scenario):
        assert run.trajectory.refused is not None
        assert run.trajectory.refused.startswith("the goal is inside an obstacle")
        assert run.metrics["converged"] == 0.0
        q = np.asarray(run.trajectory.q)
        np.testing.assert_allclose(q, np.broadcast_to(q[0], q.shape), atol=1e-9)


def test_obstacles_need_the_qp_solve(tmp_path):
    with pytest.raises(ConfigError, match=r"obstacles need controller\.solver: qp"):
        _scenario(tmp_path, "[{type: sphere, center: [1, 0, 0.3], radius: 0.1}]",
                  "{position: [0.5, 0.0, 0.3], orientation: [1.0, 0.0, 0.0, 0.0]}",
                  solver="pseudoinverse")
    with pytest.raises(ConfigError, match=r"layout.yaml: obstacles\[0\]: type must be one of"):
        _scenario(tmp_path, "[{type: cone}]",
                  "{position: [0.5, 0.0, 0.3], orientation: [1.0, 0.0, 0.0, 0.0]}")


def test_a_plan_whose_arm_would_swing_into_a_pillar_moves_it_after_the_drive():
    """A goal behind a pillar that the arm reaches pointing sideways (joint 1 from 0 to -2.2
    rad): moved with the base, the arm swung into the pillar as the base turned at the detour's
    point (0.042 m inside it).  The plan checks its samples and moves the arm once the base has
    arrived: every part keeps the safety distance along the plan (checked here every 10 ms), it
    still ends at the inverse kinematics' configuration, and both laws reach the goal."""
    from whole_body_control import ControllerConfig
    from whole_body_control.control import make_controller
    from whole_body_control.planning import plan_whole_body
    from whole_body_control.sim.plant import KinematicPlant
    from whole_body_control.sim.runner import StopCriterion, run_closed_loop

    pillar = obstacle_rows([{"type": "cylinder", "center": [0.8, 0.0], "radius": 0.15}])
    goal = dq.dual_quaternion_from_translation_rotation(np.array([1.3013, 0.1703, 0.3967]),
                                                        np.array([1.0, 0.0, 0.0, 0.0]))
    config = ControllerConfig(solver="qp")
    start = MODEL.rest_configuration()
    plan = plan_whole_body(MODEL, start, goal, config, obstacles=pillar)
    assert plan.arm_timing != "together"
    q = plan.samples(np.arange(0.0, plan.duration + 0.01, 0.01))[0]
    least = min(np.min(distance_rows_t(row, MODEL.kinematics, MODEL.collision, pillar,
                                       np.inf)[0]) for row in q)
    assert least >= config.safety_distance, least
    np.testing.assert_allclose(q[-1], plan.q_goal, atol=1e-9)
    for law in ("nonlinear", "linear"):
        ctrl = make_controller(MODEL, config.replace(law=law))
        ctrl.obstacles = pillar
        traj = run_closed_loop(ctrl, KinematicPlant(MODEL, start), goal, max_time=25.0,
                               stop=StopCriterion(1e-3, 50))
        assert traj.converged_tick is not None, law
        assert dq.error_norm(dq.pose_error(MODEL.fkm(traj.q[-1]), goal)) < 1e-3
        assert min(traj.clearance) >= config.safety_distance - 1e-3


def test_a_drive_past_a_pillar_goes_around_it():
    """The straight drive from the origin to (1.6, 0) passes through a pillar at (0.8, 0): the
    detour's point takes the base around it with the clearance on both legs (checked here by
    sampling the legs), and the base path's pieces drive through it to the goal."""
    from whole_body_control.planning.base_paths import base_pieces, detour

    pillar = obstacle_rows([{"type": "cylinder", "center": [0.8, 0.0], "radius": 0.15}])
    start, goal = np.zeros(3), np.array([1.6, 0.0, 0.0])
    clearance, radius = 0.06, 0.17
    via = detour(start, goal, pillar, clearance, radius, 0.1)
    assert len(via) == 1
    legs = [(start[:2], np.array(via[0])), (np.array(via[0]), goal[:2])]
    for a, b in legs:
        for s in np.linspace(0.0, 1.0, 201):
            p = a + s * (b - a)
            assert np.hypot(p[0] - 0.8, p[1]) - 0.15 - radius >= clearance - 1e-9
    pieces = base_pieces(start, goal, via=via)
    x, y = 0.0, 0.0
    ends = []
    for piece in pieces:
        if piece.kind == "drive":
            x += piece.amount * np.cos(piece.start[2])
            y += piece.amount * np.sin(piece.start[2])
            ends.append((x, y))
    np.testing.assert_allclose(ends, [via[0], (1.6, 0.0)], atol=1e-12)
    # nothing in the way, or only a wall: the straight drive
    assert detour(start, np.array([0.0, 1.0, 0.0]), pillar, clearance, radius, 0.1) == []
    wall = obstacle_rows([{"type": "plane", "point": [0.8, 0, 0], "normal": [-1, 0, 0]}])
    assert detour(start, goal, wall, clearance, radius, 0.1) == []


FENCE = [{"type": "cylinder", "center": [0.8, y], "radius": 0.12}
         for y in (-0.9, -0.45, 0.0, 0.45, 0.9)]


def test_a_drive_past_a_row_of_pillars_goes_around_its_end():
    """A row of five pillars across the way, their gaps (0.21 m) narrower than the base: no
    point beside the pillar in the way clears the others, so the detour goes around the row's
    end through more than one point, every leg clear of every pillar (sampled here), and its
    pieces end at the goal."""
    from whole_body_control.planning.base_paths import base_pieces, detour

    fence = obstacle_rows(FENCE)
    start, goal = np.zeros(3), np.array([1.5, 0.1, 0.0])
    clearance, radius = 0.075, 0.17
    via = detour(start, goal, fence, clearance, radius, 0.1)
    assert len(via) >= 2, via
    points = [start[:2], *map(np.array, via), goal[:2]]
    for a, b in itertools.pairwise(points):
        for s in np.linspace(0.0, 1.0, 401):
            p = a + s * (b - a)
            least = min(np.hypot(p[0] - 0.8, p[1] - o["center"][1]) for o in FENCE)
            assert least - 0.12 - radius >= clearance - 1e-9, (a, b, s)
    pieces = base_pieces(start, goal, via=via)
    x, y = 0.0, 0.0
    for piece in pieces:
        if piece.kind == "drive":
            x += piece.amount * np.cos(piece.start[2])
            y += piece.amount * np.sin(piece.start[2])
    np.testing.assert_allclose((x, y), goal[:2], atol=1e-12)


def test_goals_behind_a_row_of_pillars_are_reached_around_it():
    """The row of pillars between the robot and goals 1.3-1.45 m ahead: both laws reach them
    around the row's end, no part closer to a pillar than the safety distance less 1 mm; and
    the plan the node rebuilds from the worker's timing drives the same way without searching
    for it again (tens of milliseconds among five pillars)."""
    from whole_body_control import ControllerConfig
    from whole_body_control.control import make_controller
    from whole_body_control.planning import plan_whole_body
    from whole_body_control.planning.plan import WholeBodyPlan
    from whole_body_control.sim.plant import KinematicPlant
    from whole_body_control.sim.runner import StopCriterion, run_closed_loop

    fence = obstacle_rows(FENCE)
    config = ControllerConfig(solver="qp")
    start = MODEL.rest_configuration()
    for position in ([1.3, 0.1, 0.3], [1.45, -0.2, 0.35]):
        goal = dq.dual_quaternion_from_translation_rotation(np.array(position),
                                                            np.array([1.0, 0.0, 0.0, 0.0]))
        plan = plan_whole_body(MODEL, start, goal, config, obstacles=fence)
        assert len(plan.via) >= 2, (position, plan.via)
        again = WholeBodyPlan(MODEL, start, plan.q_goal, config, fence, plan.timing)
        times = np.arange(0.0, plan.duration, 0.05)
        np.testing.assert_array_equal(again.samples(times)[0], plan.samples(times)[0])
        for law in ("nonlinear", "linear"):
            ctrl = make_controller(MODEL, config.replace(law=law))
            ctrl.obstacles = fence
            traj = run_closed_loop(ctrl, KinematicPlant(MODEL, start), goal, max_time=40.0,
                                   stop=StopCriterion(1e-3, 50))
            assert traj.converged_tick is not None, (position, law)
            assert dq.error_norm(dq.pose_error(MODEL.fkm(traj.q[-1]), goal)) < 1e-3
            assert min(traj.clearance) >= config.safety_distance - 1e-3, (position, law)


def test_goals_behind_a_pillar_are_reached_around_it(tmp_path):
    """Goals 1.46-1.55 m ahead, nearly straight behind a pillar 0.8 m ahead: the plan drives
    around it, the goals are reached, no part comes closer than the safety distance less 5 mm.

    A third goal, close beside the pillar (1.25 m ahead, its orientation pointing away from the
    pillar, so that the base must stand beside it): its plan used to swing the arm through the
    pillar (0.017 m inside it) and drive the base past it faster than the QP lets a base near an
    obstacle, and the QP held the nonlinear law at the safety distance (0.020 short with
    OpenBLAS's AVX-512 kernels).  The plan now moves the arm after the drive and slows the
    drive where it nears the pillar; both laws reach the goal with the Haswell and Zen kernels
    (15.5 s and 16.6 s).  The nonlinear law is asserted clear only there: the AVX-512 case could
    not be rerun on the machine of this change.  bench/constraints.py measures a seeded set
    (docs/constraints.md)."""
    obstacles = "[{type: cylinder, center: [0.8, 0.0], radius: 0.15}]"
    model = WholeBody.from_yaml()
    for goal in ("[1.46, -0.02, 0.36]", "[1.54, -0.04, 0.35]", "[1.25, -0.12, 0.37]"):
        scenario = _scenario(tmp_path, obstacles,
                             f"{{position: {goal}, orientation: [1.0, 0.0, 0.0, 0.0]}}")
        for run in run_scenario(scenario):
            assert np.nanmin(run.trajectory.clearance) > 0.045, (goal, run.name)
            if goal != "[1.25, -0.12, 0.37]" or run.name == "linear":
                end = np.asarray(run.trajectory.q[-1])  # the goal itself
                error = dq.error_norm(dq.pose_error(model.fkm(end), scenario.phases[0].goal))
                assert error < 1e-3, (goal, run.name, error)


def test_the_shipped_obstacle_scenario():
    """config/scenarios/around_obstacles.yaml, the linear run: the goal behind the pillar and
    the one above the table are reached, the one inside the table is refused with the robot
    still, and no part comes closer to either obstacle than the safety distance less 5 mm."""
    scenario = load_scenario("around_obstacles.yaml")
    model = WholeBody.from_yaml()
    (run,) = run_scenario(scenario, runs=["linear"])
    traj = run.trajectory
    q, phase = np.asarray(traj.q), np.asarray(traj.phase)
    for i in (0, 1):  # converged on the goal itself (not on the nearest pose of one out of reach)
        assert traj.phase_converged[i] is not None
        end = q[phase == i][-1]
        assert dq.error_norm(dq.pose_error(model.fkm(end), scenario.phases[i].goal)) < 1e-3
    assert traj.phase_converged[2] is None
    assert traj.refused is not None
    last = q[phase == 2]
    np.testing.assert_allclose(last, np.broadcast_to(last[0], last.shape), atol=1e-6)
    assert np.nanmin(traj.clearance) > 0.045


def test_obstacle_entries_give_the_rows_back():
    """A scenario's obstacles written back as entries (the experiment's obstacles_file) give
    the same rows, velocities included."""
    from whole_body_control.model.collision import obstacle_entries

    moving = [dict(e, velocity=[0.1, 0.0, -0.2]) if i % 2 else e
              for i, e in enumerate(OBSTACLES)]
    rows = obstacle_rows(moving)
    np.testing.assert_allclose(obstacle_rows(obstacle_entries(rows)), rows, rtol=0, atol=1e-15)


def test_the_obstacle_map_estimates_velocities_over_its_window_and_drops_the_expired():
    """Samples closer than the window update the pose, not the velocity (a tracker's noise over
    a millisecond is no velocity); a changed size starts the obstacle afresh; a lifetime drops
    it; the file's obstacles move from the origin along their own velocity."""
    from whole_body_control.model.obstacle_map import VELOCITY_WINDOW, ObstacleMap

    fixed = obstacle_rows([{"type": "sphere", "center": [1.0, 0.0, 0.5], "radius": 0.1,
                            "velocity": [0.0, 0.5, 0.0]}])
    m = ObstacleMap(fixed)
    m.origin = 10.0
    box = {"type": "box", "center": [0.0, 0.0, 0.2], "size": [0.2, 0.2, 0.4]}
    m.update("box", obstacle_rows([box])[0], 10.0)
    noisy = dict(box, center=[0.001, 0.0, 0.2])
    m.update("box", obstacle_rows([noisy])[0], 10.001)  # 1 mm in 1 ms: not 1 m/s
    assert not np.any(m.rows_at(10.001)[1, 8:])
    assert VELOCITY_WINDOW <= 0.125
    later = dict(box, center=[0.0625, 0.0, 0.2])
    m.update("box", obstacle_rows([later])[0], 10.125)  # 0.5 m/s over the window
    rows = m.rows_at(11.0)
    np.testing.assert_allclose(rows[1, 8:], [0.5, 0.0, 0.0], atol=1e-12)
    np.testing.assert_allclose(rows[1, 1], 0.0625 + 0.5 * 0.875, atol=1e-12)
    np.testing.assert_allclose(rows[0, 1:4], [1.0, 0.5, 0.5])  # the file's, 1 s on
    bigger = dict(box, size=[0.4, 0.2, 0.4])
    m.update("box", obstacle_rows([bigger])[0], 10.2)
    assert not np.any(m.rows_at(10.2)[1, 8:])  # another obstacle now: still until seen moving
    m.update("cup", obstacle_rows([box])[0], 10.2, lifetime=0.5)
    assert len(m.rows_at(10.6)) == 3
    assert len(m.rows_at(10.8)) == 2  # its lifetime passed
    m.clear()
    assert len(m.rows_at(10.8)) == 1  # the file's stay


def test_markers_show_obstacles_and_read_back_as_them():
    """obstacle_markers (what the node shows) read by obstacle_from_marker (what it takes)
    give the same spheres, cylinders and boxes; a tilted box is refused with the reason."""
    from visualization_msgs.msg import Marker

    from whole_body_control.nodes.conversions import (
        InputError,
        obstacle_from_marker,
        obstacle_markers,
    )
    from whole_body_control.nodes.conversions import seconds_to_stamp as stamp

    rows = ROWS[:3]
    markers = obstacle_markers(rows, stamp(1.0), "world")
    back = obstacle_rows([obstacle_from_marker(m) for m in markers])
    np.testing.assert_allclose(back, rows, atol=1e-12)
    floor = obstacle_markers(ROWS[3:4], stamp(1.0), "world")[0]
    assert (floor.type, floor.scale.z) == (Marker.CUBE, 0.005)
    # a plane's thin square: its z axis along the plane's normal (the floor, a tilted wall)
    for plane, row in zip(obstacle_markers(ROWS[3:5], stamp(1.0), "world"), ROWS[3:5],
                          strict=True):
        o = plane.pose.orientation
        x = dq.dual_quaternion_from_translation_rotation(np.zeros(3), [o.w, o.x, o.y, o.z])
        np.testing.assert_allclose(dq.rotation_matrix(x)[:, 2], row[4:7], atol=1e-12)
    tilted = markers[2]
    o = tilted.pose.orientation
    o.w, o.x, o.y, o.z = float(np.sqrt(1 - 0.09)), 0.3, 0.0, 0.0
    with pytest.raises(InputError, match="only turn about the vertical"):
        obstacle_from_marker(tilted)


def _base_distance(p: np.ndarray, xy: np.ndarray, radius: float, height: float) -> float:
    """Signed distance from ``p`` to the solid vertical cylinder on the floor at ``xy``,
    written out independently of the kernels."""
    rho = float(np.linalg.norm(p[:2] - xy))
    out_r, out_z = rho - radius, max(p[2] - height, -p[2])
    if out_r <= 0.0 and out_z <= 0.0:
        return max(out_r, out_z)
    return float(np.hypot(max(out_r, 0.0), max(out_z, 0.0)))


def test_the_arms_distances_to_its_base_against_brute_force_and_differences():
    """self_rows_t: each link's (but the mount's) and the tool's distance to the base's
    cylinder equals a brute-force minimum over 2001 points of the segment, and its Jacobian
    the central differences (the base moves with the arm: its translation changes nothing)."""
    from whole_body_control.model.collision import self_rows_t

    rng = np.random.default_rng(11)
    c = MODEL.config.collision
    r_base, h_base, r_tool = c.base_radius, c.base_height, c.tool_radius
    radii = c.radii(MODEL.n_arm)
    checked = 0
    while checked < 10:
        q = MODEL.rest_configuration() + rng.normal(0.0, 0.8, MODEL.dof)
        D, J, part = self_rows_t(q, MODEL.kinematics, MODEL.collision, 10.0)
        P, _ = robot_points_t(q, MODEL.kinematics)
        for d, j in zip(D, part, strict=True):
            if j == MODEL.n_arm + 2:
                want = _base_distance(P[-1], q[:2], r_base, h_base) - r_tool
            else:
                pts = P[j - 1] + np.linspace(0.0, 1.0, 2001)[:, None] * (P[j] - P[j - 1])
                want = min(_base_distance(p, q[:2], r_base, h_base) for p in pts) - radii[j - 1]
            assert d == pytest.approx(want, abs=2e-4), j
        np.testing.assert_allclose(J[:, :2], 0.0, atol=1e-12)  # translation: no change
        if (D > 0.01).sum() < 3:
            continue
        keep = D > 0.01
        h = 1e-7
        for i in range(MODEL.dof):
            e = np.zeros(MODEL.dof)
            e[i] = h
            Dp, _, pp = self_rows_t(q + e, MODEL.kinematics, MODEL.collision, 10.0)
            Dm, _, pm = self_rows_t(q - e, MODEL.kinematics, MODEL.collision, 10.0)
            assert np.array_equal(pp, part)
            assert np.array_equal(pm, part)
            np.testing.assert_allclose(J[keep, i], ((Dp - Dm) / (2 * h))[keep], atol=1e-5)
        checked += 1


@pytest.mark.parametrize("self_collision", [True, False])
def test_with_self_collision_the_arm_keeps_clear_of_its_base_and_of_the_floor(self_collision):
    """Straight to a goal just above the floor beside the base, the QP keeps every link and the
    tool the safety distance from the floor, and (``robot.collision.self_collision``) from the
    base; without that setting the arm goes into the base's cylinder."""
    import dataclasses

    from whole_body_control.config import ControllerConfig
    from whole_body_control.control import make_controller
    from whole_body_control.model.collision import self_rows_t
    from whole_body_control.sim.plant import KinematicPlant
    from whole_body_control.sim.runner import StopCriterion, run_closed_loop

    robot = MODEL.config
    model = WholeBody(dataclasses.replace(robot, collision=dataclasses.replace(
        robot.collision, self_collision=self_collision)))
    start = model.rest_configuration()
    start[:3] = 0.0
    goal = dq.dual_quaternion_from_translation_rotation([0.12, 0.0, 0.02], [0.0, 0.0, 1.0, 0.0])
    ctrl = make_controller(model, ControllerConfig(law="linear", solver="qp",
                                                   reference="direct"))
    traj = run_closed_loop(ctrl, KinematicPlant(model, start), goal, max_time=6.0,
                           stop=StopCriterion(1e-3, 50))
    self_least = min(float(np.min(self_rows_t(np.asarray(q), model.kinematics, model.collision,
                                              10.0)[0])) for q in traj.q)
    floor_least = min(float(np.min(distance_rows_t(np.asarray(q), model.kinematics,
                                                   model.collision, obstacle_rows([OBSTACLES[3]]),
                                                   10.0)[0])) for q in traj.q)
    assert floor_least > 0.05 - 1e-3
    if self_collision:
        assert self_least > 0.05 - 1e-3
    else:
        assert self_least < 0.0  # into the base


def test_a_moving_obstacle_is_kept_at_the_safety_distance(tmp_path):
    """A sphere coming at the tool at 0.15 m/s while the robot holds its pose (straight
    regulation): the QP counts the sphere's own rate of the distance and backs the robot away,
    no part closer than the safety distance less a millimetre (without that rate the first-order
    field lags by v / eta = 7.5 cm)."""
    x0 = MODEL.fkm(MODEL.rest_configuration())
    p = dq.translation(x0)
    sphere = (f"[{{type: sphere, center: [{p[0] + 0.45}, {p[1]}, {p[2]}], radius: 0.05, "
              f"velocity: [-0.15, 0.0, 0.0]}}]")
    goal = (f"{{position: [{p[0]}, {p[1]}, {p[2]}], orientation: "
            f"[{', '.join(str(v) for v in dq.rotation(x0))}]}}")
    path = tmp_path / "moving.yaml"
    start = ", ".join(str(v) for v in MODEL.rest_configuration())
    path.write_text(f"""
name: moving
robot: robot.yaml
start: [{start}]
obstacles: {sphere}
phases:
  - {{goal: {goal}, stop: null, max_time: 6.0}}
controller: {{solver: qp, reference: direct}}
runs:
  - {{name: nonlinear, controller: {{law: nonlinear}}}}
  - {{name: linear, controller: {{law: linear}}}}
""")
    scenario = load_scenario(path)
    for run in run_scenario(scenario):
        clearance = np.asarray(run.trajectory.clearance)
        q = np.asarray(run.trajectory.q)
        assert np.nanmin(clearance) > 0.05 - 1e-3, run.name
        assert q[-1, 0] < q[0, 0] - 0.2, run.name  # it backed away (the arm drew back too)


def test_a_goal_nearer_the_floor_than_the_tool_may_go_is_refused(tmp_path):
    """With the QP the tool keeps its radius and the safety distance (0.08 m) from the floor,
    so a goal 0.05 m above it is refused at once and the robot stays still; 0.12 m up is
    planned for."""
    low = "{position: [0.6, 0.0, 0.05], orientation: [0.0, 0.0, 1.0, 0.0]}"
    for run in run_scenario(_scenario(tmp_path, "[]", low)):
        assert "above the floor" in run.trajectory.refused, run.name
        q = np.asarray(run.trajectory.q)
        assert np.abs(q - q[0]).max() < 1e-9
    high = "{position: [0.6, 0.0, 0.12], orientation: [0.0, 0.0, 1.0, 0.0]}"
    for run in run_scenario(_scenario(tmp_path, "[]", high)):
        assert run.trajectory.refused is None, run.name
