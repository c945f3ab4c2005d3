"""Child processes that do not outlive their parent (no rclpy here).

``experiment``, the benchmarks and the test harness start nodes as processes in sessions of
their own (so that a signal meant for one reaches its whole group).  A session of its own also
means that a parent killed with SIGKILL, which cannot clean up, would leave them running -- a
recorder still writing, a robot still publishing.  On Linux, ``prctl(PR_SET_PDEATHSIG)`` makes
the kernel send the child SIGTERM when its parent dies, which every node of this package
handles like SIGINT (zero velocities sent, the bag closed).
"""

from __future__ import annotations

import ctypes
import ctypes.util
import os
import signal
import subprocess
import sys
from collections.abc import Callable, Sequence
from typing import Any

__all__ = ["die_with_parent", "popen", "run", "stop_with_parent"]

_PR_SET_PDEATHSIG = 1


def stop_with_parent(parent: int | None = None) -> Callable[[], None] | None:
    """A ``preexec_fn`` that asks for SIGTERM when the parent dies (None off Linux)."""
    if not sys.platform.startswith("linux"):
        return None
    expected = os.getpid() if parent is None else parent
    libc_name = ctypes.util.find_library("c") or "libc.so.6"

    def preexec() -> None:
        libc = ctypes.CDLL(libc_name, use_errno=True)
        libc.prctl(_PR_SET_PDEATHSIG, signal.SIGTERM, 0, 0, 0)
        if os.getppid() != expected:  # the parent died before prctl: go now
            os.kill(os.getpid(), signal.SIGTERM)

    return preexec


def die_with_parent(parent: int) -> None:
    """Ask for SIGTERM when process ``parent`` dies, from inside the child: the initializer of a
    process pool's workers (``initializer=die_with_parent, initargs=(os.getpid(),)``)."""
    preexec = stop_with_parent(parent)
    if preexec is not None:
        preexec()


def popen(args: Sequence[str], **kwargs: Any) -> subprocess.Popen:
    """``subprocess.Popen`` in a new session, stopped (SIGTERM) if this process dies."""
    kwargs.setdefault("start_new_session", True)
    return subprocess.Popen(list(args), preexec_fn=stop_with_parent(), **kwargs)


def run(args: Sequence[str], *, timeout: float, **kwargs: Any) -> str:
    """Run to the end like ``subprocess.run(check=True, capture_output=True, text=True)``, in a
    child that :func:`popen` ties to this process; its stdout."""
    with popen(args, stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
               **kwargs) as proc:
        try:
            out, err = proc.communicate(timeout=timeout)
        except BaseException:
            os.killpg(proc.pid, signal.SIGTERM)
            proc.wait()
            raise
    if proc.returncode:
        raise subprocess.CalledProcessError(proc.returncode, list(args), out, err)
    return out
