"""The console scripts' entry points (``setup.py``; ``ros2 run whole_body_control NAME`` and
``.venv/bin/NAME`` land here).

Each imports its program only when run, inside a ``try``: Ctrl-C during those imports (rclpy,
numpy, the cached numba kernels: a second or more) then ends the program quietly, as Ctrl-C does
once it runs, with code 0 (nothing had started), instead of a 20-line traceback from the middle
of an import (issue 24).  This module and its package import nothing heavy.
"""

from __future__ import annotations

import importlib
import signal
from collections.abc import Callable

__all__ = ["SCRIPTS"]

#: Console script name -> the module whose ``main()`` it runs.
SCRIPTS = {
    "controller": "whole_body_control.nodes.controller",
    "kinematic_robot": "whole_body_control.nodes.kinematic_robot",
    "mujoco_robot": "whole_body_control.nodes.mujoco_robot",
    "goal_publisher": "whole_body_control.nodes.goal_publisher",
    "recorder": "whole_body_control.nodes.recorder",
    "visualizer": "whole_body_control.nodes.visualizer",
    "replay": "whole_body_control.nodes.replay",
    "param": "whole_body_control.nodes.param",
    "experiment": "whole_body_control.tools.experiment",
    "simulate": "whole_body_control.tools.simulate",
    "study": "whole_body_control.tools.study",
    "tune": "whole_body_control.tools.tune",
    "repair_bag": "whole_body_control.tools.repair_bag",
    "report": "whole_body_control.tools.report",
    "urdf": "whole_body_control.tools.urdf",
    "add_tf": "whole_body_control.tools.add_tf",
}


def _interrupted(exc: BaseException | None) -> bool:
    """Whether ``exc`` came of a KeyboardInterrupt (its cause or context, any depth)."""
    seen: set[int] = set()
    while exc is not None and id(exc) not in seen:
        if isinstance(exc, KeyboardInterrupt):
            return True
        seen.add(id(exc))
        exc = exc.__cause__ or exc.__context__
    return False


def _entry(module: str) -> Callable[[], int]:
    def run() -> int:
        # A SIGINT during the imports is noted here before it raises: C code that an interrupt
        # reaches (numpy importing datetime, rclpy initialising) may turn it into an ImportError
        # that no longer carries it ("PyCapsule_Import could not import module datetime", a
        # loaded machine at 0.05 s).
        interrupts: list[int] = []

        def on_sigint(signum, frame):  # a signal handler's signature
            interrupts.append(signum)
            raise KeyboardInterrupt

        previous = signal.signal(signal.SIGINT, on_sigint)
        try:
            main = importlib.import_module(module).main
        except KeyboardInterrupt:
            return 0
        except Exception as exc:
            # An interrupt that an import turned into another exception:
            # - Ctrl-C inside a C extension's initialisation (rclpy's) raises ImportError
            #   "initialization failed" from the KeyboardInterrupt (a CI run met it), or one
            #   that lost it (above);
            # - Ctrl-C while a class body binds its attributes (scipy's dataclasses) raises,
            #   on Python 3.11, RuntimeError "Error calling __set_name__" from it (a CI run
            #   met it at 0.6 s).
            # Any exception with no interrupt behind it (a missing module) is raised.
            if interrupts or _interrupted(exc):
                return 0
            raise
        finally:
            signal.signal(signal.SIGINT, previous)
        if interrupts:  # caught and dropped inside an import: the program did not start
            return 0
        return main()

    run.__name__ = module.rpartition(".")[2]
    run.__doc__ = f"``{module}.main()``, imported when run (module doc)."
    return run


for _name, _module in SCRIPTS.items():
    globals()[_name] = _entry(_module)
