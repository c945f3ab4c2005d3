"""Issue 23 item 1: the whole-body solve as a quadratic program (``controller.solver: qp``).

Checked against the pseudoinverse's solve where no inequality acts (the program's minimiser is
the damped pseudoinverse's, control/qp.py), against scipy's bounded least squares (BVLS, an
independent solver) where they do, and in closed loop: limits held, commands within the speed and
acceleration limits, a joint outside its limits driven back.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
from scipy.optimize import lsq_linear

from whole_body_control.config import (
    ConfigError,
    ControllerConfig,
    default_config_dir,
    load_robot_config,
)
from whole_body_control.control import Reference, make_controller
from whole_body_control.control.linear import _qp_task_plain_t
from whole_body_control.control.qp import (
    NULL_SPACE_WEIGHT,
    REGULARISATION,
    daqp_c,
    daqp_solve_t,
)
from whole_body_control.model import WholeBody
from whole_body_control.sim.batch import simulate
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import StopCriterion, run_closed_loop

# Without the arm's distances to its base and the floor (test_collision.py checks those rows):
# random configurations here often put the arm through both, and the bounds below are the
# issue's speed, acceleration and joint-limit inequalities alone.
_ROBOT = load_robot_config()
MODEL = WholeBody(dataclasses.replace(_ROBOT, collision=dataclasses.replace(
    _ROBOT.collision, floor=False, self_collision=False)))
ROBOT = MODEL.config
U_MAX = np.concatenate((np.full(2, ROBOT.base.wheel_speed_max), MODEL.joint_velocity_max))
A_MAX = np.concatenate((np.full(2, ROBOT.base.wheel_acceleration_max),
                        ROBOT.arm.joint_acceleration_max))


def _inner_configuration(rng: np.random.Generator, model: WholeBody = MODEL,
                         margin: float = 0.3) -> np.ndarray:
    """A configuration whose joints are in the middle ``1 - 2 margin`` of their ranges."""
    span = model.q_max - model.q_min
    arm = model.q_min + span * rng.uniform(margin, 1.0 - margin, model.n_arm)
    return np.concatenate((rng.uniform(-1.0, 1.0, 2), rng.uniform(-np.pi, np.pi, 1), arm))


def _bounds(q: np.ndarray, u_prev: np.ndarray, config: ControllerConfig
            ) -> tuple[np.ndarray, np.ndarray]:
    """The program's bounds on ``u_f``, written out from the issue's inequalities."""
    lo, hi = -U_MAX.copy(), U_MAX.copy()
    if config.limit_acceleration:
        lo = np.maximum(lo, u_prev - A_MAX * config.period)
        hi = np.minimum(hi, u_prev + A_MAX * config.period)
    eta = config.limit_gain
    lo[2:] = np.maximum(lo[2:], -eta * (q[3:] - MODEL.q_min))
    hi[2:] = np.minimum(hi[2:], eta * (MODEL.q_max - q[3:]))
    return lo, hi


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
@pytest.mark.parametrize("planned", [False, True])
def test_without_active_inequalities_the_qp_is_the_pseudoinverse(law, planned):
    """Where no inequality binds, the program's command is the damped pseudoinverse's (on the
    nonholonomic Jacobian, with the null-space motion: the centring pull and a plan's rates)."""
    rng = np.random.default_rng(23)
    base = ControllerConfig(law=law, base_mapping="nonholonomic_jacobian",
                            limit_acceleration=False, joint_centering_gain=0.5)
    checked = 0
    for _ in range(25):
        q = _inner_configuration(rng)
        goal = MODEL.fkm(q + rng.normal(0.0, 0.02, MODEL.dof))
        ref = Reference(goal)
        if planned:
            ref = Reference(goal, q_ref=q + rng.normal(0.0, 0.01, MODEL.dof),
                            u_ref=rng.normal(0.0, 0.05, MODEL.dof - 1), final=False)
        pinv = make_controller(MODEL, base).step(q, ref)
        qp = make_controller(MODEL, base.replace(solver="qp")).step(q, ref)
        lo, hi = _bounds(q, np.zeros(MODEL.dof - 1), base)
        assert np.all(pinv.u_f > lo), "a bound binds: pick another sample"
        assert np.all(pinv.u_f < hi), "a bound binds: pick another sample"
        assert not qp.clamped.any()
        # equal up to the regularisation: mu / sigma^2 (a few 1e-6) of the step from the
        # null-space motion z, whose pull (0.5 rad/s at full range) dwarfs these commands
        np.testing.assert_allclose(qp.u_f, pinv.u_f, rtol=1e-5, atol=1e-6)
        np.testing.assert_allclose(qp.q_dot, pinv.q_dot, rtol=1e-5, atol=1e-6)
        assert qp.sigma == pytest.approx(pinv.sigma, rel=1e-9)
        checked += 1
    assert checked == 25


def test_with_active_inequalities_the_qp_matches_bounded_least_squares():
    """Commands far beyond the limits, the last command random, joints near their limits, with
    and without the acceleration limit: the program's command is scipy's BVLS solution of the
    same problem, built here from the law's task and the robot's numbers (the task's coordinates
    [v, w, theta_dot], the wheels' map, the task's null space from an SVD)."""
    rng = np.random.default_rng(2319)
    r, b = ROBOT.base.wheel_radius, ROBOT.base.half_wheel_separation
    W = np.array([[1.0 / r, b / r], [1.0 / r, -b / r]])  # [w_r, w_l] of [v, w]
    C = np.eye(MODEL.dof - 1)
    C[:2, :2] = W
    C_inv = np.linalg.inv(C)
    active = on_field = 0
    for i in range(60):
        config = ControllerConfig(law="linear", linear_gain=20.0, limit_acceleration=i % 2 == 0,
                                  base_mapping="nonholonomic_jacobian")
        law = make_controller(MODEL, config.replace(solver="qp"))
        q = _inner_configuration(rng, margin=0.02)
        goal = MODEL.fkm(q + rng.normal(0.0, 0.4, MODEL.dof))
        u_prev = rng.uniform(-0.5, 0.5, MODEL.dof - 1) * U_MAX
        lo, hi = _bounds(q, u_prev, config)
        if np.any(lo > hi):
            continue  # the acceleration range misses the vector field's: another rule
        M, c, _, _ = _qp_task_plain_t(q, MODEL.kinematics, Reference(goal).kernel,
                                      law._gains)
        phi = q[2]
        G = np.zeros((MODEL.dof, MODEL.dof - 1))
        G[0, 0], G[1, 0], G[2, 1] = np.cos(phi), np.sin(phi), 1.0
        G[3:, 2:] = np.eye(MODEL.n_arm)
        Am = M @ G
        _, s, Vt = np.linalg.svd(Am)
        if s[5] < config.singular_region:
            continue  # damped: the program's weight is then not the regularisation alone
        null = Vt[np.sum(s > 1e-9 * s[0]):]  # the task's null space (rows)
        P_N = null.T @ null
        stacked = np.vstack((Am @ C_inv, np.sqrt(REGULARISATION) * C_inv,
                             np.sqrt(NULL_SPACE_WEIGHT) * P_N @ C_inv))
        rhs = np.concatenate((c, np.zeros(2 * (MODEL.dof - 1))))
        oracle = lsq_linear(stacked, rhs, bounds=(lo, hi), method="bvls", tol=1e-14).x
        law.solver.u_prev = u_prev
        got = law.step(q, Reference(goal)).u_f
        assert np.all(got >= lo - 1e-12)
        assert np.all(got <= hi + 1e-12)
        np.testing.assert_allclose(got, oracle, atol=1e-5 * np.max(np.abs(oracle)))
        active += int(np.any(np.isclose(oracle, lo) | np.isclose(oracle, hi)))
        field = config.limit_gain * np.concatenate((q[3:] - MODEL.q_min, MODEL.q_max - q[3:]))
        on_field += int(np.any(np.isclose(np.abs(oracle[2:]), field.reshape(2, -1)).any(0)))
    assert active >= 30  # most samples exercise the inequalities
    assert on_field >= 5  # and some the joint limits' vector field


def test_commands_stay_within_the_speed_and_acceleration_limits_in_closed_loop():
    """A goal 1.5 m away behind the robot, regulated straight to (no plan smooths the way),
    with the acceleration limit: every command within the speed limits and within a_max T of the
    last one, no joint past a limit, and the goal reached."""
    config = ControllerConfig(solver="qp", reference="direct", linear_gain=5.0, law="linear")
    start = MODEL.rest_configuration()
    goal = MODEL.fkm(np.concatenate(([-1.2, 0.9, 2.5], start[3:] + 0.3)))
    traj = run_closed_loop(make_controller(MODEL, config), KinematicPlant(MODEL, start), goal,
                           max_time=40.0, stop=StopCriterion(1e-3, 50))
    assert traj.converged_tick is not None
    u = np.vstack((np.zeros(MODEL.dof - 1), np.asarray(traj.u_f)))
    assert np.all(np.abs(u) <= U_MAX + 1e-9)
    assert np.all(np.abs(np.diff(u, axis=0)) <= A_MAX * config.period + 1e-9)
    arm = np.asarray(traj.q)[:, 3:]
    assert np.all(arm <= MODEL.q_max + 1e-12)
    assert np.all(arm >= MODEL.q_min - 1e-12)


def test_a_joint_outside_its_limits_is_driven_back():
    """The vector-field inequality pushes a joint that starts 0.13 rad past its (real-robot)
    limit back towards it from the first tick, and never further out, though the task asks the
    end effector to stay where it is (the rest of the body makes up for the joint)."""
    model = WholeBody(load_robot_config(default_config_dir() / "robot_thesis_real_limits.yaml"))
    start = np.array([0.0, 0.0, 0.0, 0.0, -1.05, 1.2, 0.4, 0.3])
    assert start[4] - model.q_max[1] > 0.12
    goal = model.fkm(start)  # the task asks to stay where the joint is
    config = ControllerConfig(solver="qp", reference="direct", limit_acceleration=False)
    # The robot as built (the default one, servos +-150 degrees) lets the joint be there.
    traj = run_closed_loop(make_controller(model, config), KinematicPlant(MODEL, start), goal,
                           max_time=2.0, stop=None)
    excess = np.asarray(traj.q)[:, 4] - model.q_max[1]
    outside = excess[:-1] > 0.0
    assert outside[:20].all()
    assert np.all(np.diff(excess)[outside] < 0.0)  # inwards at every tick it is outside
    assert excess.max() <= excess[0]
    assert excess[-1] < 0.01


def test_the_qp_needs_the_nonholonomic_jacobian():
    with pytest.raises(ConfigError, match="base_mapping must be auto or nonholonomic_jacobian"):
        ControllerConfig(solver="qp", base_mapping="thesis_remap")
    with pytest.raises(ConfigError, match=r"controller\.solver must be one of pseudoinverse, qp"):
        ControllerConfig(solver="lp")


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
def test_the_compiled_loop_with_the_qp_is_the_single_run_runners_trajectory(law):
    """``solver: qp`` in the compiled closed loop (``batch.simulate``, daqp's C entry) past a
    low box and above the floor, the arm kept off its base, a planned reference with the
    acceleration limit: tick for tick the trajectory of the single-run runner, which steps
    the controller from Python (to 1e-12), the same convergence tick, and no distance below
    the safety distance that did not start there (the QP's promise).  (Without the box's rows
    in the compiled loop, its run converges a tick later.)"""
    from whole_body_control.model.collision import obstacle_rows

    robot = dataclasses.replace(_ROBOT, collision=dataclasses.replace(
        _ROBOT.collision, floor=True, self_collision=True))
    model = WholeBody(robot)
    obstacles = obstacle_rows([
        {"type": "box", "center": [0.6, 0.0, 0.1], "size": [0.2, 0.3, 0.2]}])
    config = ControllerConfig(law=law, solver="qp")
    start = model.rest_configuration()
    goal = model.fkm(start + np.array([0.5, 0.3, 0.8, 0.3, -0.2, 0.4, 0.1, 0.0]))
    stop = StopCriterion(1e-3, 50)
    run = simulate(model, config, start, goal, max_time=12.0, stop=stop, trace_every=1,
                   obstacles=obstacles)
    ctrl = make_controller(model, config)
    ctrl.obstacles = obstacles
    traj = run_closed_loop(ctrl, KinematicPlant(model, start), goal, max_time=12.0, stop=stop)
    a = traj.arrays()
    assert run.converged_tick == traj.converged_tick is not None
    for key in ("t", "q", "u_f", "error_norm", "goal_error"):
        np.testing.assert_allclose(run.trace[key], a[key], rtol=0, atol=1e-12, err_msg=key)
    # The rest configuration starts the arm 39 mm from its base, inside the safety distance:
    # the QP lets no distance shrink there, and none below it elsewhere.
    clearance = np.asarray(traj.clearance)
    assert np.nanmin(clearance) >= min(clearance[0], config.safety_distance) - 1e-3


def _random_program(rng: np.random.Generator, feasible: bool = True) -> tuple:
    """A strictly convex program ``min 1/2 u'Hu + f'u, lo <= C u <= hi`` of the sizes a tick
    has (5-14 variables, 0-40 rows), some rows one-sided; infeasible where asked (two rows
    that contradict each other)."""
    n, m = int(rng.integers(5, 15)), int(rng.integers(0, 41))
    L = rng.normal(size=(n, n))
    H = L @ L.T + 1e-3 * np.eye(n)
    f = rng.normal(size=n) * 10.0
    C = rng.normal(size=(m, n))
    lo, hi = -rng.uniform(0.0, 1.0, m), rng.uniform(0.0, 1.0, m)
    lo[rng.uniform(size=m) < 0.3] = -1e30
    if not feasible:
        C = np.vstack((C, C[:1] if m else np.eye(1, n), -(C[:1] if m else np.eye(1, n))))
        lo, hi = np.concatenate((lo, [1.0, 1.0])), np.concatenate((hi, [2.0, 2.0]))
    return H, f, np.ascontiguousarray(C.reshape(-1, n)), lo, hi


def test_daqps_c_entry_solves_as_daqps_python_entry():
    """The kernels call daqp's C entry with structs of their own making
    (:func:`daqp_solve_t`); on 600 random programs, feasible and not, its solutions and exit
    flags are daqp.solve's, to the bit, and the solutions meet the constraints.  The check
    that lets the entry serve (:func:`daqp_c`) holds on the daqp the package pins, so the
    fused tick is what runs in the tests."""
    import daqp

    assert daqp_c()
    rng = np.random.default_rng(23)
    infeasible = 0
    for i in range(600):
        H, f, C, lo, hi = _random_program(rng, feasible=i % 5 != 0)
        u, flag = daqp_solve_t(H, f, C, lo, hi)
        theirs, _, their_flag, _ = daqp.solve(H, f, C, hi, lo, eps_prox=0.0)
        assert flag == their_flag
        if flag >= 1:
            np.testing.assert_array_equal(u, theirs)
            assert np.all(C @ u >= lo - 1e-6)
            assert np.all(C @ u <= hi + 1e-6)
        else:
            infeasible += 1
    assert infeasible == 120  # every contradictory program is found so


@pytest.mark.parametrize("law", ["nonlinear", "linear"])
def test_the_fused_qp_tick_commands_what_the_solve_through_daqp_solve_commands(law):
    """Random configurations and last commands beside a box, a pillar and the floor, with the
    acceleration limit (the braking turn's rows) and the arm's distances to its base: each
    tick's command, pose and clearance from the one compiled call (daqp's C entry) equal those
    of the tick whose solve goes through daqp.solve, to 1e-12; then 200 ticks of a closed loop
    (the generator's state carried from tick to tick)."""
    from whole_body_control.model.collision import obstacle_rows

    robot = dataclasses.replace(_ROBOT, collision=dataclasses.replace(
        _ROBOT.collision, floor=True, self_collision=True))
    model = WholeBody(robot)
    obstacles = obstacle_rows([
        {"type": "box", "center": [0.75, 0.0, 0.1], "size": [0.3, 0.6, 0.2]},
        {"type": "cylinder", "center": [0.2, 0.6], "radius": 0.1}])
    config = ControllerConfig(law=law, solver="qp", limit_acceleration=True)
    fused, through = make_controller(model, config), make_controller(model, config)
    through._fused_qp = lambda: False  # type: ignore[method-assign]
    for ctrl in (fused, through):
        ctrl.obstacles = obstacles

    def same(q: np.ndarray, goal: Reference) -> object:
        a, b = fused.step(q, goal), through.step(q, goal)
        np.testing.assert_allclose(a.u_f, b.u_f, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(a.q_dot, b.q_dot, rtol=0.0, atol=1e-12)
        np.testing.assert_allclose(a.x, b.x, rtol=0.0, atol=1e-12)
        assert a.clearance == b.clearance or (np.isnan(a.clearance) and np.isnan(b.clearance))
        return a

    rng = np.random.default_rng(4)
    near = 0
    for i in range(200):
        q = _inner_configuration(rng, model, margin=0.05)
        # by the pillar or the box's face (x = 0.6), where the braking turn's rows bind
        q[:2] = rng.uniform([-0.1, 0.0], [0.45, 0.5]) if i % 2 else rng.uniform(
            [0.36, -0.3], [0.42, 0.3])
        goal = Reference(model.fkm(q + rng.normal(0.0, 0.3, model.dof)))
        u_prev = rng.uniform(-0.5, 0.5, model.dof - 1) * U_MAX
        for ctrl in (fused, through):
            ctrl.reset()
            ctrl.solver.u_prev = u_prev.copy()
        near += int(same(q, goal).clearance < config.safety_distance + 0.05)
    assert near >= 40  # many ticks with rows that bind or nearly
    q = model.rest_configuration()
    goal = Reference(model.fkm(q + np.array([0.4, -0.3, 0.5, 0.3, -0.2, 0.4, 0.1, 0.0])))
    for ctrl in (fused, through):
        ctrl.reset()
    plant = KinematicPlant(model, q)
    for _ in range(200):
        plant.step(same(plant.q, goal).u_f, config.period)
