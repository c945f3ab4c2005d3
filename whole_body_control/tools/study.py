"""``study``: a controller on many goals at once, crossed with a grid of its parameters.

    study [--goals KIND ... | --scenario S | --goals-file F] [--count N] [--seed S]
          [--law LAW ...] [--grid NAME=V1,V2 ...] [--set NAME=V ...] [--plant P]
          [--output DIR] [--scheduler ADDRESS] [--workers N]

Goals come from seeded sets by kind (``ahead``, ``any-heading``, ``behind``: goal
configurations around the robot, :func:`~whole_body_control.sim.scenarios.goal_set`; ``moving``:
lines and circles at seeded speeds, headings and radii, from the start's end-effector pose),
from a scenario's phases, or from a YAML file of goal configurations.  Every goal is run with
every cell of the grid (laws x parameter values) in the compiled closed loop
(:func:`~whole_body_control.sim.batch.simulate`: the same kernels the controller node's step runs,
and the same trajectory as the single-run runner, tick for tick), one run per goal and cell,
each reduced to a summary: nothing of a run's trajectory is kept, so a study's memory does not
grow with its length.  With ``--plant mujoco`` (or a MuJoCo scenario) each run is MuJoCo
physics instead, stepped by the single-run runner (docs/physics.md); a fixed goal the compiled
loop misses while ``plan_replan_time`` is on runs again that way too, since only the stepwise
runner plans again.

A fixed goal counts as reached when ``||vec8(1 - x~)||`` stays below ``--threshold`` (default
1e-3) for 50 ticks within ``--max-time`` (default 60 s); a moving goal when its largest error
from 15 s on is below that threshold.  The study writes ``study.md`` and ``study.csv`` (per
cell: goals reached, median and worst time, median effort, peak command, peak acceleration),
``convergence_map.png`` (each goal's position around the robot, coloured by the time to reach it,
misses marked) and, when the grid crosses ``kv`` and ``kp_bar``, ``gains_heatmap.png`` (goals
reached and median time over the two gains).

Runs go to a local process pool over all cores, or with ``--scheduler tcp://host:port`` to a
Dask cluster; the results are the same either way (each run is deterministic).
"""

from __future__ import annotations

import argparse
import csv
import functools
import itertools
import math
import os
import sys
from collections.abc import Callable, Iterable, Mapping, Sequence
from concurrent.futures import ProcessPoolExecutor
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import numpy as np

from whole_body_control.config import (
    ConfigError,
    ControllerConfig,
    RobotConfig,
    load_controller_config,
    load_robot_config,
    read_yaml,
)
from whole_body_control.control import make_controller
from whole_body_control.control.qp import daqp_c
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.planning import GoalMotion
from whole_body_control.report.analysis import save_figure
from whole_body_control.sim.batch import simulate
from whole_body_control.sim.metrics import metrics
from whole_body_control.sim.mujoco_plant import WHEEL_INTEGRAL
from whole_body_control.sim.plant import KinematicPlant, Plant
from whole_body_control.sim.runner import Phase, StopCriterion, run_closed_loop
from whole_body_control.sim.scenarios import (
    GOAL_SETS,
    goal_set,
    load_scenario,
    rest_configuration,
)
from whole_body_control.tools.children import die_with_parent
from whole_body_control.tools.progress import bar

__all__ = ["GOAL_KINDS", "Case", "Cell", "cases_for", "convergence_map", "gains_heatmap",
           "main", "moving_goals", "run_case", "run_case_stepwise", "run_cases", "summarize",
           "write_tables"]

#: Goal sets by kind: the fixed ones of :data:`~whole_body_control.sim.scenarios.GOAL_SETS` and
#: ``moving``.
GOAL_KINDS = (*GOAL_SETS, "moving")
#: The default start: the shipped scenarios' configuration.
Q_START = (0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3)
#: The figures of a run's summary a study keeps (:data:`~whole_body_control.sim.metrics.SUMMARY`).
FIGURES = ("effort", "peak_command", "peak_wheel_speed", "peak_acceleration", "final_error",
           "max_error_after_15s", "limit_excess", "finite")
#: A moving goal's run (s).
TRACKING_TIME = 30.0


@dataclass(frozen=True)
class Case:
    """One closed-loop run of a study: a goal, a controller, a robot, a start.

    ``goal`` is a fixed goal pose (8,) or None for a moving goal ``motion`` =
    ``(kind, speed, direction, radius)`` from the start's end-effector pose.  ``goal_q``: the
    goal configuration where the goal set has one (for the map).  Everything is plain data, so a
    case travels to another process or machine as it is.
    """

    goal: tuple[float, ...] | None
    controller: ControllerConfig
    robot: RobotConfig
    start: tuple[float, ...] = Q_START
    motion: tuple[str, float, float, float] | None = None
    goal_q: tuple[float, ...] | None = None
    threshold: float = 1e-3
    hold_ticks: int = 50
    max_time: float = 60.0
    #: the set or scenario the goal comes from, and the grid cell (for the tables)
    group: str = ""
    cell: tuple[tuple[str, Any], ...] = ()
    #: ``kinematic`` (the compiled loop) or ``mujoco`` (physics, :func:`run_case_stepwise`),
    #: and the MuJoCo model file (None: the robot's MJCF or URDF, or a DH robot's own URDF)
    plant: str = "kinematic"
    plant_model: str | None = None
    #: 1/s: MuJoCo's wheel servos' integral gain (0: P servos; the scenario's ``plant:``)
    wheel_integral: float = WHEEL_INTEGRAL


@functools.lru_cache(maxsize=8)
def _model(robot: RobotConfig) -> WholeBody:
    return WholeBody(robot)


def run_case(case: Case) -> dict[str, float]:
    """Run ``case`` compiled (:func:`~whole_body_control.sim.batch.simulate`) and reduce it to its
    summary (seconds, rad/s, rad/s^2; NaN where a figure does not apply): ``reached``,
    ``ticks`` and ``time`` to converge, ``effort`` (Table 5.1), ``peak_command`` (max
    ||u_f||), ``peak_wheel_speed``, ``peak_acceleration``, ``final_error``,
    ``max_error_after_15s`` (moving goals), ``limit_excess``, ``finite``.  A case in MuJoCo
    physics runs stepwise (:func:`run_case_stepwise`): the compiled loop has the kinematic
    plant inside; so does a fixed goal the compiled loop misses while ``plan_replan_time``
    is on (the compiled loop cannot plan again), and the QP solve where daqp's C entry does not
    serve (:func:`~whole_body_control.control.qp.daqp_c`)."""
    if case.plant != "kinematic" or (case.controller.solver == "qp" and not daqp_c()):
        return run_case_stepwise(case)
    model = _model(case.robot)
    start = np.array(case.start)
    if case.motion is None:
        assert case.goal is not None
        run = simulate(model, case.controller, start, np.array(case.goal),
                       max_time=case.max_time, stop=StopCriterion(case.threshold,
                                                                  case.hold_ticks))
        if run.converged_tick is None and _replans(case.controller):
            # The compiled loop follows the first plan only; a goal it misses is run again
            # stepwise, where a stalled error plans anew (plan_replan_time), as in the node.
            return run_case_stepwise(case)
    else:
        run = simulate(model, case.controller, start, _motion(model, case).reference,
                       max_time=TRACKING_TIME, stop=None)
    return _summary(case, run.converged_tick, run.summary)


def _replans(config: ControllerConfig) -> bool:
    return config.plan_replan_time > 0.0 and config.reference == "planned"


def run_case_stepwise(case: Case) -> dict[str, float]:
    """:func:`run_case` through the single-run runner
    (:func:`~whole_body_control.sim.runner.run_closed_loop`, the controller's Python step each
    tick, as the node runs it) and :func:`~whole_body_control.sim.metrics.metrics` on its
    trajectory: the same summary, computed independently, and slower.  On the case's plant
    (the kinematic one, or MuJoCo physics)."""
    model = _model(case.robot)
    start = np.array(case.start)
    law = make_controller(model, case.controller)
    if case.plant == "mujoco":
        from whole_body_control.sim.mujoco_plant import MujocoPlant

        plant: Plant = MujocoPlant(model, start, case.plant_model,
                                   wheel_integral=case.wheel_integral)
    else:
        plant = KinematicPlant(model, start)
    if case.motion is None:
        assert case.goal is not None
        stop = StopCriterion(case.threshold, case.hold_ticks)
        traj = run_closed_loop(law, plant, np.array(case.goal), max_time=case.max_time,
                               stop=stop)
    else:
        traj = run_closed_loop(law, plant, [Phase(_motion(model, case).reference, stop=None,
                                                  max_time=TRACKING_TIME)])
    return _summary(case, traj.converged_tick, metrics(traj))


def _motion(model: WholeBody, case: Case) -> GoalMotion:
    assert case.motion is not None
    kind, speed, direction, radius = case.motion
    return GoalMotion(kind, _ahead_of(model, np.array(case.start)), speed, direction, radius)


def _summary(case: Case, converged: float | None, figures: dict[str, float]
             ) -> dict[str, float]:
    """A run's summary: whether it reached the goal, when, and its :data:`FIGURES`."""
    ticks = math.nan
    if case.motion is None:
        reached = converged is not None
        if converged is not None:
            ticks = float(converged)
        time = ticks * case.controller.period
    else:
        reached = bool(figures["max_error_after_15s"] < case.threshold)
        time = math.nan
    return {"reached": float(reached), "ticks": ticks, "time": float(time),
            **{k: float(figures[k]) for k in FIGURES}}


def _ahead_of(model: WholeBody, start: np.ndarray) -> np.ndarray:
    """The start's end-effector pose carried 0.3 m ahead: where a moving goal sets off."""
    ahead = dq.dual_quaternion_from_translation_rotation(np.array([0.3, 0.0, 0.0]),
                                                         np.array([1.0, 0.0, 0.0, 0.0]))
    return dq.mult(ahead, model.fkm(start))


def moving_goals(count: int, seed: int) -> list[tuple[str, float, float, float]]:
    """``count`` seeded moving goals ``(kind, speed m/s, direction rad, radius m)``: lines and
    circles (either turn) at 0.03-0.15 m/s, radii 0.5-1.5 m, in any direction."""
    rng = np.random.default_rng(seed)
    out = []
    for _ in range(count):
        kind = "line" if rng.uniform() < 0.5 else "circle"
        speed = float(rng.uniform(0.03, 0.15))
        direction = float(rng.uniform(-math.pi, math.pi))
        radius = float(rng.uniform(0.5, 1.5) * rng.choice([-1.0, 1.0]))
        out.append((kind, speed, direction, radius))
    return out


# ---------------------------------------------------------------------------------- the cases
@dataclass(frozen=True)
class Cell:
    """One cell of a study's grid: its name, and the controller settings it changes."""

    settings: tuple[tuple[str, Any], ...]

    @property
    def name(self) -> str:
        """``law=linear kv=2`` (``default`` for no change)."""
        return " ".join(f"{k}={_fmt(v)}" for k, v in self.settings) or "default"


def _fmt(v: Any) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def grid_cells(laws: Sequence[str], grid: Mapping[str, Sequence[Any]]) -> list[Cell]:
    """Every combination of ``laws`` and the grid's values, laws first."""
    axes: list[list[tuple[str, Any]]] = []
    if laws:
        axes.append([("law", law) for law in laws])
    for name, values in grid.items():
        axes.append([(name, v) for v in values])
    return [Cell(tuple(combo)) for combo in itertools.product(*axes)] if axes else [Cell(())]


def cases_for(goals: Iterable[tuple[str, dict[str, Any]]], cells: Sequence[Cell],
              base: ControllerConfig, robot: RobotConfig, **options: Any) -> list[Case]:
    """Each goal (``(group, {goal | motion, goal_q})``) crossed with each cell; ``options``
    (threshold, max_time, start ...) apply to every case.  ConfigError names a bad setting."""
    configs = {cell: base.replace(**dict(cell.settings)) for cell in cells}
    return [Case(controller=configs[cell], robot=robot, group=group, cell=cell.settings,
                 **goal, **options)
            for group, goal in goals for cell in cells]


def fixed_goal_sets(kinds: Sequence[str], count: int, seed: int, robot: RobotConfig,
                    start: Sequence[float] = Q_START) -> list[tuple[str, dict[str, Any]]]:
    """The seeded goals of each kind (``moving`` included), as :func:`cases_for` takes them."""
    model = WholeBody(robot)
    out: list[tuple[str, dict[str, Any]]] = []
    for i, kind in enumerate(kinds):
        if kind == "moving":
            out += [(kind, {"goal": None, "motion": m}) for m in moving_goals(count, seed + i)]
            continue
        for q in goal_set(model, np.array(start), kind, count, seed=seed + i):
            out.append((kind, {"goal": tuple(model.fkm(q).tolist()),
                               "goal_q": tuple(q.tolist())}))
    return out


def goals_from_file(path: Path, robot: RobotConfig) -> list[tuple[str, dict[str, Any]]]:
    """Goal configurations from a YAML file: ``goals: [[x, y, phi, theta_1..n], ...]``."""
    tree = read_yaml(path, "goals file")
    model = WholeBody(robot)
    rows = tree.get("goals") if isinstance(tree, dict) else None
    if not isinstance(rows, list) or not rows:
        raise ConfigError(f"{path}: expected 'goals:' with a list of configurations "
                          f"[x, y, phi, theta_1..{model.n_arm}]")
    out = []
    for i, row in enumerate(rows):
        try:
            q = model.check_q(row)
        except (TypeError, ValueError) as exc:
            raise ConfigError(f"{path}: goals[{i}]: {exc}") from None
        out.append((path.stem, {"goal": tuple(model.fkm(q).tolist()),
                                "goal_q": tuple(q.tolist())}))
    return out


# ---------------------------------------------------------------------------------- running
def run_cases(cases: Sequence[Case], *, scheduler: str | None = None,
              workers: int | None = None, progress: Callable[[int], None] | None = None
              ) -> list[dict[str, float]]:
    """The summaries of ``cases``, in order: on a local process pool of ``workers`` (default
    all cores), or on the Dask cluster at ``scheduler`` (``tcp://host:port``).  ``progress`` is
    called with the number of runs done so far."""
    if scheduler:
        return _run_on_dask(cases, scheduler, progress)
    workers = workers or os.cpu_count() or 1
    if workers == 1:
        out = []
        for case in cases:
            out.append(run_case(case))
            if progress:
                progress(len(out))
        return out
    chunk = max(1, min(16, len(cases) // (4 * workers)))
    # The workers stop with the study, even when it is killed (a run can take a minute).
    with ProcessPoolExecutor(workers, initializer=die_with_parent,
                             initargs=(os.getpid(),)) as pool:
        out = []
        for summary in pool.map(run_case, cases, chunksize=chunk):
            out.append(summary)
            if progress:
                progress(len(out))
    return out


def _run_on_dask(cases: Sequence[Case], address: str,
                 progress: Callable[[int], None] | None) -> list[dict[str, float]]:
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise ConfigError("--scheduler needs dask's distributed (pip install distributed)"
                          ) from None
    try:
        client = Client(address, timeout="10s")
    except (OSError, TimeoutError) as exc:
        raise ConfigError(f"cannot reach the Dask scheduler at {address}: {exc}") from None
    try:
        futures = client.map(run_case, list(cases), pure=False)
        index = {f.key: i for i, f in enumerate(futures)}
        out: list[dict[str, float] | None] = [None] * len(futures)
        for done, future in enumerate(as_completed(futures), 1):
            out[index[future.key]] = future.result()
            if progress:
                progress(done)
        return [r for r in out if r is not None]
    finally:
        client.close()


# ---------------------------------------------------------------------------------- results
#: The table's columns: key, heading.
COLUMNS = (("cell", "cell"), ("goals", "goals"), ("reached", "reached"),
           ("median_time", "median time [s]"), ("worst_time", "worst time [s]"),
           ("median_effort", "median effort"), ("peak_command", "peak ‖u_f‖ [rad/s]"),
           ("peak_acceleration", "peak acceleration [rad/s²]"))


def summarize(cases: Sequence[Case], results: Sequence[Mapping[str, float]]
              ) -> list[dict[str, Any]]:
    """One row per (group, cell): goals, the fraction reached, median and worst time to converge
    over the goals reached (worst is inf when one was missed), median effort, and the largest
    command and acceleration of any run.  Peak acceleration is NaN for cells without an
    acceleration limit (``limit_acceleration: false``): the first command's jump from rest is
    then not a property worth a column."""
    groups: dict[tuple[str, tuple[tuple[str, Any], ...]], list[int]] = {}
    for i, case in enumerate(cases):
        groups.setdefault((case.group, case.cell), []).append(i)
    rows = []
    for (group, cell), idx in groups.items():
        rs = [results[i] for i in idx]
        reached = [r for r in rs if r["reached"]]
        times = [r["time"] for r in reached if math.isfinite(r["time"])]
        limited = cases[idx[0]].controller.limit_acceleration
        rows.append({
            "group": group, "cell": Cell(cell).name, "settings": dict(cell),
            "goals": len(rs), "reached": len(reached) / len(rs),
            "median_time": float(np.median(times)) if times else math.nan,
            "worst_time": (max(times) if len(reached) == len(rs) else math.inf)
            if times else math.nan,
            "median_effort": float(np.median([r["effort"] for r in rs])),
            "peak_command": max(r["peak_command"] for r in rs),
            "peak_acceleration": max(r["peak_acceleration"] for r in rs) if limited
            else math.nan,
        })
    return rows


def _cell_text(key: str, v: Any) -> str:
    if key == "reached":
        return f"{100 * v:.0f} %"
    if isinstance(v, float):
        return "—" if math.isnan(v) else "missed one" if math.isinf(v) else f"{v:.3g}"
    return str(v)


def write_tables(rows: Sequence[Mapping[str, Any]], out: Path, title: str) -> list[Path]:
    """``study.md`` (one table per goal group) and ``study.csv`` in ``out``."""
    out.mkdir(parents=True, exist_ok=True)
    lines = [f"# {title}", ""]
    for group in dict.fromkeys(r["group"] for r in rows):
        lines += [f"## {group}", "", "| " + " | ".join(h for _, h in COLUMNS) + " |",
                  "|" + "---|" * len(COLUMNS)]
        for r in rows:
            if r["group"] == group:
                lines.append("| " + " | ".join(_cell_text(k, r[k]) for k, _ in COLUMNS) + " |")
        lines.append("")
    md = out / "study.md"
    md.write_text("\n".join(lines))
    path = out / "study.csv"
    with path.open("w", newline="") as f:
        writer = csv.writer(f)
        keys = ["group", *(k for k, _ in COLUMNS)]
        writer.writerow(keys)
        for r in rows:
            writer.writerow([r[k] for k in keys])
    return [md, path]


def convergence_map(cases: Sequence[Case], results: Sequence[Mapping[str, float]],
                    path: Path, title: str) -> Path | None:
    """Each fixed goal's base position around the robot (the goal configuration's, else the
    goal pose's), coloured by the time to reach it; misses as red crosses.  One panel per cell;
    None when the study has no fixed goal."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    cells = list(dict.fromkeys(c.cell for c in cases if c.motion is None))
    if not cells:
        return None
    times = [r["time"] for c, r in zip(cases, results, strict=True)
             if c.motion is None and r["reached"]]
    vmax = max(times) if times else 1.0
    cols = min(3, len(cells))
    rows = math.ceil(len(cells) / cols)
    fig, axes = plt.subplots(rows, cols, figsize=(4.6 * cols + 1.0, 4.2 * rows), squeeze=False,
                             layout="constrained")
    scatter = None
    for ax, cell in zip(axes.flat, cells, strict=False):
        xy_hit: list[np.ndarray] = []
        xy_miss: list[np.ndarray] = []
        t_hit: list[float] = []
        for c, r in zip(cases, results, strict=True):
            if c.cell != cell or c.motion is not None:
                continue
            assert c.goal is not None
            xy = np.array(c.goal_q[:2]) if c.goal_q is not None else \
                dq.translation(np.array(c.goal))[:2]
            (xy_hit if r["reached"] else xy_miss).append(xy)
            if r["reached"]:
                t_hit.append(r["time"])
        if xy_hit:
            h = np.array(xy_hit)
            scatter = ax.scatter(h[:, 0], h[:, 1], c=t_hit, cmap="viridis", vmin=0.0,
                                 vmax=vmax, s=22)
        if xy_miss:
            m = np.array(xy_miss)
            ax.scatter(m[:, 0], m[:, 1], marker="x", color="red", s=30, label="missed")
            ax.legend(fontsize=8, loc="upper right")
        start = cases[0].start
        ax.plot([start[0]], [start[1]], marker=(3, 0, math.degrees(start[2]) - 90), ms=14,
                color="k")
        ax.set_title(Cell(cell).name, fontsize=9)
        ax.set_aspect("equal")
        ax.set_xlabel("x [m]")
        ax.set_ylabel("y [m]")
        ax.grid(alpha=0.3)
    for ax in list(axes.flat)[len(cells):]:
        ax.set_visible(False)
    if scatter is not None:
        fig.colorbar(scatter, ax=axes, shrink=0.8, label="time to converge [s]")
    return save_figure(fig, path, title, dpi=110)


def gains_heatmap(rows: Sequence[Mapping[str, Any]], path: Path, title: str) -> Path | None:
    """Goals reached and median time over ``kv`` x ``kp_bar``, one pair of panels per law (and
    goal group); None when the grid does not cross the two gains."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    keyed = [r for r in rows if "kv" in r["settings"] and "kp_bar" in r["settings"]]
    if not keyed:
        return None
    panels = list(dict.fromkeys((r["group"], r["settings"].get("law", "")) for r in keyed))
    fig, axes = plt.subplots(len(panels), 2, figsize=(10, 4 * len(panels)), squeeze=False)
    for (group, law), pair in zip(panels, axes, strict=True):
        sel = [r for r in keyed if r["group"] == group and r["settings"].get("law", "") == law]
        kvs = sorted({r["settings"]["kv"] for r in sel})
        kps = sorted({r["settings"]["kp_bar"] for r in sel})
        grids = {k: np.full((len(kvs), len(kps)), np.nan) for k in ("reached", "median_time")}
        for r in sel:
            i, j = kvs.index(r["settings"]["kv"]), kps.index(r["settings"]["kp_bar"])
            for k, g in grids.items():
                g[i, j] = r[k]
        for ax, (key, label, cmap) in zip(pair, (("reached", "goals reached", "RdYlGn"),
                                                 ("median_time", "median time [s]",
                                                  "viridis_r")), strict=True):
            g = grids[key]
            im = ax.imshow(g, origin="lower", cmap=cmap, aspect="auto",
                           vmin=0.0 if key == "reached" else None,
                           vmax=1.0 if key == "reached" else None)
            for (i, j), v in np.ndenumerate(g):
                if math.isfinite(v):
                    ax.text(j, i, f"{100 * v:.0f}%" if key == "reached" else f"{v:.2g}",
                            ha="center", va="center", fontsize=8)
            ax.set_xticks(range(len(kps)), [f"{v:g}" for v in kps])
            ax.set_yticks(range(len(kvs)), [f"{v:g}" for v in kvs])
            ax.set_xlabel("k̄p")
            ax.set_ylabel("kv")
            ax.set_title(f"{group}{', ' + law if law else ''}: {label}", fontsize=9)
            fig.colorbar(im, ax=ax)
    return save_figure(fig, path, title, dpi=110)


# ---------------------------------------------------------------------------------- CLI
def _grid(entries: Sequence[str], base: ControllerConfig) -> dict[str, list[Any]]:
    """``kv=1,2,4`` entries as ``{name: [values]}``, typed like ``base``'s fields."""
    out: dict[str, list[Any]] = {}
    for entry in entries:
        name, sep, values = entry.partition("=")
        if not sep or not values or not hasattr(base, name):
            raise ConfigError(f"--grid/--set {entry!r}: expected NAME=V1,V2,... with NAME a "
                              f"controller parameter (kv, kp_bar, linear_gain, ...)")
        current = getattr(base, name)
        parsed: list[Any] = []
        for text in values.split(","):
            try:
                parsed.append(_parse_value(text.strip(), current))
            except ValueError:
                raise ConfigError(f"--grid/--set {name}: {text!r} is not a "
                                  f"{type(current).__name__}") from None
        out[name] = parsed
    return out


def _parse_value(text: str, like: Any) -> Any:
    if isinstance(like, bool):
        if text.lower() not in ("true", "false"):
            raise ValueError(text)
        return text.lower() == "true"
    if isinstance(like, float):
        return float(text)
    if isinstance(like, int):
        return int(text)
    return text


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="study", description=__doc__.split("\n\n")[2],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=(
            "Exit codes: 0 done, 2 bad input.\n\nexamples:\n"
            "  study --goals ahead any-heading behind --count 200 --law nonlinear linear\n"
            "  study --goals any-heading --count 50 --grid kv=1,2,4 kp_bar=1,4,16\n"
            "  study --scenario thesis_comparison.yaml --law nonlinear linear\n"
            "  study --goals ahead --count 1000 --scheduler tcp://10.0.0.5:8786"))
    source = parser.add_mutually_exclusive_group()
    source.add_argument("--goals", nargs="+", choices=GOAL_KINDS, metavar="KIND",
                        help=f"seeded goal sets: {', '.join(GOAL_KINDS)} (default: "
                             f"ahead any-heading behind)")
    source.add_argument("--scenario", help="the goals, start, robot and controller settings "
                        "of a scenario (its fixed goals)")
    source.add_argument("--goals-file", help="YAML file with 'goals:' a list of goal "
                        "configurations [x, y, phi, theta_1..n]")
    parser.add_argument("--count", type=int, default=50, help="goals per set (default 50)")
    parser.add_argument("--seed", type=int, default=2026, help="seed of the first set")
    parser.add_argument("--law", nargs="+", choices=("nonlinear", "linear"), default=[],
                        help="laws to cross with the grid (default: the configuration's)")
    parser.add_argument("--grid", nargs="+", default=[], metavar="NAME=V1,V2",
                        help="controller parameters to cross, e.g. kv=1,2,4 kp_bar=1,4,16")
    parser.add_argument("--set", nargs="+", default=[], metavar="NAME=V",
                        help="controller parameters for every run, e.g. reference=direct")
    parser.add_argument("--controller", help="controller.yaml-style file to start from")
    parser.add_argument("--robot", help="robot file (default: config/robot.yaml; e.g. "
                        "config/robots/tiago_like.yaml); the start is the base at the origin "
                        "and the arm mid-range, unless the robot is the default one")
    parser.add_argument("--plant", choices=("kinematic", "mujoco"),
                        help="kinematic (default: the compiled loop) or mujoco (MuJoCo physics "
                             "of the robot's MJCF or URDF; each run stepwise, slower; "
                             "docs/physics.md)")
    parser.add_argument("--threshold", type=float,
                        help="||vec8(1 - x~)|| that counts as reached, held 50 ticks (default "
                             "1e-3; with --scenario its first goal's criterion)")
    parser.add_argument("--max-time", type=float, default=60.0,
                        help="seconds a fixed goal may take (default 60)")
    parser.add_argument("--output", default="out/study", help="folder for the tables and "
                        "pictures (default out/study)")
    parser.add_argument("--scheduler", help="Dask scheduler address (tcp://host:port); "
                        "default: a local process pool")
    parser.add_argument("--workers", type=int, help="local processes (default: all cores)")
    return parser


def build_cases(args: argparse.Namespace) -> tuple[list[Case], str]:
    """The cases an argument list asks for, and the study's title."""
    if args.count < 1:
        raise ConfigError(f"--count must be >= 1, got {args.count}")
    if (args.threshold is not None and not args.threshold > 0) or not args.max_time > 0:
        raise ConfigError("--threshold and --max-time must be > 0")
    options: dict[str, Any] = {"threshold": args.threshold or 1e-3, "max_time": args.max_time}
    if args.scenario:
        scenario = load_scenario(args.scenario)
        if args.plant is not None and args.plant != scenario.plant["type"]:
            raise ConfigError(f"--plant {args.plant}: {scenario.name}'s plant is "
                              f"{scenario.plant['type']} (a scenario brings its plant)")
        options["plant"] = scenario.plant["type"]
        options["plant_model"] = scenario.plant.get("model")
        options["wheel_integral"] = scenario.plant.get("wheel_integral", WHEEL_INTEGRAL)
        robot, base = scenario.robot, scenario.runs[0].controller
        options["start"] = tuple(float(v) for v in scenario.start)
        stop = scenario.phases[0].stop
        if args.threshold is None and stop is not None and stop.measure == "error":
            # The scenario's own criterion (thesis_comparison: 1e-4 for 50 ticks).
            options.update(threshold=stop.threshold, hold_ticks=stop.hold_ticks)
        goals = [(scenario.name, {"goal": tuple(float(v) for v in p.goal)})
                 for p in scenario.phases if p.motion is None]
        title = f"study of {scenario.name}"
    else:
        robot = load_robot_config(args.robot)
        base = load_controller_config(args.controller)
        options["plant"] = args.plant or "kinematic"
        if options["plant"] == "mujoco":
            _check_mujoco(robot)
        start: tuple[float, ...] = Q_START
        if args.robot is not None:
            start = tuple(rest_configuration(WholeBody(robot)).tolist())
            options["start"] = start
        if args.goals_file:
            goals = goals_from_file(Path(args.goals_file), robot)
            title = f"study of {args.goals_file}"
        else:
            kinds = args.goals or [k for k in GOAL_KINDS if k != "moving"]
            goals = fixed_goal_sets(kinds, args.count, args.seed, robot, start)
            title = f"study: {args.count} goals per set, seed {args.seed}"
    fixed = _grid(args.set, base)
    base = base.replace(**{k: v[-1] for k, v in fixed.items()})
    grid = _grid(args.grid, base)
    for note in law_notes(args.law or [base.law], [*grid, *fixed]):
        print(f"study: {note}", file=sys.stderr)
    cells = grid_cells(args.law, grid)
    return cases_for(goals, cells, base, robot, **options), title


def _check_mujoco(robot: RobotConfig) -> None:
    """Refuse, before any run, a robot the MuJoCo plant cannot build."""
    from whole_body_control.sim.mujoco_plant import MujocoPlant

    model = WholeBody(robot)
    MujocoPlant(model, rest_configuration(model), settle=0.0)


def law_notes(laws: Sequence[str], names: Sequence[str]) -> list[str]:
    """Which of the parameters ``names`` do not apply to which of ``laws`` (the schema's
    ``law:``): their cells repeat the same runs for that law."""
    from whole_body_control.config import SCHEMA

    out = []
    for law in laws:
        idle = [n for n in names if SCHEMA[f"controller.{n}"].law not in ("", law)]
        if idle:
            out.append(f"{', '.join(idle)} {'does' if len(idle) == 1 else 'do'} not apply to "
                       f"the {law} law: its cells differ only in the other parameters")
    return out


def main(argv: Sequence[str] | None = None) -> int:
    """The ``study`` executable; returns its exit code."""
    args = _parser().parse_args(argv)
    try:
        cases, title = build_cases(args)
    except ConfigError as exc:
        print(f"study: {exc}", file=sys.stderr)
        return 2
    progress = bar(total=len(cases), what="study", unit="run")

    def advance(done: int) -> None:
        progress.update(done - progress.n)

    try:
        results = run_cases(cases, scheduler=args.scheduler, workers=args.workers,
                            progress=advance)
    except ConfigError as exc:
        print(f"study: {exc}", file=sys.stderr)
        return 2
    finally:
        progress.close()
    out = Path(args.output)
    rows = summarize(cases, results)
    files = write_tables(rows, out, title)
    for extra in (convergence_map(cases, results, out / "convergence_map.png", title),
                  gains_heatmap(rows, out / "gains_heatmap.png", title)):
        if extra is not None:
            files.append(extra)
    print(files[0].read_text())
    for f in files:
        print(f)
    return 0


def replace_cell(case: Case, **settings: Any) -> Case:
    """``case`` with controller settings changed (what ``tune`` varies)."""
    return replace(case, controller=case.controller.replace(**settings),
                   cell=tuple(sorted({**dict(case.cell), **settings}.items())))


if __name__ == "__main__":
    sys.exit(main())
