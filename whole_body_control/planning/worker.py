"""Plans made off the control loop: the inverse kinematics in a worker process (issue 25).

A plan's cost is its inverse kinematics (tens of milliseconds) and the forward kinematics of
its display paths (up to ten); its timing takes a tenth of a millisecond.  The controller node
in real time hands a goal to a :class:`PlanWorker` and keeps ticking
(:class:`~whole_body_control.planning.references.ReferenceGenerator` with ``background=True``);
at the first tick after the answer came the plan is timed again from it (the same plan, made
in a tenth of a millisecond) and followed.

A process, not a thread: the solver is Python around short compiled and LAPACK calls, and a
thread running it takes the interpreter from the loop at every one of the loop's own releases
of it (measured: gaps of 30-55 ms between commands at 100 Hz, against 10 ms).  A process also
makes a planning budget real: an answer that is late is not waited for, and the process is
killed and started again, so it costs no more CPU.  It is started at once (building the model
and loading the compiled kernels takes one to two seconds, before the first goal) and ends with
its parent: it leaves when its socket closes, which a parent killed with SIGKILL closes too.
"""

from __future__ import annotations

import os
import signal
import socket
import subprocess
import sys
import time
from multiprocessing.connection import Connection

import numpy as np

from whole_body_control.config import ControllerConfig, RobotConfig
from whole_body_control.planning.plan import PlanState

__all__ = ["NICENESS", "WALL_FACTOR", "PlanJob", "PlanWorker", "serve"]

#: A plan is given up when the worker has spent its budget of CPU time on it, or this many
#: times the budget on the wall clock (a machine too busy to give the worker any time).
WALL_FACTOR = 10.0
_CLOCK_TICKS = os.sysconf("SC_CLK_TCK") if hasattr(os, "sysconf") else 100

#: How much lower the worker's scheduling priority is than its node's (``nice``): on a machine
#: with fewer free cores than busy processes, a tick that is due preempts a plan being made,
#: and the plan takes the time the loop leaves.  The worker also runs as ``SCHED_BATCH``, so
#: that its waking up never preempts the node: at nice 0 or 5 the node's send of a job to it
#: took 1-3.6 ms (the kernel ran the woken worker first), as batch 0.06 ms; a new goal's
#: tick then no longer stood out of the loop's gaps (``bench/goal_stream.py``).
NICENESS = 10


class PlanJob:
    """One plan being made: for ``goal`` from ``q_start`` under ``config``, asked for at the
    tick at ``t``."""

    def __init__(self, number: int, goal: np.ndarray, q_start: np.ndarray | PlanState, t: float,
                 config: ControllerConfig, obstacles: np.ndarray | None = None) -> None:
        self.number = number
        self.config = config
        #: The obstacles the plan keeps clear of (as at the tick it was asked for), or None.
        self.obstacles = obstacles
        self.goal = goal
        self.q_start = q_start
        self.t = t
        self.started = time.perf_counter()
        #: The worker's CPU time (s) when the job started (None: not readable here).
        self.cpu_started: float | None = None
        #: ``(IKResult, paths)`` (:func:`serve`) or the planner's exception, once it came.
        self.answer: tuple | BaseException | None = None
        #: s of CPU time the worker spent on it (known with the answer).
        self.seconds = 0.0

    def elapsed(self) -> float:
        """Wall-clock seconds since the plan was asked for."""
        return time.perf_counter() - self.started


class PlanWorker:
    """A process that plans one goal at a time for ``robot`` (warmed up on ``config``)."""

    def __init__(self, robot: RobotConfig, config: ControllerConfig) -> None:
        self.robot = robot
        self.config = config  # the warm-up's; each job carries its own
        self._process: subprocess.Popen | None = None
        self._conn: Connection | None = None
        self._number = 0
        self._job: PlanJob | None = None
        #: Whether the process has built its model (a job's time counts from then).
        self.ready = False
        self.start()

    def start(self) -> None:
        """Start the process (it builds the model and warms its kernels up)."""
        # A fresh interpreter on one end of a socket pair: no fork of a process with DDS
        # threads, and no re-import of the caller's main module (multiprocessing's spawn).
        # Its own process group: a terminal's Ctrl-C (sent to the whole group) reaches only
        # the node, which ends this process; it did reach the worker too, and one that was
        # still importing printed a traceback.  Were the node killed, the worker leaves when
        # its end of the socket closes.
        ours, theirs = socket.socketpair()
        self._process = subprocess.Popen(
            [sys.executable, "-m", "whole_body_control.planning.worker_main",
             str(theirs.fileno())],
            pass_fds=(theirs.fileno(),), stdin=subprocess.DEVNULL, process_group=0)
        theirs.close()
        self._conn = Connection(ours.detach())
        self._conn.send((self.robot, self.config))
        self.ready = False

    def submit(self, goal: np.ndarray, q_start: np.ndarray | PlanState, t: float,
               config: ControllerConfig, obstacles: np.ndarray | None = None) -> PlanJob:
        """Ask for the plan to ``goal`` from ``q_start`` (a configuration at rest, or a
        :class:`~whole_body_control.planning.plan.PlanState` of a plan's motion) under
        ``config``, clear of ``obstacles`` (:func:`~whole_body_control.model.collision.
        obstacle_rows`)."""
        if self._process is None or self._process.poll() is not None:
            self.start()
        assert self._conn is not None
        self._number += 1
        obstacles = None if obstacles is None or not len(obstacles) else np.array(obstacles)
        start = q_start if isinstance(q_start, PlanState) else np.array(q_start, dtype=float)
        job = PlanJob(self._number, np.array(goal, dtype=float), start, t, config, obstacles)
        self._job = job
        self._conn.send((job.number, job.goal, job.q_start, config, obstacles))
        job.cpu_started = self.cpu_seconds()
        self.poll()  # a ready message waiting: the job's time counts from now
        return job

    def cpu_seconds(self) -> float | None:
        """The worker process's CPU time so far (s; Linux's /proc, 10 ms steps), or None."""
        if self._process is None:
            return None
        try:
            with open(f"/proc/{self._process.pid}/stat") as stat:
                fields = stat.read().rpartition(")")[2].split()
            return (int(fields[11]) + int(fields[12])) / _CLOCK_TICKS  # utime, stime
        except (OSError, ValueError, IndexError):
            return None

    def spent(self, job: PlanJob) -> float:
        """The CPU time the worker has spent on ``job`` so far (s); the wall-clock time where
        the CPU time cannot be read.  A busy machine stretches the wall-clock time of a plan
        (the worker yields to every other process), not its CPU time."""
        now = self.cpu_seconds()
        if now is None or job.cpu_started is None:
            return job.elapsed()
        return now - job.cpu_started

    def poll(self) -> bool:
        """Whether the current job has its answer (:attr:`PlanJob.answer`); never blocks."""
        job, conn = self._job, self._conn
        if conn is None:
            return False
        if job is not None and job.answer is not None:
            return True
        try:
            while conn.poll():
                number, answer, seconds = conn.recv()
                if number == 0:  # the process is ready: a waiting job's time starts now
                    self.ready = True
                    if job is not None:
                        job.started = time.perf_counter()
                        job.cpu_started = self.cpu_seconds()
                elif job is not None and number == job.number:
                    job.answer, job.seconds = answer, seconds
        except (EOFError, OSError):
            code = None if self._process is None else self._process.poll()
            if job is not None:  # the tick raises it: the node halts, the next plan restarts it
                job.answer = ValueError(f"the planner's worker process ended (exit code {code})"
                                        "; it starts again for the next plan")
            self._process = None
        return job is not None and job.answer is not None

    def forget(self) -> None:
        """Drop the current job: its answer, when it comes, is not taken (the process finishes
        it first; a goal's inverse kinematics takes tens of milliseconds)."""
        self._job = None

    def abandon(self) -> None:
        """Give up the current job: the process is killed (it stops computing) and started
        again for the next goal."""
        self._job = None
        self.close()
        self.start()

    def close(self) -> None:
        """End the process."""
        if self._conn is not None:
            self._conn.close()  # it leaves when its end of the pipe closes
            self._conn = None
        if self._process is not None:
            if self._process.poll() is None:
                self._process.kill()
            self._process.wait(timeout=5.0)
            self._process = None


def serve(conn: Connection) -> None:
    """The worker process: build the model, then answer jobs until the pipe closes.

    An answer is ``(IKResult, paths)``: the inverse kinematics, and the plan's display paths
    (``{(kind, step): array}``, :meth:`~whole_body_control.planning.plan.WholeBodyPlan.
    keep_paths`) -- forward kinematics of every pose, milliseconds the tick need not spend.
    """
    from whole_body_control.model.whole_body import WholeBody
    from whole_body_control.planning.ik import OBSTACLE_MARGIN, solve_ik
    from whole_body_control.planning.plan import plan_from_ik, warm_up

    # (The process has its own group, so a terminal's Ctrl-C does not reach it; a SIGINT sent
    # to it alone is ignored too: the node's pipe closing ends it.)
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:  # (Linux; elsewhere, or where it is not allowed, the plan competes with the loop)
        os.sched_setscheduler(0, os.SCHED_BATCH, os.sched_param(0))
    except (OSError, AttributeError):
        pass
    try:
        os.nice(NICENESS)
    except OSError:
        pass
    try:
        robot, config = conn.recv()
    except (EOFError, OSError):
        return
    model = WholeBody(robot)
    warm_up(model, config)  # compile or load the kernels, import Ruckig
    try:
        conn.send((0, None, 0.0))  # ready
    except OSError:
        return  # the node ended while this process warmed up
    while True:
        try:
            number, goal, q_start, config, obstacles = conn.recv()
        except (EOFError, OSError):
            return  # the node ended (or was killed: its end of the pipe closed)
        started = time.process_time()
        try:
            q = q_start.q if isinstance(q_start, PlanState) else q_start  # moving, or at rest
            ik = solve_ik(model, goal, q[3:], obstacles=obstacles,
                          clearance=config.safety_distance + OBSTACLE_MARGIN)
            plan = plan_from_ik(model, q_start, ik, config, obstacles)
            step = plan.display_step
            answer: tuple | BaseException = (ik, {
                ("base", step): plan.base_path(step),
                ("end_effector", step): plan.end_effector_path(step)}, plan.timing)
        except Exception as exc:  # the node's tick raises it, as if it had planned itself
            answer = exc
        try:
            conn.send((number, answer, time.process_time() - started))
        except OSError:
            return
