"""Experiment scenarios (``config/scenarios/*.yaml``) and their pure-simulation runner.

A scenario names a robot (with optional overrides), a start configuration, a list of goal phases
(each with its stop criterion and time limit) and a list of runs, each a set of controller
parameters on top of ``config/controller.yaml``.  The pure runner here and the multi-process
``experiment`` command run the same scenario files; the thesis's figures, where a scenario has
them, are printed beside the measured ones.
"""

from __future__ import annotations

import dataclasses
import difflib
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from whole_body_control.config import (
    ConfigError,
    ControllerConfig,
    RobotConfig,
    controller_config_from_flat,
    default_config_dir,
    flatten,
    load_controller_config,
    load_yaml,
    read_yaml,
    robot_config_from_flat,
)
from whole_body_control.control import make_controller
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.base import wrap_angle
from whole_body_control.model.collision import ROW, ObstacleError, obstacle_rows
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.planning import MOTIONS, GoalMotion
from whole_body_control.sim.metrics import REAL_ROBOT_CRITERION, metrics
from whole_body_control.sim.mujoco_plant import WHEEL_INTEGRAL
from whole_body_control.sim.plant import KinematicPlant
from whole_body_control.sim.runner import (
    DEFAULT_STOP,
    STUCK_TIME,
    Phase,
    StopCriterion,
    Trajectory,
    run_closed_loop,
)
from whole_body_control.sim.sensing import BasePosePredictor, TrackerModel

__all__ = [
    "GOAL_SETS",
    "RunResult",
    "RunSpec",
    "Scenario",
    "format_table",
    "goal_set",
    "load_scenario",
    "rest_configuration",
    "run_notes",
    "run_scenario",
]


@dataclass(frozen=True)
class RunSpec:
    """One run of a scenario: a name, the controller it uses and, optionally, how the last
    phase's goal moves in this run (overriding the phase's own ``motion``)."""

    name: str
    controller: ControllerConfig
    motion: Mapping[str, Any] | None = None
    #: The robot as this run's controller models it, when it differs from the scenario's (the
    #: robot as built): tighter joint limits than the hardware's, as in thesis 5.2.3.2.
    robot: RobotConfig | None = None

    def controller_robot(self, scenario: Scenario) -> RobotConfig:
        """The robot the controller of this run is configured with."""
        return self.robot if self.robot is not None else scenario.robot

    def phases(self, scenario: Scenario) -> tuple[PhaseSpec, ...]:
        """The scenario's phases as this run has them (its motion on the last one)."""
        if self.motion is None:
            return scenario.phases
        last = dataclasses.replace(scenario.phases[-1], motion=dict(self.motion))
        return (*scenario.phases[:-1], last)


@dataclass(frozen=True)
class PhaseSpec:
    """A goal phase as written in the scenario: the goal pose and when the phase ends."""

    goal: np.ndarray
    stop: StopCriterion | None
    max_time: float
    label: str = ""
    #: ``{kind, speed, direction, radius}`` of a goal that moves from ``goal`` (the last phase
    #: only: :class:`~whole_body_control.planning.GoalMotion`), or None.
    motion: Mapping[str, Any] | None = None

    def moving_goal(self) -> GoalMotion | None:
        """The goal's motion, or None for a fixed goal."""
        if self.motion is None:
            return None
        m = self.motion
        return GoalMotion(str(m["kind"]), self.goal, float(m.get("speed", 0.1)),
                          float(m.get("direction", 0.0)), float(m.get("radius", 0.5)))


@dataclass(frozen=True)
class Scenario:
    """A loaded scenario; see ``config/scenarios/README.md`` for the file format."""

    name: str
    description: str
    robot: RobotConfig
    start: np.ndarray
    phases: tuple[PhaseSpec, ...]
    runs: tuple[RunSpec, ...]
    thesis: Mapping[str, Any] = field(default_factory=dict)
    path: Path | None = None
    #: ``sensing:`` of the file: the base pose as a ceiling tracker delivers it (``rate`` Hz,
    #: ``latency`` s, ``position_std`` m, ``heading_std`` rad, ``seed``), and whether the
    #: controller compensates the latency (``compensation``); None: exact sensing.
    sensing: Mapping[str, Any] | None = None
    #: ``plant:`` of the file: ``{"type": "kinematic"}`` (the default) or ``{"type": "mujoco",
    #: "model": FILE, "wheel_integral": K}`` (MuJoCo physics; ``model`` absolute, None: the
    #: robot's MJCF description; ``wheel_integral`` 1/s, the PI wheel servos' integral gain,
    #: default :data:`~whole_body_control.sim.mujoco_plant.WHEEL_INTEGRAL`, 0: P servos)
    plant: Mapping[str, Any] = field(default_factory=lambda: {"type": "kinematic"})
    #: ``obstacles:`` of the file, as :func:`~whole_body_control.model.collision.obstacle_rows`
    #: gives them (k, 8): what the QP solve keeps clear of (docs/constraints.md)
    obstacles: np.ndarray = field(default_factory=lambda: np.zeros((0, ROW)))

    def make_plant(self) -> Any:
        """A fresh plant of this scenario's kind at its start."""
        if self.plant["type"] == "mujoco":
            from whole_body_control.sim.mujoco_plant import MujocoPlant

            return MujocoPlant(self.model(), self.start, self.plant.get("model"),
                               wheel_integral=self.plant.get("wheel_integral", WHEEL_INTEGRAL))
        return KinematicPlant(self.model(), self.start)

    def model(self) -> WholeBody:
        """The scenario's robot model."""
        return WholeBody(self.robot)

    def select(self, names: Sequence[str] | None) -> tuple[RunSpec, ...]:
        """The runs named in ``names`` (all for None or empty), in the scenario's order;
        ConfigError listing the scenario's runs if a name is not one of them."""
        if not names:
            return self.runs
        known = [r.name for r in self.runs]
        unknown = [n for n in names if n not in known]
        if unknown:
            raise ConfigError(f"{self.name}: no run named {', '.join(unknown)}; its runs are "
                              f"{', '.join(known)}")
        return tuple(r for r in self.runs if r.name in names)

    @property
    def odometry(self) -> bool:
        """Whether the controller sees the base through wheel odometry (``sensing: {source:
        odom}``, the node's ``base_pose_source: odom``)."""
        return (self.sensing or {}).get("source") == "odom"

    @property
    def base_pose_source(self) -> str:
        """The controller's ``base_pose_source`` for this scenario: ``odom`` or ``base_pose``."""
        return "odom" if self.odometry else "base_pose"

    def tracker(self) -> tuple[TrackerModel | None, BasePosePredictor | None]:
        """A fresh tracker model and predictor for one run (None, None: exact sensing, or the
        base pose from odometry)."""
        if not self.sensing or self.odometry:
            return None, None
        s = self.sensing
        tracker = TrackerModel(float(s.get("rate", 30.0)), float(s.get("latency", 0.05)),
                               float(s.get("position_std", 0.0)),
                               float(s.get("heading_std", 0.0)), int(s.get("seed", 0)))
        return tracker, BasePosePredictor() if s.get("compensation", True) else None


@dataclass
class RunResult:
    """What one run of a scenario produced."""

    name: str
    controller: ControllerConfig
    trajectory: Trajectory
    metrics: dict[str, float]


def _goal(spec: Any, model: WholeBody, where: str) -> np.ndarray:
    if not isinstance(spec, Mapping):
        raise ConfigError(f"{where} must be a mapping with configuration, or position and "
                          f"orientation; got {spec!r}")
    if "configuration" in spec:
        return model.fkm(_configuration(spec["configuration"], model, f"{where}.configuration"))
    if "position" in spec and "orientation" in spec:
        try:
            return dq.dual_quaternion_from_pose(np.asarray(spec["position"], dtype=float),
                                                np.asarray(spec["orientation"], dtype=float),
                                                tol=1e-3)
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"{where}: {exc}") from exc
    if "translation" in spec and "rotation_axis" in spec:
        # The thesis prints poses as r = cos(a) + n sin(a), x = r + eps 1/2 p r (5.2.3.1).
        try:
            r = dq.rotation_quaternion(2.0 * float(spec["rotation_half_angle"]),
                                       np.asarray(spec["rotation_axis"], dtype=float))
            return dq.dual_quaternion_from_translation_rotation(
                np.asarray(spec["translation"], dtype=float), r)
        except KeyError as exc:
            raise ConfigError(f"{where}: {exc.args[0]} is missing (translation, rotation_axis "
                              "and rotation_half_angle go together)") from None
        except (ValueError, TypeError) as exc:
            raise ConfigError(f"{where}: {exc}") from exc
    raise ConfigError(f"{where}: give configuration, or position and orientation")


def _configuration(value: Any, model: WholeBody, where: str) -> np.ndarray:
    try:
        return model.check_q(value)
    except (ValueError, TypeError):
        raise ConfigError(f"{where}: {value!r} is not allowed: needs {model.dof} numbers "
                          f"[x, y, phi, theta_1..theta_{model.n_arm}] (m, rad)") from None


_STOP_KEYS = {"threshold": float, "hold_ticks": int, "measure": str}
#: The keys a scenario file, a phase and a run may have (scenarios/README.md).
_SCENARIO_KEYS = ("name", "description", "robot", "start", "phases", "runs", "controller",
                  "sensing", "plant", "thesis", "obstacles")
_PHASE_KEYS = ("label", "goal", "stop", "max_time", "motion")
_RUN_KEYS = ("name", "controller", "motion", "robot")


def _check_keys(spec: Mapping[str, Any], allowed: Iterable[str], where: str) -> None:
    """ConfigError naming a key of ``spec`` not in ``allowed`` (and the likely one meant)."""
    allowed = list(allowed)
    for key in spec:
        if key not in allowed:
            close = difflib.get_close_matches(str(key), allowed, n=1)
            raise ConfigError(f"{where}: unknown key {key!r}"
                              + (f" (did you mean {close[0]!r}?)" if close else "")
                              + f"; allowed: {', '.join(allowed)}")


def _stop_criterion(spec: Any, where: str) -> StopCriterion | None:
    """A phase's ``stop:`` mapping (None: no criterion, the phase runs its max_time)."""
    if spec is None:
        return None
    if not isinstance(spec, Mapping):
        raise ConfigError(f"{where} must be a mapping of {', '.join(_STOP_KEYS)}; got {spec!r}")
    _check_keys(spec, _STOP_KEYS, where)
    try:
        threshold = float(spec.get("threshold", DEFAULT_STOP.threshold))
        hold = spec.get("hold_ticks", DEFAULT_STOP.hold_ticks)
        if isinstance(hold, bool) or not float(hold).is_integer() or hold < 1:
            raise ValueError(f"hold_ticks must be a whole number >= 1, got {hold!r}")
    except (TypeError, ValueError) as exc:
        raise ConfigError(f"{where}: {exc}") from None
    measure = str(spec.get("measure", "error"))
    if measure not in ("error", "command"):
        raise ConfigError(f"{where}.measure must be error or command; got {measure!r}")
    if not threshold > 0:
        raise ConfigError(f"{where}.threshold must be > 0; got {threshold}")
    return StopCriterion(threshold, int(hold), measure)


def _robot_path(robot_file: Any, scenario: Path) -> Path:
    """A scenario's ``robot:`` file: absolute, else next to the scenario, else in ``config/``."""
    robot_path = Path(str(robot_file))
    if robot_path.is_absolute():
        return robot_path
    for folder in (scenario.resolve().parent, default_config_dir()):
        if (folder / robot_path).is_file():
            return folder / robot_path
    raise ConfigError(f"{scenario.name}: robot: {robot_file} is neither next to the scenario "
                      f"({scenario.resolve().parent}) nor in the package's config/")


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file (ConfigError naming the key and what is allowed).

    A relative ``robot:`` path is looked up next to the scenario first, then in ``config/``.
    """
    path = _scenario_path(Path(path))
    tree = _read_tree(path)
    # Dotted robot.* and controller.* keys override the robot file and the controller.
    _check_keys({k: v for k, v in tree.items()
                 if not str(k).startswith(("robot.", "controller."))}, _SCENARIO_KEYS, path.name)
    raw = flatten(tree)
    robot_file = _robot_path(raw.get("robot", "robot.yaml"), path)
    robot_flat = load_yaml(robot_file)
    robot_flat.update({k: v for k, v in raw.items() if k.startswith("robot.")})
    robot = robot_config_from_flat(robot_flat, robot_file.resolve().parent)
    model = WholeBody(robot)
    start = _configuration(raw.get("start", [0.0] * model.dof), model, f"{path.name}: start")
    # A top-level ``controller:`` mapping applies to every run (each run's own keys win).
    try:
        base_ctrl = controller_config_from_flat(
            {k: v for k, v in raw.items() if k.startswith("controller.")},
            load_controller_config())
    except ConfigError as exc:
        raise ConfigError(f"{path.name}: controller: {exc}") from exc
    phases = _phases(_list(tree, path, "phases"), model, path)
    runs = [_run(i, run, base_ctrl, path) for i, run in enumerate(_list(tree, path, "runs"))]
    if not phases or not runs:
        raise ConfigError(f"{path}: a scenario needs at least one phase and one run")
    thesis_raw = tree.get("thesis")
    thesis: dict[str, Any] = dict(thesis_raw) if isinstance(thesis_raw, dict) else {}
    return Scenario(str(raw.get("name", path.stem)), str(raw.get("description", "")), robot,
                    start, tuple(phases), tuple(runs), thesis, path,
                    _sensing(tree.get("sensing"), path), _plant(tree.get("plant"), path),
                    _obstacles(tree.get("obstacles", []), runs, path))


def _obstacles(spec: Any, runs: Sequence[RunSpec], path: Path) -> np.ndarray:
    """A scenario's ``obstacles:`` checked; every run must solve with the QP, the only solve
    that knows obstacles (ConfigError naming the first run that does not)."""
    if not isinstance(spec, list):
        raise ConfigError(f"{path.name}: obstacles must be a list, got {spec!r}")
    try:
        rows = obstacle_rows(spec, f"{path.name}: obstacles")
    except ObstacleError as exc:
        raise ConfigError(str(exc)) from exc
    for run in runs:
        if len(rows) and run.controller.solver != "qp":
            raise ConfigError(f"{path.name}: run {run.name}: obstacles need controller.solver: "
                              f"qp (the pseudoinverse does not know them), got "
                              f"{run.controller.solver!r}")
    return rows


PLANTS = ("kinematic", "mujoco")


def _plant(spec: Any, path: Path) -> dict[str, Any]:
    """A scenario's ``plant:`` checked: its type, and for MuJoCo an optional model file
    (relative to the scenario)."""
    if spec is None:
        return {"type": "kinematic"}
    where = f"{path.name}: plant"
    if not isinstance(spec, Mapping) or spec.get("type") not in PLANTS:
        raise ConfigError(f"{where} must be a mapping with type one of {', '.join(PLANTS)}; "
                          f"got {spec!r}")
    unknown = sorted(set(spec) - {"type", "model", "wheel_integral"})
    if unknown:
        raise ConfigError(f"{where}: unknown key {unknown[0]!r}; allowed: type, model, "
                          "wheel_integral")
    out: dict[str, Any] = {"type": spec["type"]}
    if spec.get("model") is not None:
        if spec["type"] != "mujoco":
            raise ConfigError(f"{where}.model: only a mujoco plant takes a model file")
        model = Path(str(spec["model"]))
        out["model"] = str(model if model.is_absolute() else path.resolve().parent / model)
    if "wheel_integral" in spec:
        value = spec["wheel_integral"]
        if spec["type"] != "mujoco":
            raise ConfigError(f"{where}.wheel_integral: only a mujoco plant has wheel servos")
        if isinstance(value, bool) or not isinstance(value, int | float) or not value >= 0:
            raise ConfigError(f"{where}.wheel_integral must be a number >= 0 (1/s: the wheel "
                              f"servos' integral gain, 0: P servos); got {value!r}")
        out["wheel_integral"] = float(value)
    return out


def _scenario_path(path: Path) -> Path:
    """``path``, or a bare name found in the package's ``config/scenarios/``."""
    if not path.is_file() and not path.is_absolute():
        candidate = default_config_dir() / "scenarios" / path
        if candidate.is_file():
            return candidate
    return path


def _motion(motion: Any, where: str) -> dict[str, Any] | None:
    """A ``motion:`` mapping checked (None when absent)."""
    if motion is None:
        return None
    if not isinstance(motion, Mapping) or motion.get("kind") not in MOTIONS:
        raise ConfigError(f"{where} must be a mapping with kind one of {', '.join(MOTIONS)}; "
                          f"got {motion!r}")
    return dict(motion)


def _phases(phases_raw: list[dict[str, Any]], model: WholeBody, path: Path) -> list[PhaseSpec]:
    """The ``phases:`` of a scenario, each checked; only the last one's goal may move."""
    phases = []
    for i, ph in enumerate(phases_raw):
        where = f"{path.name}: phases[{i}]"
        if not isinstance(ph, Mapping):
            raise ConfigError(f"{where} must be a mapping; got {ph!r}")
        _check_keys(ph, _PHASE_KEYS, where)
        motion = _motion(ph.get("motion"), f"{where}.motion")
        if motion is not None and i != len(phases_raw) - 1:
            raise ConfigError(f"{where}.motion: only the last phase's goal can move")
        phases.append(PhaseSpec(
            goal=_goal(ph.get("goal"), model, f"{where}.goal"),
            stop=_stop_criterion(ph.get("stop", {}), f"{where}.stop"),
            max_time=_positive(ph.get("max_time", 60.0), f"{where}.max_time"),
            label=str(ph.get("label", f"phase {i}")),
            motion=motion,
        ))
    return phases


def _run(i: int, run: dict[str, Any], base: ControllerConfig, path: Path) -> RunSpec:
    """``runs[i]``: its controller on top of the scenario's, its motion, its robot model."""
    _check_keys(run, _RUN_KEYS, f"{path.name}: runs[{i}]")
    try:
        ctrl = controller_config_from_flat(flatten({"controller": run.get("controller", {})}),
                                           base)
    except ConfigError as exc:
        raise ConfigError(f"{path.name}: runs[{i}]: {exc}") from exc
    motion = _motion(run.get("motion"), f"{path.name}: runs[{i}].motion")
    run_robot = None
    if "robot" in run:  # the controller's model of the robot, e.g. tighter limits
        run_file = _robot_path(run["robot"], path)
        run_robot = robot_config_from_flat(load_yaml(run_file), run_file.resolve().parent)
    return RunSpec(str(run.get("name", f"run{i}")), ctrl, motion, run_robot)


_SENSING_KEYS = {"rate", "latency", "position_std", "heading_std", "seed", "compensation",
                 "source"}


def _sensing(sensing: Any, path: Path) -> dict[str, Any] | None:
    """The ``sensing:`` block checked (None: exact sensing)."""
    if sensing is None:
        return None
    if not isinstance(sensing, dict) or set(sensing) - _SENSING_KEYS:
        raise ConfigError(f"{path.name}: sensing must be a mapping of "
                          f"{', '.join(sorted(_SENSING_KEYS))}; got {sensing!r}")
    source = sensing.get("source", "tracker")
    if source not in ("tracker", "odom"):
        raise ConfigError(f"{path.name}: sensing.source must be tracker or odom; got {source!r}")
    if source == "odom" and set(sensing) != {"source"}:
        raise ConfigError(f"{path.name}: sensing with source: odom takes no tracker keys "
                          f"({', '.join(sorted(set(sensing) - {'source'}))}): the base pose is "
                          "the wheel odometry's")
    return sensing

def _positive(value: Any, where: str) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)) or not value > 0:
        raise ConfigError(f"{where} must be a number of seconds > 0; got {value!r}")
    return float(value)


def _read_tree(path: Path) -> dict[str, Any]:
    """The scenario file as nested YAML (phases and runs are lists of mappings), read once."""
    tree = read_yaml(path, "scenario") or {}
    if not isinstance(tree, dict):
        raise ConfigError(f"{path} must hold a mapping at the top level")
    return tree


def _list(tree: dict[str, Any], path: Path, key: str) -> list[dict[str, Any]]:
    value = tree.get(key, [])
    if not isinstance(value, list) or not all(isinstance(v, dict) for v in value):
        raise ConfigError(f"{path}: {key} must be a list of mappings")
    return value


def run_scenario(scenario: Scenario, *, runs: Sequence[str] | None = None) -> list[RunResult]:
    """Run every run (or those named in ``runs``) of ``scenario`` in pure simulation."""
    out = []
    for spec in scenario.select(runs):
        controller = make_controller(WholeBody(spec.controller_robot(scenario)), spec.controller)
        controller.obstacles = scenario.obstacles
        plant = scenario.make_plant()
        phases = []
        for p in spec.phases(scenario):
            motion = p.moving_goal()
            phases.append(Phase(p.goal if motion is None else motion.reference, p.stop,
                                p.max_time))
        tracker, predictor = scenario.tracker()
        traj = run_closed_loop(controller, plant, phases, tracker=tracker, predictor=predictor,
                               odometry=scenario.odometry)
        m = metrics(traj, scenario.phases[-1].stop)
        for i, tick in enumerate(traj.phase_converged):
            m[f"phase{i}_converged_tick"] = float("nan") if tick is None else float(tick)
        for i, (miss, stuck) in enumerate(zip(traj.phase_unreachable, traj.phase_stuck,
                                              strict=True)):
            if miss is not None:  # out of reach: the run went to the nearest pose
                m[f"phase{i}_unreachable"] = float(miss)
            if stuck is not None:
                m[f"phase{i}_stuck_at"] = float(stuck)
        out.append(RunResult(spec.name, spec.controller, traj, m))
    return out


def run_notes(scenario: Scenario, results: Sequence[RunResult]) -> list[str]:
    """One line per phase of a run whose goal was refused, out of reach or not reached for want
    of progress (what the node's status says: ``goal refused``, ``unreachable``, ``stuck``)."""
    out = []
    for r in results:
        traj = r.trajectory
        for i, (miss, stuck) in enumerate(zip(traj.phase_unreachable, traj.phase_stuck,
                                              strict=True)):
            label = (scenario.phases[i].label if i < len(scenario.phases) else "") or f"phase {i}"
            if miss is not None:
                out.append(f"{r.name}, {label}: the goal is out of reach within the joint "
                           f"limits (the nearest pose misses it by {miss:.3g}, "
                           f"||vec8(1 - x~)||); the run went to that pose")
            if stuck is not None:
                out.append(f"{r.name}, {label}: stuck from {stuck:.1f} s (the error had not "
                           f"fallen by a tenth in {STUCK_TIME:g} s)")
        if traj.refused is not None:
            out.append(f"{r.name}: goal refused: {traj.refused}")
    return out


#: What each column of :func:`format_table` means (printed under the table).
TABLE_LEGEND = (
    "ticks to 0.04: first tick from which ‖vec8(1 − x̃)‖ stays below 0.04, the thesis's "
    "real-robot criterion; the figure to compare with the thesis's iterations (thesis ticks).",
    "ticks to stop: first tick from which the error stays below the scenario's stop threshold; "
    "ticks run: until that held for its hold ticks (or the time limit), the run's length; "
    "— : no stop criterion (a moving goal).",
    "effort: √∫‖u_f‖² dt over the run, u_f = [ω_r, ω_l, θ̇₁..θ̇ₙ] in rad/s (Table 5.1); "
    "peak wheel: largest |ω| (rad/s); peak 1st s: largest ‖u_f‖ in the first second.",
    "peak accel, peak jerk: largest |du_f/dt|, |d²u_f/dt²| of any wheel or joint, from rest "
    "(the first command's jump counts).",
    "overshoot: furthest an error coefficient swings past its final value, as a fraction of "
    "where it started (0: monotone); final: ‖vec8(1 − x̃)‖ at the last tick.",
)


def _not_reached(key: str, m: Mapping[str, Any]) -> str:
    """``> N`` for a threshold the run never stayed below (N: the ticks it ran)."""
    threshold = {"ticks_to_threshold": None, "ticks_to_real_criterion": REAL_ROBOT_CRITERION}
    if key not in threshold or key not in m:
        return ""
    below = (m.get("converged", 1.0) == 1.0 if threshold[key] is None
             else m.get("final_error", 0.0) < threshold[key])
    return "" if below else f"> {m['ticks']:.0f}"


def _cell(form: str, value: float) -> str:
    """A figure, or ``—`` where the run has none (no stop criterion: a moving goal)."""
    return "—" if math.isnan(value) else form.format(value)


def format_table(scenario: Scenario, results: Sequence[Mapping[str, Any]],
                 legend: bool = True) -> str:
    """A Markdown table of the runs' metrics, the thesis's figures beside the comparable ones.

    ``results`` are mappings with ``name`` and ``metrics``.
    """
    thesis = scenario.thesis or {}
    stop = scenario.phases[-1].stop
    stop_label = f"ticks to stop ({stop.threshold:g})" if stop else "ticks to stop"
    cols = [("ticks_to_real_criterion", "ticks to 0.04", "{:.0f}"), ("@ticks", "thesis ticks"),
            (("ticks_to_threshold", stop_label, "{:.0f}")), ("ticks", "ticks run", "{:.0f}"),
            ("effort", "effort", "{:.4f}"), ("@effort", "thesis effort"),
            ("peak_wheel_speed", "peak wheel [rad/s]", "{:.3f}"),
            ("peak_command_first_second", "peak ‖u_f‖ 1st s", "{:.3f}"),
            ("peak_acceleration", "peak accel [rad/s²]", "{:.1f}"),
            ("peak_jerk", "peak jerk [rad/s³]", "{:.3g}"),
            ("overshoot", "overshoot", "{:.2f}"),
            ("limit_excess", "limit excess [rad]", "{:.1e}"),
            ("final_error", "final ‖1−x̃‖", "{:.2e}")]
    head = "| run | " + " | ".join(c[1] for c in cols) + " |"
    lines = [f"### {scenario.name}", "", head, "|" + "---|" * (len(cols) + 1)]
    for r in results:
        m = r["metrics"]
        th = thesis.get(r["name"], {}) if isinstance(thesis.get(r["name"], {}), Mapping) else {}
        cells = [str(th.get(c[0][1:], "")) if c[0].startswith("@")
                 else _not_reached(c[0], m) or _cell(c[2], m.get(c[0], math.nan))
                 for c in cols]
        lines.append(f"| {r['name']} | " + " | ".join(cells) + " |")
    if "nonlinear" in {r["name"] for r in results} and "linear" in {r["name"] for r in results}:
        by = {r["name"]: r["metrics"] for r in results}
        ratio = by["nonlinear"]["effort"] / by["linear"]["effort"]
        lines += ["", f"effort ratio nonlinear / linear: {ratio:.3f}"
                  + (f" (thesis Table 5.1: {thesis['effort_ratio']:.3f})"
                     if "effort_ratio" in thesis else "")]
    if legend:
        lines += ["", *TABLE_LEGEND]
    return "\n".join(lines)



#: Goal sets of the reaching study (docs/reaching_and_tracking.md): where the goal's base stands
#: relative to the start's (distance in m, bearing and heading spread in rad).
GOAL_SETS: dict[str, dict[str, Any]] = {
    # Ahead in the sense of the drive: any bearing, the goal's heading within 25 deg of it.
    "ahead": {"distance": (0.4, 2.2), "bearing": (-math.pi, math.pi),
              "heading": "bearing", "heading_spread": math.radians(25.0)},
    # Any heading at all, parking-like goals included.
    "any-heading": {"distance": (0.4, 2.2), "bearing": (-math.pi, math.pi),
                    "heading": "any", "heading_spread": math.pi},
    # Behind the robot (bearing 135-225 deg from its heading), close, any heading.
    "behind": {"distance": (0.3, 1.0), "bearing": (0.75 * math.pi, 1.25 * math.pi),
               "heading": "any", "heading_spread": math.pi},
}


def rest_configuration(model: WholeBody) -> np.ndarray:
    """A start for a robot with no scenario of its own
    (:meth:`WholeBody.rest_configuration`)."""
    return model.rest_configuration()


def goal_set(model: WholeBody, q_start: np.ndarray, kind: str, count: int, *, seed: int,
             arm_spread: float = 0.4) -> list[np.ndarray]:
    """``count`` seeded goal configurations (3 + n,) of one of :data:`GOAL_SETS`.

    The base stands at a distance and bearing (relative to the start's base pose) drawn
    uniformly from the set's ranges, with the set's heading; the arm within ``arm_spread`` rad of
    the start's posture and 5 % of each range inside its limits.  The goal pose is the end
    effector's at that configuration, so every goal is reachable within the limits.
    """
    if kind not in GOAL_SETS:
        raise ConfigError(f"unknown goal set {kind!r}; one of {', '.join(GOAL_SETS)}")
    spec = GOAL_SETS[kind]
    rng = np.random.default_rng(seed)
    x0, y0, phi0 = (float(v) for v in q_start[:3])
    span = model.q_max - model.q_min
    margin = 0.05 * np.where(np.isfinite(span), span, 0.0)
    out: list[np.ndarray] = []
    for _ in range(count):
        r = rng.uniform(*spec["distance"])
        bearing = phi0 + rng.uniform(*spec["bearing"])
        spread = rng.uniform(-spec["heading_spread"], spec["heading_spread"])
        heading = bearing + spread if spec["heading"] == "bearing" else phi0 + spread
        arm = np.clip(q_start[3:] + rng.uniform(-arm_spread, arm_spread, model.n_arm),
                      model.q_min + margin, model.q_max - margin)
        base = [x0 + r * math.cos(bearing), y0 + r * math.sin(bearing),
                wrap_angle(heading)]
        out.append(np.concatenate((base, arm)))
    return out
