"""Launch-free harness for tests that start ROS nodes as processes.

Fixtures (import them in a test module or conftest):

* ``ros_domain`` -- a fresh ``ROS_DOMAIN_ID`` for the test, with
  ``ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST``, set in ``os.environ`` (children inherit it) and
  restored afterwards;
* ``processes`` -- a :class:`Processes` that starts ``python -m whole_body_control.nodes.X`` (or
  any command) with logs in ``tmp_path``, and at teardown stops every child (SIGINT, then SIGKILL
  after a grace period) and fails the test on a traceback in any child's output or a bad exit
  code;
* ``wait_for(predicate, timeout)`` -- poll until true or fail, no fixed sleeps;
* ``private_node(name)`` -- a node of the test process in a context of its own, with an
  executor, torn down on exit.
"""

from __future__ import annotations

import contextlib
import itertools
import os
import signal
import subprocess
import sys
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import pytest
import rclpy
from rclpy.executors import SingleThreadedExecutor

from whole_body_control.tools.children import popen

#: The domains this session takes its own from: 20..99, or ``WBC_TEST_DOMAINS=LO-HI`` (two
#: suites at once on one machine, each in its own range: their nodes would otherwise meet).
_LO, _HI = (int(v) for v in os.environ.get("WBC_TEST_DOMAINS", "20-99").split("-"))
_DOMAINS = itertools.count(os.getpid() % ((_HI - _LO + 1) // 2))


def next_domain() -> int:
    """A domain id not used by another test of this session (20..99, or ``_LO.._HI``)."""
    return _LO + next(_DOMAINS) % (_HI - _LO + 1)


@pytest.fixture
def ros_domain(monkeypatch) -> int:
    domain = next_domain()
    monkeypatch.setenv("ROS_DOMAIN_ID", str(domain))
    monkeypatch.setenv("ROS_AUTOMATIC_DISCOVERY_RANGE", "LOCALHOST")
    return domain


def wait_for(predicate: Callable[[], bool], timeout: float, what: str,
             poll: Callable[[], None] | None = None) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if poll is not None:
            poll()
        if predicate():
            return
        time.sleep(0.01)
    pytest.fail(f"timed out after {timeout} s waiting for {what}")


@contextlib.contextmanager
def private_node(name: str):
    """``(node, executor)`` in a private context (the test's own ROS_DOMAIN_ID)."""
    context = rclpy.Context()
    rclpy.init(context=context)
    node = rclpy.create_node(name, context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    try:
        yield node, executor
    finally:
        executor.shutdown()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


@contextlib.contextmanager
def node_with_helper(make_node, args: list[str] | None = None):
    """``(node, helper, executor)``: the node under test, built by ``make_node(context=...)``
    from ROS arguments ``args``, and a helper node to talk to it, in a private context with one
    executor; all of it torn down afterwards."""
    context = rclpy.Context()
    rclpy.init(args=args, context=context)
    node = make_node(context=context)
    helper = rclpy.create_node("helper", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(helper)
    try:
        yield node, helper, executor
    finally:
        executor.shutdown()
        helper.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


class Processes:
    """Children of one test; see the module docs."""

    # A node's exit waits up to FLUSH_TIMEOUT (4 s) for its reliable subscribers' acks; when
    # they all stop at once, the ones that left are given up only then (measured: the
    # controller of test_faults exits 2.8-2.9 s after SIGINT on a quiet machine).  The grace
    # leaves that wait room on a loaded 2-core machine (5 s was exceeded once in CI).
    def __init__(self, log_dir: Path, grace: float = 10.0) -> None:
        self.log_dir = log_dir
        self.grace = grace
        self.children: list[tuple[str, subprocess.Popen, Path, Sequence[int]]] = []

    def start(self, name: str, command: Sequence[str], *, ok_codes: Sequence[int] = (0,),
              cwd: Path | None = None) -> subprocess.Popen:
        log = self.log_dir / f"{name}.log"
        with log.open("w") as out:  # the child keeps its own copy of the descriptor
            # In a session of its own, and SIGTERM'd by the kernel if pytest dies.
            proc = popen(command, stdout=out, stderr=subprocess.STDOUT,
                         stdin=subprocess.DEVNULL, cwd=cwd)
        self.children.append((name, proc, log, ok_codes))
        return proc

    def node(self, module: str, *ros_args: str, name: str | None = None,
             ok_codes: Sequence[int] = (0,)) -> subprocess.Popen:
        cmd = [sys.executable, "-m", f"whole_body_control.nodes.{module}"]
        if ros_args:
            cmd += ["--ros-args", *ros_args]
        return self.start(name or module, cmd, ok_codes=ok_codes)

    def log(self, name: str) -> str:
        for n, _p, log, _c in self.children:
            if n == name:
                return log.read_text()
        raise KeyError(name)

    def stop(self, proc: subprocess.Popen, sig: int = signal.SIGINT) -> int:
        if proc.poll() is None:
            proc.send_signal(sig)
        try:
            return proc.wait(timeout=self.grace)
        except subprocess.TimeoutExpired:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
            pytest.fail(f"process {proc.args} ignored signal {sig}; killed")

    def stop_all(self) -> list[str]:
        problems = []
        for _name, proc, _log, _ok in self.children:
            if proc.poll() is None:
                proc.send_signal(signal.SIGINT)
        for name, proc, log, ok_codes in self.children:
            try:
                code = proc.wait(timeout=self.grace)
            except subprocess.TimeoutExpired:
                os.killpg(proc.pid, signal.SIGKILL)
                proc.wait()
                problems.append(f"{name} did not stop on SIGINT within {self.grace} s")
                continue
            text = log.read_text()
            if "Traceback" in text:
                start = text.index("Traceback")
                problems.append(f"{name} printed a traceback:\n{text[start:start + 4000]}")
            if code not in ok_codes:
                problems.append(f"{name} exited with {code}:\n{text[-2000:]}")
        return problems


@pytest.fixture
def processes(tmp_path, ros_domain):
    procs = Processes(tmp_path)
    yield procs
    problems = procs.stop_all()
    if problems:
        pytest.fail("\n".join(problems))
