"""Compile the control kernels into numba's cache now, at install time, instead of in the
first controller start (tens of seconds after an install or an update; the README's measured
table has the figures).

    python -m whole_body_control.tools.precompile

``make venv`` runs it after installing the package; after ``colcon build`` or ``pip install``
run it once yourself (``python3 -m whole_body_control.tools.precompile``).  It steps both laws,
plans once and runs the compiled closed loop of ``study`` for a few ticks, which compiles every
kernel they call (numba caches them next to the sources, keyed by the Python and numba
versions).  Without numba there is nothing to compile, and it says so.  Exit codes: 0 done.
"""

from __future__ import annotations

import argparse
import sys
import time
from collections.abc import Sequence

__all__ = ["main", "precompile"]


def precompile() -> None:
    """Compile (or load from the cache) every kernel a controller, a plan and the compiled
    closed loop call, for the default robot (the kernels' types do not depend on the robot)."""
    from whole_body_control.config import load_controller_config
    from whole_body_control.control import warm_up
    from whole_body_control.model import WholeBody
    from whole_body_control.planning import warm_up as warm_up_planner
    from whole_body_control.sim.batch import simulate

    model = WholeBody.from_yaml()
    config = load_controller_config()
    warm_up(model, config)
    warm_up_planner(model, config)
    q = model.rest_configuration()
    for law in ("nonlinear", "linear"):
        simulate(model, config.replace(law=law), q, model.fkm(q + 0.1), max_time=0.05)


def main(argv: Sequence[str] | None = None) -> int:
    """``python -m whole_body_control.tools.precompile``; returns its exit code."""
    argparse.ArgumentParser(prog="precompile", description=__doc__.split("\n\n")[0]
                            ).parse_args(argv)
    from whole_body_control.jit import JIT_ENABLED

    if not JIT_ENABLED:
        print("precompile: numba is not installed (or WBC_JIT=0): the kernels run as plain "
              "Python, nothing to compile")
        return 0
    started = time.perf_counter()
    precompile()
    print(f"precompile: control kernels compiled or loaded from numba's cache in "
          f"{time.perf_counter() - started:.1f} s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
