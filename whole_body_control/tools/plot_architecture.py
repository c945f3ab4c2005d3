"""``python -m whole_body_control.tools.plot_architecture``: docs/architecture.png.

Two panels drawn from the code itself: the package's rooms on their floors with every import
between rooms that the sources make (read from their ``import`` statements, so the picture
cannot drift from the code), and the data flow of one control tick, from the node's inputs to
the command it publishes.
"""

from __future__ import annotations

import argparse
import ast
import sys
from collections import Counter
from pathlib import Path

__all__ = ["FLOORS", "TICK", "main", "room_imports"]

PACKAGE = Path(__file__).resolve().parents[1]

#: The rooms, top floor first; a room imports only rooms on floors below it (and ``config``
#: and ``jit`` from everywhere).  test_architecture.py holds the same table as allow-lists.
FLOORS = (("tools",), ("nodes",), ("records", "report"), ("sim",), ("planning",),
          ("control",), ("model",), ("config", "jit"))

#: Where each room stands in the picture (x; the floor gives y): staggered, so that arrows
#: pass beside the boxes.
_X = {"tools": 2.0, "nodes": 0.9, "records": 0.0, "report": 3.4, "sim": 2.3, "planning": 1.1,
      "control": 2.9, "model": 1.6, "config": 0.4, "jit": 3.0}

#: One tick, from the node's inputs to its command: (where, what, compiled).
TICK = (
    ("nodes/controller.py", "inputs checked, freshness, lockstep gate\n(nodes/supervision.py, "
                            "nodes/lockstep.py)", False),
    ("planning/references.py", "ReferenceGenerator.reference(q, t):\ngoal, plan sample or "
                               "moving goal -> Reference", False),
    ("control/nonlinear.py · linear.py", "law.step(q, reference, t): packs the state,\ncalls "
                                          "the tick kernel, names its result", False),
    ("nonlinear_tick_t · linear_tick_t", "whole-body state (FK, twist Jacobian),\nerror, "
                                         "task M q_dot = c (4.14-4.19, 4.46)", True),
    ("control/solver.py: whole_body_solve_t", "damped solve, clamping (4.47), remap (4.26)\n"
                                              "or nonholonomic columns (4.21)", True),
    ("control/limits.py: *_t", "speed saturation, acceleration limit\n(direction kept)", True),
    ("nodes/controller.py", "wheel_velocities, arm_joint_velocities,\nstatus, controller_state",
     False),
)


def room_imports() -> Counter[tuple[str, str]]:
    """``{(room, imported room): modules}``: how many modules of each room import another."""
    edges: Counter[tuple[str, str]] = Counter()
    for path in PACKAGE.rglob("*.py"):
        rel = path.relative_to(PACKAGE)
        if rel == Path("__init__.py") or rel.parts[0] == "kinematics":
            continue
        room = rel.parts[0] if len(rel.parts) > 1 else rel.stem
        seen = set()
        for node in ast.walk(ast.parse(path.read_text())):
            if isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
                parts = node.module.split(".")
                if parts[0] == "whole_body_control" and len(parts) > 1:
                    seen.add(parts[1])
        edges.update((room, other) for other in seen if other != room)
    return edges


def _draw(output: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib.patches import FancyBboxPatch

    fig, (left, right) = plt.subplots(1, 2, figsize=(13, 7.5),
                                      gridspec_kw={"width_ratios": [1.1, 1.0]})
    where: dict[str, tuple[float, float]] = {}
    for level, rooms in enumerate(FLOORS):
        y = len(FLOORS) - 1 - level
        for room in rooms:
            x = _X[room]
            where[room] = (x, y)
            left.add_patch(FancyBboxPatch((x - 0.55, y - 0.28), 1.1, 0.56, zorder=2,
                                          boxstyle="round,pad=0.02", fc="#dbe8f5", ec="#35618f"))
            left.text(x, y, f"{room}/" if room not in ("config", "jit") else f"{room}.py",
                      ha="center", va="center", fontsize=11, family="monospace", zorder=3)
    for (a, b), count in room_imports().items():
        if b not in where or a not in where or b in ("config", "jit"):
            continue
        (xa, ya), (xb, yb) = where[a], where[b]
        upward = yb >= ya
        left.annotate("", xy=(xb, yb + 0.28 * (1 if yb < ya else -1)),
                      xytext=(xa, ya - 0.28 * (1 if yb < ya else -1)),
                      arrowprops={"arrowstyle": "->", "lw": 0.6 + 0.25 * min(count, 6),
                                  "color": "#c0392b" if upward else "#7f8c8d", "alpha": 0.7,
                                  "connectionstyle": "arc3,rad=0.08"}, zorder=1)
    left.set_xlim(-0.7, 4.1)
    left.set_ylim(-0.7, len(FLOORS) - 0.3)
    left.axis("off")
    left.set_title("rooms and the imports between them, read from the sources (every room\n"
                   "may use config and jit; arrow width: modules importing; red: an import "
                   "up a floor)", fontsize=10)
    for i, (place, what, compiled) in enumerate(TICK):
        y = len(TICK) - 1 - i
        right.add_patch(FancyBboxPatch((0.05, y - 0.36), 0.9, 0.72, boxstyle="round,pad=0.02",
                                       fc="#fdf2d0" if compiled else "#e8f4e8",
                                       ec="#8a6d1f" if compiled else "#2e7d32"))
        right.text(0.5, y + 0.16, place, ha="center", va="center", fontsize=9.5,
                   family="monospace", weight="bold")
        right.text(0.5, y - 0.14, what, ha="center", va="center", fontsize=8.5)
        if i < len(TICK) - 1:
            right.annotate("", xy=(0.5, y - 0.64), xytext=(0.5, y - 0.38),
                           arrowprops={"arrowstyle": "->", "lw": 1.4})
    right.set_xlim(0, 1)
    right.set_ylim(-0.6, len(TICK) - 0.4)
    right.axis("off")
    right.set_title("one control tick (yellow: compiled kernels, one call from Python)",
                    fontsize=10)
    fig.tight_layout()
    fig.savefig(output, dpi=110)
    plt.close(fig)


def main(argv: list[str] | None = None) -> int:
    """Write the picture (default docs/architecture.png)."""
    parser = argparse.ArgumentParser(prog="plot_architecture", description=__doc__.split(
        "\n\n")[0])
    parser.add_argument("--output", type=Path, default=PACKAGE.parent / "docs" /
                        "architecture.png", help="PNG to write")
    args = parser.parse_args(argv)
    _draw(args.output)
    print(args.output)
    return 0


if __name__ == "__main__":
    sys.exit(main())
