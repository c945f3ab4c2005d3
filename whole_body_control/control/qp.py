"""The whole-body solve as a quadratic program (``controller.solver: qp``, docs/constraints.md).

The objective is the pseudoinverse's task (:mod:`whole_body_control.control.solver`) on the
nonholonomic Jacobian: over ``u = [v, w, theta_dot]`` (the base's speeds weighted as there),

    min ||A u - b||^2 + (lambda^2 + mu) ||u - z||^2 + w_N ||P_N (u - z)||^2,

with the law's task ``A u = b``, the same singularity-robust damping ``lambda^2`` and the same
null-space motion ``z`` (a plan's rates, the centring pull); ``P_N`` projects on the task's null
space.  The unconstrained minimiser *is* the damped pseudoinverse's
``z + A^T (A A^T + lambda^2 I)^-1 (b - A z)``, up to the regularisation ``mu``
(:data:`REGULARISATION`): that step from ``z`` lies in the task's row space, so the last term
changes no unconstrained solution.  It says what the null-space motion is worth where
inequalities bind (:data:`NULL_SPACE_WEIGHT`), and it keeps the program well conditioned: with
``mu`` alone the Hessian's null-space eigenvalues were 1e-9, rounding differences of 1e-16
between two runs of the same inputs (the node and a bag's verify) came out as 1e-7 rad/s in
the commands, and bags did not verify to 1e-9.

Always the nonholonomic Jacobian (``base_mapping: auto`` or ``nonholonomic_jacobian``): the
inequalities bound the command sent, and only there is the program's task the motion the robot
makes.  With the thesis's remap the program would weigh a holonomic motion the base does not
make; on thesis 5.2.3.2 that swung the wheels from 4.1 to 13.9 rad/s in a tick
(docs/constraints.md).

The task is an objective, not an equality: its residual is the slack that keeps the program
feasible, and the inequalities are never relaxed.  On the command sent,
``u_f = C u`` (wheel speeds, joint rates):

* the speed limits, ``|u_f| <= u_max``, and with ``limit_acceleration`` the acceleration limits,
  ``|u_f - u_prev| <= a_max T`` of the last command ``u_prev``;
* on each joint, a vector-field inequality (Marinho, Adorno et al., T-RO 2019) at
  ``eta = limit_gain``: ``-eta (q - q_min) <= theta_dot <= eta (q_max - q)``.  A joint slows as it
  nears a limit and comes to rest on it; it never passes it (``eta T < 1``), and one outside its
  limits is driven back in.  No command jumps, unlike clamping a Jacobian column (4.47);
* for each pair of robot part and obstacle within ``obstacle_influence``, the same inequality on
  their distance ``d``: ``J_d q_dot >= -eta_d (d - safety_distance)`` (:func:`qp_rows_t`,
  the distances from :mod:`whole_body_control.model.collision`): the robot slows as it nears an
  obstacle and stops at the safety distance.  With the acceleration limit the base's rows also
  hold at the headings it turns through before it can stop (:func:`braking_turn`).

Where a joint moves towards a limit faster than the acceleration limit lets it slow onto the
vector field (``eta`` above ``a_max / u_max``), the two ranges do not meet: the command then
brakes as hard as the acceleration limit allows (the end of its range nearest the field's).  A
fixed base's wheels are held at zero.

Solved by daqp (Arnstrom et al., 2022: a dual active-set solver, MIT licence; a few
microseconds for these sizes); building the program and reading its solution are compiled
kernels (:func:`qp_problem_t`, :func:`qp_command_t`).  The whole solve is one kernel
(:func:`qp_tick_t`, one compiled call with the law's task and tick around it): it calls
daqp's C entry ``daqp_quadprog`` itself (:func:`daqp_solve_t`; in plain Python through
ctypes), not daqp's Python wrapper, whose call and the Python around it cost more than the
solve.  That entry takes daqp's C structs, whose
layout is daqp's own and not a stable interface: it is used only with a daqp whose layout
was checked at the first solve (:func:`daqp_c`), and otherwise the solve goes through
``daqp.solve`` (:func:`qp_solve`), with the same result.

The command it returns is what the pseudoinverse's solve returns
(:class:`~whole_body_control.control.solver.SolveResult`): no scaling is left to do (``scale``
1), and ``clamped`` marks the joints held by their limit's inequality.
"""

from __future__ import annotations

import functools

import numpy as np

from whole_body_control.control.solver import (
    _GRAM_EPS,
    _NULL,
    SolveResult,
    SolverSettings,
    _centering_t,
    _nonholonomic_task_t,
    _plan_motion_t,
    damping_t,
    feasible_to_holonomic_t,
    task_sigma_t,
)
from whole_body_control.jit import c_function, jit
from whole_body_control.model.base import body_speeds_t, wheel_speeds_t
from whole_body_control.model.collision import distance_rows_t, self_rows_t

__all__ = ["NULL_SPACE_WEIGHT", "REGULARISATION", "QpError", "approach_limit_t",
           "braking_turn", "daqp_c", "daqp_solve_t", "qp_command_t", "qp_problem_t",
           "qp_program_t", "qp_rows_t", "qp_solve", "qp_tick_t"]

#: ``mu``: the least weight on ``||u - z||^2`` (module doc).  Against task singular values of at
#: least the singular region's 0.02 it moves the solution by about mu / 0.02^2 = 2.5e-6 of itself.
REGULARISATION = 1e-9
#: ``w_N``: the weight on ``||P_N (u - z)||^2`` in the task's null space (module doc).
NULL_SPACE_WEIGHT = 1e-4
# A joint's rate within this of its limit's inequality counts as held by it (``clamped``).
_ACTIVE = 1e-9
# An inequality's missing side (daqp's infinity).
_UNBOUNDED = 1e30


class QpError(RuntimeError):
    """daqp is missing: ``solver: qp`` needs it (``pip install daqp``)."""


# daqp's C entry from compiled kernels (module doc).  Its structs, in 8-byte words: the
# versions whose layout :func:`daqp_c` was written against, the room each struct is
# given (more than it takes: a field daqp appends stays inside it, zero), and where the words
# this module sets lie.
_DAQP_C_VERSIONS = ("0.11.0",)
_SETTINGS_WORDS, _PROBLEM_WORDS, _RESULT_WORDS = 64, 32, 32
# DAQPSettings: eps_prox, its 8th word (daqp.solve's eps_prox=0.0 is set there: no proximal
# iterations; the program is positive definite); DAQPResult: exitflag, the first int of its
# 5th word.
_EPS_PROX, _EXITFLAG = 7, 8


def _c_functions() -> tuple:
    """daqp's ``daqp_quadprog`` and ``daqp_default_settings`` as the kernels call them
    (:func:`~whole_body_control.jit.c_function`), made at import (a compiled kernel loaded from
    the cache needs the library's symbols known); None without daqp."""
    try:
        import daqp
    except ImportError:  # pragma: no cover - a dependency of the package
        return None, None
    return (c_function(daqp.__file__, "daqp_quadprog", 3),
            c_function(daqp.__file__, "daqp_default_settings", 1))


_quadprog_c, _default_settings_c = _c_functions()


@functools.cache
def daqp_c() -> bool:
    """Whether the solve calls daqp's C entry (:func:`daqp_solve_t`, module doc): the
    installed daqp is one of :data:`_DAQP_C_VERSIONS`, its default settings lie where this
    module reads them, and a small program solved through the entry and through
    ``daqp.solve`` gives the same solution, to the bit.  Checked once, at the first QP solve;
    False sends every solve through ``daqp.solve``."""
    import ctypes
    from importlib.metadata import PackageNotFoundError, version

    try:
        import daqp

        if version("daqp") not in _DAQP_C_VERSIONS:
            return False
    except (ImportError, PackageNotFoundError):
        return False
    lib = ctypes.CDLL(daqp.__file__)
    st = np.zeros(_SETTINGS_WORDS)
    lib.daqp_default_settings(ctypes.c_void_p(st.ctypes.data))
    ints = st.view(np.int32)
    # primal, dual and zero tolerances; cycle and iteration limits; fval bound; eps and eta
    if not (st[0] == 1e-6 and st[1] == 1e-12 and st[2] == 1e-11 and ints[10] == 10
            and ints[11] == 10000 and st[6] == 1e30 and st[_EPS_PROX] == -1e-6
            and st[_EPS_PROX + 1] == -1.0):
        return False
    H = np.array([[2.0, 0.5, 0.0], [0.5, 1.0, 0.1], [0.0, 0.1, 3.0]])
    f = np.array([1.0, -4.0, 2.0])
    C = np.array([[1.0, 0.0, 0.0], [1.0, 1.0, 0.0], [0.0, 1.0, -1.0], [0.5, 0.0, 1.0]])
    lo, hi = np.array([-1.0, -2.0, -0.5, -1e30]), np.array([1.0, 1.5, 0.5, 0.2])
    u, exitflag = daqp_solve_t(H, f, C, lo, hi)
    theirs, _, flag, _ = daqp.solve(H, f, C, hi, lo, eps_prox=0.0)
    return bool(exitflag == flag == 1 and np.array_equal(u, theirs))


@jit
def _daqp_buffers(H: np.ndarray, f: np.ndarray, C: np.ndarray, lo: np.ndarray,
                  hi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(work, u)``: daqp's structs for ``min 1/2 u'Hu + f'u, lo <= C u <= hi`` (all general
    constraints) in one float array -- DAQPSettings, DAQPProblem, DAQPResult, the duals and
    the constraints' senses (all zero: inequalities) -- and the solution's array, which the
    result points to.  The arrays passed must be C-contiguous and outlive the solve."""
    n, m = H.shape[0], C.shape[0]
    p, r = _SETTINGS_WORDS, _SETTINGS_WORDS + _PROBLEM_WORDS
    lam = r + _RESULT_WORDS
    work = np.zeros(lam + m + m // 2 + 1)
    words = work.view(np.int64)
    u = np.zeros(n)
    words[p] = n | (m << 32)  # int n, int m; ms = 0 (no simple bounds)
    words[p + 2] = H.ctypes.data
    words[p + 3] = f.ctypes.data
    words[p + 4] = C.ctypes.data
    words[p + 5] = hi.ctypes.data  # bupper, then blower
    words[p + 6] = lo.ctypes.data
    words[p + 7] = work[lam + m:].ctypes.data  # sense; break points none, nh 0, a QP
    words[r] = u.ctypes.data
    words[r + 1] = work[lam:].ctypes.data
    return work, u  # the settings (from word 0): daqp's defaults, written before the solve


@jit
def daqp_solve_t(H: np.ndarray, f: np.ndarray, C: np.ndarray, lo: np.ndarray, hi: np.ndarray
                 ) -> tuple[np.ndarray, int]:
    """``(u, exitflag)``: daqp's solution of ``min 1/2 u'Hu + f'u, lo <= C u <= hi``, through
    its C entry (:func:`daqp_c` must hold), as ``daqp.solve(H, f, C, hi, lo, eps_prox=0.0)``
    gives it (``exitflag`` >= 1: solved)."""
    for a in (f, lo, hi):
        if not a.flags.c_contiguous:
            raise ValueError("daqp_solve_t takes C-contiguous arrays")
    if not (H.flags.c_contiguous and C.flags.c_contiguous):
        raise ValueError("daqp_solve_t takes C-contiguous arrays")
    work, u = _daqp_buffers(H, f, C, lo, hi)
    p, r = _SETTINGS_WORDS, _SETTINGS_WORDS + _PROBLEM_WORDS
    _default_settings_c(work.ctypes.data)
    work[_EPS_PROX] = 0.0
    _quadprog_c(work[r:].ctypes.data, work[p:].ctypes.data, work.ctypes.data)
    # Read after the solve: the workspace lives until here (the arguments are the caller's).
    return u, work[r:].view(np.int32)[_EXITFLAG]


@jit
def qp_problem_t(A: np.ndarray, b: np.ndarray, qs: np.ndarray, planned: bool,
                 q_ref: np.ndarray, u_ref: np.ndarray, u_prev: np.ndarray,
                 settings: np.ndarray, dist_J: np.ndarray, dist_lo: np.ndarray):
    """The program of the module doc for a law's task ``A`` (6, 3 + n), ``b`` (6,) at ``qs``.

    Arguments as :func:`~whole_body_control.control.solver.whole_body_solve_t` takes them, but
    ``moving``, which changes nothing here (``settings``: the
    :class:`~whole_body_control.control.solver.SolverSettings` packed); ``dist_J`` (k, 3 + n)
    and ``dist_lo`` (k,): obstacle rows ``dist_J q_dot >= dist_lo`` in holonomic rates
    (:func:`qp_rows_t`), none for k = 0.
    Returns ``(H, f, C, lo, hi, vf_lo, vf_hi, sigma)``: minimise
    ``1/2 u^T H u + f^T u`` subject to ``lo <= C u <= hi``; the first 2 + n rows of ``C`` map
    ``u`` to the command ``u_f``, the rest are the obstacle rows; ``vf_lo``, ``vf_hi`` (n,) the
    joints' vector-field bounds; ``sigma`` the smallest task singular value.
    """
    st = settings[0]
    n = qs.shape[0] - 3
    phi = qs[2]
    q_arm = qs[3:]
    Am = _nonholonomic_task_t(A, phi, st)
    nb = 2
    m = nb + n
    z = _centering_t(q_arm, nb, st)
    if planned:
        z = z + _plan_motion_t(qs, q_ref, u_ref, nb, st)
    G = Am.T @ Am
    w, V = np.linalg.eigh(G)  # ascending
    sigma = task_sigma_t(w)
    rho = damping_t(sigma, st.damping, st.singular_region) + REGULARISATION
    H = G.copy()
    for i in range(m):
        H[i, i] += rho
    f = -(Am.T @ b + rho * z)
    # The task's null directions get NULL_SPACE_WEIGHT on ||u - z||^2 (module doc).
    null = max(_NULL * _NULL, _GRAM_EPS * w[m - 1])
    for i in range(m):
        if w[i] <= null:
            v = V[:, i]
            H += NULL_SPACE_WEIGHT * np.outer(v, v)
            f -= NULL_SPACE_WEIGHT * (v @ z) * v
    # C: the wheel speeds of each base coordinate (the formula is linear: its values on unit
    # inputs are the columns), the joint rates as they are.
    C = np.zeros((2 + n, m))
    C[0, 0], C[1, 0] = wheel_speeds_t(st.base_weight, 0.0, st.wheel_radius,
                                      st.half_wheel_separation)
    C[0, 1], C[1, 1] = wheel_speeds_t(0.0, st.base_weight * st.w_rot, st.wheel_radius,
                                      st.half_wheel_separation)
    for j in range(n):
        C[2 + j, nb + j] = 1.0
    lo, hi, vf_lo, vf_hi = _command_bounds_t(q_arm, u_prev, st)
    k = dist_J.shape[0]
    if k:
        # The rows in u, as the task's are: J_d G with q_dot = G u (4.21, weighted)
        C = np.vstack((C, _nonholonomic_task_t(dist_J, phi, st)))
        lo = np.concatenate((lo, dist_lo))
        hi = np.concatenate((hi, np.full(k, _UNBOUNDED)))
    return H, f, C, lo, hi, vf_lo, vf_hi, sigma


@jit
def _command_bounds_t(q_arm: np.ndarray, u_prev: np.ndarray, st: SolverSettings
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``(lo, hi, vf_lo, vf_hi)``: the bounds on the command ``u_f`` (speed, acceleration, a
    fixed base, the joints' vector field, module doc), and the field's own bounds (n,)."""
    n = q_arm.shape[0]
    lo, hi = -st.u_max.copy(), st.u_max.copy()
    if st.limit_acceleration:
        lo = np.maximum(lo, u_prev - st.du_max)
        hi = np.minimum(hi, u_prev + st.du_max)
    if st.base_fixed:
        lo[0] = lo[1] = hi[0] = hi[1] = 0.0
    eta = st.limit_gain
    vf_lo = -eta * (q_arm - st.q_min)
    vf_hi = eta * (st.q_max - q_arm)
    for j in range(n):
        a, c = lo[2 + j], hi[2 + j]
        if max(a, vf_lo[j]) <= min(c, vf_hi[j]):
            lo[2 + j], hi[2 + j] = max(a, vf_lo[j]), min(c, vf_hi[j])
        elif c < vf_lo[j]:
            lo[2 + j] = c  # the field pushes up faster than the limits allow: all they allow
        else:
            hi[2 + j] = a
    return lo, hi, vf_lo, vf_hi


@jit
def qp_command_t(u: np.ndarray, solved: bool, C: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 vf_lo: np.ndarray, vf_hi: np.ndarray, sigma: float, qs: np.ndarray,
                 settings: np.ndarray) -> SolveResult:
    """The command of the program's solution ``u``, as the pseudoinverse's solve returns one.

    ``u_f = C u``, kept within ``[lo, hi]`` (the solver's tolerance is 1e-6 on constraints).
    Where daqp found no solution (``solved`` False; the program is feasible by construction,
    so this is a solver failure) the command is the smallest one within the bounds.  The
    holonomic rates ``q_dot`` are those ``u_f`` produces.
    """
    st = settings[0]
    n = qs.shape[0] - 3
    u_f = C[:2 + n] @ u if solved else np.zeros(2 + n)
    for i in range(2 + n):
        u_f[i] = min(max(u_f[i], lo[i]), hi[i])
    q_dot = feasible_to_holonomic_t(u_f, qs[2], st.wheel_radius, st.half_wheel_separation)
    clamped = np.zeros(n, dtype=np.bool_)
    for j in range(n):
        r = u_f[2 + j]
        clamped[j] = r >= vf_hi[j] - _ACTIVE or r <= vf_lo[j] + _ACTIVE
    return SolveResult(u_f, q_dot, clamped, 1.0, sigma, 1.0, True)


@jit
def _qp_command_plain_t(u: np.ndarray, solved: bool, C: np.ndarray, lo: np.ndarray,
                        hi: np.ndarray, vf_lo: np.ndarray, vf_hi: np.ndarray, sigma: float,
                        qs: np.ndarray, settings: np.ndarray) -> tuple:
    """:func:`qp_command_t` as a plain tuple, for a Python caller (as the laws' plain ticks)."""
    return qp_command_t(u, solved, C, lo, hi, vf_lo, vf_hi, sigma, qs, settings)[:]


@jit
def approach_limit_t(d, gain: float, safety: float):
    """How fast the program lets a robot part approach an obstacle at distance ``d`` (m/s, a
    float or an array): ``gain (d - safety)``, the vector-field inequality's right side
    (module doc; the plans keep to it too, :mod:`whole_body_control.planning.plan`)."""
    return gain * (d - safety)


@jit
def qp_rows_t(qs: np.ndarray, kin: tuple, collision: np.ndarray, obstacles: np.ndarray,
              influence: float, gain: float, safety: float, turn: float, self_collision: bool
              ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(J, lo, d)``: the program's obstacle rows at ``qs`` -- for every pair of robot part and
    obstacle within ``influence``, ``J q_dot >= -gain (d - safety)`` (Marinho, Adorno et al.'s
    vector-field inequality on the distance ``d``, :func:`approach_limit_t`; an obstacle that
    moves adds its own rate of the distance, ``J q_dot + rate >= ...``) -- and the distances
    (:func:`~whole_body_control.model.collision.distance_rows_t`); ``obstacles`` holds the
    floor where it counts; with ``self_collision`` the arm's distances to its own base are rows
    too (:func:`~whole_body_control.model.collision.self_rows_t`).

    ``turn``: the heading the base will have turned through by the time it can stop (rad,
    :func:`braking_turn`).  The base's rows then hold at the headings half and all of that
    turn ahead too: a base that drives along an obstacle while it turns towards it cannot slow
    faster than the acceleration limit lets it, and the row at its present heading alone let
    it gather a speed that then carried it 13 mm into the safety distance.
    """
    d, J, part, rate = distance_rows_t(qs, kin, collision, obstacles, influence)
    nb = 0
    for i in range(part.shape[0]):
        if part[i] == 0:
            nb += 1
    if turn != 0.0 and nb:
        # The base moves along its heading: a row at the heading turned by a reads the same
        # motion with its gradient turned by -a (d' = g . e(phi + a) v = (R(-a) g) . e(phi) v).
        k = d.shape[0]
        J2 = np.empty((k + 2 * nb, J.shape[1]))
        d2, rate2 = np.empty(k + 2 * nb), np.empty(k + 2 * nb)
        J2[:k], d2[:k], rate2[:k] = J, d, rate
        r = k
        for a in (0.5 * turn, turn):
            c, s = np.cos(a), np.sin(a)
            for i in range(k):
                if part[i] == 0:
                    J2[r] = J[i]
                    J2[r, 0] = c * J[i, 0] + s * J[i, 1]
                    J2[r, 1] = -s * J[i, 0] + c * J[i, 1]
                    d2[r], rate2[r] = d[i], rate[i]
                    r += 1
        J, d, rate = J2, d2, rate2
    if self_collision:
        ds, Js, _ = self_rows_t(qs, kin, collision, influence)
        J = np.vstack((J, Js))
        d = np.concatenate((d, ds))
        rate = np.concatenate((rate, np.zeros(ds.shape[0])))
    return J, -approach_limit_t(d, gain, safety) - rate, d


@jit
def qp_program_t(A: np.ndarray, b: np.ndarray, qs: np.ndarray, ref: tuple, u_prev: np.ndarray,
                 settings: np.ndarray, kin: tuple, collision: np.ndarray, obstacles: np.ndarray,
                 rows: np.ndarray, turn_wheel_acceleration: float, self_collision: bool):
    """One tick's program: its obstacle rows (:func:`qp_rows_t`) and :func:`qp_problem_t` in
    one compiled call (the Python between them cost more than both).

    ``obstacles`` with the floor where it counts; ``rows``: ``[influence, gain, safety]``;
    ``turn_wheel_acceleration``: the wheels' acceleration limit where the base's rows hold at
    the headings it turns through before it can stop (:func:`braking_turn`), 0 for none.
    Returns :func:`qp_problem_t`'s ``(H, f, C, lo, hi, vf_lo, vf_hi, sigma)`` and the least
    distance (NaN with no obstacle, inf with none in range).
    """
    _, _, _, _, planned, q_ref, u_ref = ref
    clearance = np.nan
    if obstacles.shape[0] == 0 and not self_collision:
        dist_J, dist_lo = np.zeros((0, qs.shape[0])), np.zeros(0)
    else:
        st = settings[0]
        turn = 0.0
        if turn_wheel_acceleration > 0.0:
            turn = braking_turn(u_prev, st.wheel_radius, st.half_wheel_separation,
                                turn_wheel_acceleration)
        dist_J, dist_lo, d = qp_rows_t(qs, kin, collision, obstacles, rows[0], rows[1], rows[2],
                                       turn, self_collision)
        clearance = d.min() if d.shape[0] else np.inf
    H, f, C, lo, hi, vf_lo, vf_hi, sigma = qp_problem_t(A, b, qs, planned, q_ref, u_ref, u_prev,
                                                        settings, dist_J, dist_lo)
    return H, f, C, lo, hi, vf_lo, vf_hi, sigma, clearance


def qp_solve(program: tuple, qs: np.ndarray, settings: np.ndarray) -> tuple:
    """Solve a tick's program (:func:`qp_program_t`'s first eight) with daqp: the fields of a
    :class:`~whole_body_control.control.solver.SolveResult` as a plain tuple (what the laws'
    ticks hand :meth:`~whole_body_control.control.common.ControlLaw._result`)."""
    H, f, C, lo, hi, vf_lo, vf_hi, sigma = program
    u, _, exitflag, _ = _daqp().solve(H, f, C, hi, lo, eps_prox=0.0)
    solved = _solved_t(exitflag)
    u = np.asarray(u, dtype=float) if solved else np.zeros(H.shape[0])
    return _qp_command_plain_t(u, solved, C, lo, hi, vf_lo, vf_hi, sigma, qs, settings)


@jit
def _solved_t(exitflag: int) -> bool:
    """Whether daqp's exit flag says it solved the program (1: optimal, 2: optimal with soft
    constraints; below 1 it failed)."""
    return exitflag >= 1


@jit
def braking_turn(u_prev: np.ndarray, r: float, b: float, wheel_acceleration_max: float
                 ) -> float:
    """The heading the base turns through, at the last command ``u_prev``'s turn rate, until
    both wheels can be at rest at their acceleration limit (rad; ``r``, ``b``: the wheel radius
    and half separation).  Each wheel slows on its own, so the faster one sets the time."""
    _, w = body_speeds_t(u_prev[0], u_prev[1], r, b)
    return w * max(abs(u_prev[0]), abs(u_prev[1])) / wheel_acceleration_max


def _daqp():
    try:
        import daqp
    except ImportError as exc:  # pragma: no cover - a dependency of the package
        raise QpError("controller.solver: qp needs daqp (pip install daqp)") from exc
    return daqp


@jit
def qp_tick_t(A: np.ndarray, b: np.ndarray, qs: np.ndarray, ref: tuple, u_prev: np.ndarray,
              settings: np.ndarray, kin: tuple, collision: np.ndarray, obstacles: np.ndarray,
              rows: np.ndarray, turn_wheel_acceleration: float, self_collision: bool
              ) -> tuple[SolveResult, float]:
    """The whole QP solve of a tick in one compiled call: :func:`qp_program_t` (arguments as
    there), solved by daqp's C entry (:func:`daqp_solve_t`, where :func:`daqp_c` holds), read
    by :func:`qp_command_t`.  Returns the solve and the least distance."""
    H, f, C, lo, hi, vf_lo, vf_hi, sigma, clearance = qp_program_t(
        A, b, qs, ref, u_prev, settings, kin, collision, obstacles, rows,
        turn_wheel_acceleration, self_collision)
    u, exitflag = daqp_solve_t(H, f, C, lo, hi)
    solved = _solved_t(exitflag)
    return qp_command_t(u, solved, C, lo, hi, vf_lo, vf_hi, sigma, qs, settings), clearance
