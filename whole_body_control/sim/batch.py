"""Closed-loop runs compiled whole: the controller, the plant and the stop criterion in one loop.

:func:`simulate` gives, run for run, what :func:`~whole_body_control.sim.runner.run_closed_loop`
gives for the same controller, start and goal -- the same kernels tick for tick (the law's
:func:`~whole_body_control.control.nonlinear.nonlinear_tick_t` or
:func:`~whole_body_control.control.linear.linear_tick_t`, the plant's
:func:`~whole_body_control.sim.plant.plant_step_t`) -- but the loop around them is compiled too
(:func:`closed_loop_t`), and it keeps a summary instead of the trajectory: memory does not grow
with a run's length.  A decimated trace (every ``trace_every`` ticks) is kept on request.
``study`` spreads such runs over processes (each worker takes chunks of them) or a cluster.

The reference does not depend on what the robot does after the first tick: a direct goal is one
pose, a planned one is the plan made at the start (:class:`~whole_body_control.planning.
ReferenceGenerator`), a moving one a function of time.  So the references are sampled once per
tick before the loop (:func:`sample_references`), by the same generator the node and the
single-run runner use.  What the compiled loop does not model -- a base-pose tracker and its
predictor, several phases -- stays with ``run_closed_loop``.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from whole_body_control.config import ControllerConfig
from whole_body_control.control import make_controller
from whole_body_control.control.common import Reference
from whole_body_control.control.linear import LinearGains, linear_qp_tick_t, linear_tick_t
from whole_body_control.control.nonlinear import (
    NonlinearGains,
    nonlinear_qp_tick_t,
    nonlinear_tick_t,
)
from whole_body_control.control.qp import daqp_c
from whole_body_control.jit import jit, pack
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import VELOCITY
from whole_body_control.model.whole_body import WholeBody, whole_body_state_t
from whole_body_control.planning import ReferenceGenerator
from whole_body_control.planning.following import FollowingPosture
from whole_body_control.sim.metrics import (
    SUMMARY,
    TRACKING_FROM,
    summary_add_t,
    summary_start_t,
    summary_values_t,
)
from whole_body_control.sim.plant import PlantLimits, plant_step_t
from whole_body_control.sim.runner import DEFAULT_STOP, StopCriterion

__all__ = ["Outcome", "References", "closed_loop_t", "sample_references", "simulate"]

#: The trace's columns: time, configuration (3 + n), command (2 + n), the error to the
#: reference and to the goal.
TRACE = ("t", "q", "u_f", "error_norm", "goal_error")


@dataclass(frozen=True)
class References:
    """A run's references, one row per tick; the last row holds for every later tick.

    ``x`` (P, 8) poses, ``twist`` and ``twist_rate`` (P, 8), ``q_ref`` (P, 3 + n) and
    ``u_ref`` (P, 2 + n) of a plan (zero rows where there is none), ``flags`` (P, 3):
    ``moving``, ``planned``, ``final`` (:class:`~whole_body_control.control.Reference`).
    """

    x: np.ndarray
    twist: np.ndarray
    twist_rate: np.ndarray
    q_ref: np.ndarray
    u_ref: np.ndarray
    flags: np.ndarray

    @classmethod
    def of(cls, refs: Sequence[Reference], dof: int) -> References:
        """Stack ``refs`` (one per tick)."""
        P = len(refs)
        q_ref, u_ref = np.zeros((P, dof)), np.zeros((P, dof - 1))
        flags = np.zeros((P, 3), dtype=bool)
        x, twist, rate = np.zeros((P, 8)), np.zeros((P, 8)), np.zeros((P, 8))
        for i, r in enumerate(refs):
            x_conj, twist[i], rate[i], moving, planned, q, u = r.kernel
            x[i] = dq.conj_t(x_conj)
            if planned:
                q_ref[i], u_ref[i] = q, u
            flags[i] = moving, planned, r.final
        return cls(x, twist, rate, q_ref, u_ref, flags)


def sample_references(model: WholeBody, config: ControllerConfig, start: np.ndarray,
                      goal: np.ndarray | Callable[[float], Reference], ticks: int,
                      obstacles: np.ndarray | None = None) -> References:
    """The references of a run of ``ticks`` ticks from ``start`` towards ``goal``: a fixed pose
    (8,) through the :class:`~whole_body_control.planning.ReferenceGenerator` of ``config``'s
    reference mode (its plan around ``obstacles``), or a moving goal ``t -> Reference``, as
    ``run_closed_loop`` makes them."""
    T = config.period
    if callable(goal):
        posture = FollowingPosture(model)  # it depends on the start only: sampled in advance
        return References.of([posture.attach(goal(k * T), start, k * T) for k in range(ticks)],
                             model.dof)
    generator = ReferenceGenerator(model, config)
    if obstacles is not None:
        generator.obstacles = obstacles
    generator.set_goal(goal, 0.0)
    first = generator.reference(start, 0.0)  # makes the plan, if the mode plans
    plan = generator.plan
    if plan is None:
        return References.of([first], model.dof)
    # The plan's references while it runs (s = t from the plan's start at 0, as the generator
    # tests it), then the goal with the plan's end configuration, which holds from there on.
    during = np.arange(min(ticks, math.ceil(plan.duration / T) + 2), dtype=float) * T
    during = during[during < plan.duration]
    x, twist, rate, q_ref, u_ref = plan.references(during)
    rest = References.of([generator.reference(start, len(during) * T)], model.dof)
    flags = np.zeros((len(during), 3), dtype=bool)
    flags[:, 0] = Reference.moving_rows(twist, rate)
    flags[:, 1] = True
    return References(np.vstack((x, rest.x)), np.vstack((twist, rest.twist)),
                      np.vstack((rate, rest.twist_rate)), np.vstack((q_ref, rest.q_ref)),
                      np.vstack((u_ref, rest.u_ref)), np.vstack((flags, rest.flags)))


@dataclass(frozen=True)
class Outcome:
    """A compiled run's summary (:data:`~whole_body_control.sim.metrics.SUMMARY`), the tick
    its stop criterion held at (None: never) and, if asked for, its decimated trace
    (:data:`TRACE`)."""

    summary: dict[str, float]
    converged_tick: int | None
    trace: dict[str, np.ndarray] | None = None


@jit
def closed_loop_t(law: int, q0: np.ndarray, ticks: int, refs: tuple,
                  goal_conj: tuple[float, ...], stop: tuple, kin: tuple, gains: np.ndarray,
                  linear_gains: np.ndarray, settings: np.ndarray, plant: np.ndarray,
                  trace_every: int, qp: tuple):
    """``ticks`` ticks of law ``law`` (0 nonlinear, 1 linear) from ``q0``.

    ``refs``: :class:`References`' arrays ``(x, twist, twist_rate, q_ref, u_ref, flags)``;
    ``goal_conj``: the goal's conjugate, for the goal error while a plan leads there; ``stop``:
    ``(threshold, hold_ticks, command_measure)``, the run stops once the error (or with
    ``command_measure`` the command's norm) has stayed below ``threshold`` for ``hold_ticks``
    ticks towards a final reference (``hold_ticks`` 0: never); ``kin``: the model's
    :attr:`~whole_body_control.model.WholeBody.kinematics`; ``gains``, ``linear_gains``,
    ``settings`` and ``plant``: the laws' gains, the solver's settings and the plant's limits
    :func:`~whole_body_control.jit.pack`-ed.  Returns the run's summary
    (:data:`~whole_body_control.sim.metrics.SUMMARY`), the tick its stop criterion held at (-1:
    never) and the trace arrays (:data:`TRACE`, every ``trace_every`` ticks, none for 0) with
    the number of rows filled.

    ``qp``: ``(solve_qp, collision, obstacles, rows, turn_wheel_acceleration,
    self_collision)``; with ``solve_qp`` the tick is the law's ``solver: qp`` one
    (:func:`~whole_body_control.control.nonlinear.nonlinear_qp_tick_t`,
    :func:`~whole_body_control.control.linear.linear_qp_tick_t`; the rest as they take it).
    """
    rx, rtwist, rrate, rq, ru, rflags = refs
    solve_qp, collision, obstacles, qp_rows, turn_a, self_rows = qp
    threshold, hold_ticks, command_measure = stop
    n = q0.shape[0] - 3
    st = settings[0]
    T = st.period
    rows = (ticks + trace_every - 1) // trace_every if trace_every > 0 else 0
    tr_t, tr_q, tr_u = np.empty(rows), np.empty((rows, 3 + n)), np.empty((rows, 2 + n))
    tr_e, tr_g = np.empty(rows), np.empty(rows)
    q = q0.copy()
    u_prev = np.zeros(2 + n)
    x0, Xi0 = whole_body_state_t(q, kin)
    prev = (x0, Xi0, False, np.zeros(3 + n))
    summary = summary_start_t()
    late_tick = round(TRACKING_FROM / T)
    below = 0
    converged = -1
    filled = 0
    k = 0
    P = rx.shape[0]
    while k < ticks:
        i = min(k, P - 1)
        moving, planned, final = rflags[i, 0], rflags[i, 1], rflags[i, 2]
        x_ref = (rx[i, 0], rx[i, 1], rx[i, 2], rx[i, 3], rx[i, 4], rx[i, 5], rx[i, 6], rx[i, 7])
        twist = (rtwist[i, 0], rtwist[i, 1], rtwist[i, 2], rtwist[i, 3], rtwist[i, 4],
                 rtwist[i, 5], rtwist[i, 6], rtwist[i, 7])
        rate = (rrate[i, 0], rrate[i, 1], rrate[i, 2], rrate[i, 3], rrate[i, 4], rrate[i, 5],
                rrate[i, 6], rrate[i, 7])
        ref = (dq.conj_t(x_ref), twist, rate, moving, planned, rq[i], ru[i])
        if law == 0:
            if solve_qp:
                tick = nonlinear_qp_tick_t(q, kin, ref, prev, u_prev, gains, settings,
                                           collision, obstacles, qp_rows, turn_a, self_rows)[0]
            else:
                tick = nonlinear_tick_t(q, kin, ref, prev, u_prev, gains, settings)
            u_f, x_err, x = tick.solve.u_f, tick.x_err, tick.x
            prev = (tick.x, tick.Xi, True, tick.q_dot)
        else:
            if solve_qp:
                lin = linear_qp_tick_t(q, kin, ref, u_prev, linear_gains, settings, collision,
                                       obstacles, qp_rows, turn_a, self_rows)[0]
            else:
                lin = linear_tick_t(q, kin, ref, u_prev, linear_gains, settings)
            u_f, x_err, x = lin.solve.u_f, lin.x_err, lin.x
        error = dq.error_norm_t(x_err)
        goal_error = error if final else dq.error_norm_t(dq.shortest_t(dq.mult_t(goal_conj, x)))
        # The run's figures, from rest (the command before the first is zero).
        square = summary_add_t(summary, k, u_f, u_prev, q, goal_error, T, st.q_min, st.q_max,
                               late_tick)
        if trace_every > 0 and k % trace_every == 0:
            tr_t[filled] = k * T
            tr_q[filled] = q
            tr_u[filled] = u_f
            tr_e[filled], tr_g[filled] = error, goal_error
            filled += 1
        u_prev = u_f
        q = plant_step_t(q, u_f, T, plant)[0]
        k += 1
        value = math.sqrt(square) if command_measure else error
        below = below + 1 if final and value < threshold else 0
        if hold_ticks > 0 and below >= hold_ticks:
            converged = k
            break
    return summary_values_t(summary, T), converged, tr_t, tr_q, tr_u, tr_e, tr_g, filled


def simulate(model: WholeBody, config: ControllerConfig, start: np.ndarray,
             goal: np.ndarray | Callable[[float], Reference], *, max_time: float = 60.0,
             stop: StopCriterion | None = DEFAULT_STOP, plant_model: WholeBody | None = None,
             trace_every: int = 0, obstacles: np.ndarray | None = None) -> Outcome:
    """One run of ``config``'s law on ``model`` from ``start`` (3 + n,) towards ``goal`` (a
    fixed pose (8,) or ``t -> Reference``) for at most ``max_time`` s, ended by ``stop`` (None:
    never), on a plant with ``plant_model``'s limits (default ``model``'s).

    With ``trace_every`` a trace every that many ticks.  As ``run_closed_loop`` (module
    doc), compiled.  ``solver: qp`` keeps clear of ``obstacles``
    (:func:`~whole_body_control.model.collision.obstacle_rows`' rows; the floor and the arm's
    own base as the robot's collision settings say); it is compiled where the solve can call
    daqp's C entry (:func:`~whole_body_control.control.qp.daqp_c`), else ValueError: run it
    with ``run_closed_loop`` (``study`` does).
    """
    if config.solver == "qp" and not daqp_c():
        raise ValueError("the compiled loop solves a QP through daqp's C entry, which this "
                         "daqp does not offer as checked: use sim.runner.run_closed_loop")
    law = make_controller(model, config)
    if obstacles is not None:
        law.obstacles = obstacles
        if np.any(law.obstacles[:, VELOCITY]):
            raise ValueError("the compiled loop takes obstacles at rest: run moving ones with "
                             "sim.runner.run_closed_loop")
    qp = (config.solver == "qp", *law.qp_inputs()[1:])
    start = model.check_q(start)
    T = config.period
    ticks = round(max_time / T)
    if not callable(goal):
        goal = dq.check_unit_dual_quaternion(goal, "goal")
    refs = sample_references(model, config, start, goal, ticks, obstacles)
    goal_conj = dq.conj_t(tuple(refs.x[0].tolist()) if callable(goal) else
                          tuple(np.asarray(goal, dtype=float).tolist()))
    st = law.solver.settings  # the solver's settings, packed as the controller's step takes them
    plant = pack(PlantLimits.of(plant_model or model))
    stop_ = stop or StopCriterion(hold_ticks=0)
    summary, converged, *trace, filled = closed_loop_t(
        0 if config.law == "nonlinear" else 1, start, ticks,
        (refs.x, refs.twist, refs.twist_rate, refs.q_ref, refs.u_ref, refs.flags), goal_conj,
        (float(stop_.threshold), int(stop_.hold_ticks) if stop is not None else 0,
         stop_.measure == "command"), model.kinematics, pack(NonlinearGains.from_config(config)),
        pack(LinearGains.from_config(config)), st, plant, trace_every, qp)
    out = dict(zip(SUMMARY, summary.tolist(), strict=True))
    tr = None
    if trace_every > 0:
        tr = {name: arr[:filled] for name, arr in zip(TRACE, trace, strict=True)}
    return Outcome(out, None if converged < 0 else converged, tr)

