"""Check a recorded run against the controller library: ``replay BAG --verify``.

The recorded inputs (``base_pose`` -- or ``odom``, where the bag's ``custom_data`` says the
controller took its base pose from odometry --, ``joint_states``, ``goal_pose``, in recorded
order) are fed
to the control law tick by tick with the parameters stored in the bag's ``custom_data`` (gains
and robot; the package defaults where a bag has none), and the commands it computes are compared
with the recorded ``wheel_velocities`` and ``arm_joint_velocities``.  A tick is where the
controller published a ``controller_state``: it used the base pose and joint states with that
tick's stamp and the goal its ``goal`` field names (in bags from before that field, the latest
goal recorded before the tick, which is ambiguous at a switch of goals under sim time).  A fixed
goal goes through the same :class:`~whole_body_control.planning.ReferenceGenerator` as in the
node (so a planned reference is planned again, from the same configuration at the same tick);
for a moving goal the reference the controller recorded (``x_ref``, ``xi_ref``) is used, so the
law is checked but not the node's estimate of the goal's twist.  No rclpy.
"""

from __future__ import annotations

import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from whole_body_control.config import (
    ControllerConfig,
)
from whole_body_control.control import Reference, make_controller
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.obstacle_map import ObstacleMap
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.planning import ReferenceGenerator
from whole_body_control.records.bag_io import (
    BagError,
    arm_configuration,
    base_configuration,
    pose_of,
    read_messages,
    read_metadata,
    robot_config_from_bag,
    stamp_ns,
)
from whole_body_control.records.state_layout import fields_of

__all__ = ["VerifyResult", "controller_config_from_bag", "verify_bag"]

TOPICS = ["base_pose", "joint_states", "goal_pose", "controller_state", "wheel_velocities",
          "arm_joint_velocities"]


@dataclass
class VerifyResult:
    """How a recorded run compares with the library, topic by topic."""
    ticks: int
    max_difference: dict[str, float]
    worst_tick: dict[str, int]
    problems: list[str]

    def ok(self, tolerance: float) -> bool:
        """Whether every topic agrees within ``tolerance`` and nothing was missing."""
        return not self.problems and all(v <= tolerance for v in self.max_difference.values())

    def report(self, tolerance: float) -> str:
        """The comparison in lines, one per topic, with the verdict."""
        lines = [f"{self.ticks} ticks verified"]
        for topic, diff in self.max_difference.items():
            verdict = "ok" if diff <= tolerance else f"FAILED (tolerance {tolerance:g})"
            lines.append(f"{topic}: largest difference {diff:.3g} at tick "
                         f"{self.worst_tick[topic]}: {verdict}")
        lines += [f"FAILED: {p}" for p in self.problems]
        return "\n".join(lines)


def controller_config_from_bag(custom: dict[str, str], path: str | Path = "bag"
                               ) -> ControllerConfig:
    """The controller settings a bag's ``custom_data`` records (BagError if it has none: a
    default would recompute another controller and report a difference that is not there).

    Bags recorded before ``reference`` existed regulated straight to the goal: ``direct``;
    bags recorded before ``limit_acceleration`` existed did not limit acceleration.
    """
    if "gains" not in custom:
        raise BagError(f"{path}: records no controller settings (custom_data 'gains'), so its "
                       "ticks cannot be recomputed; bags that experiment writes have them, and "
                       "so do the recorder's when it records controller_settings")
    if custom.get("settings_changed") == "true":
        raise BagError(f"{path}: the controller's settings changed during the run "
                       "(controller_settings), so its ticks cannot be recomputed with one")
    gains = json.loads(custom["gains"])
    gains.setdefault("reference", "direct")
    gains.setdefault("limit_acceleration", False)  # nor did they limit acceleration
    gains.setdefault("limit_lookahead", False)  # and they clamped joints at their limits
    return ControllerConfig(**gains)


def _columns(msg) -> tuple[int | None, int | None, int | None]:
    """Where the goal index, the ``final`` flag and ``x_ref_0`` are in controller_state."""
    labels = fields_of(msg)

    def index(key: str) -> int | None:
        return labels.index(key) if key in labels else None

    return index("goal"), index("final"), index("x_ref_0")


def _recorded_reference(data, final_col: int | None, ref_col: int | None) -> Reference | None:
    """The moving reference a tick recorded (None for a fixed goal or an older bag)."""
    if final_col is None or ref_col is None or data[final_col] != 1.0:
        return None
    x_ref = np.asarray(data[ref_col:ref_col + 8], dtype=float)
    twist = np.asarray(data[ref_col + 8:ref_col + 16], dtype=float)
    return Reference(x_ref, twist) if twist.any() else None


def verify_bag(path: str | Path) -> VerifyResult:
    """Recompute every tick of a recorded controller run; see the module docs."""
    custom = read_metadata(path)["custom_data"]
    if custom.get("clock") == "realtime":
        raise BagError(f"{path}: a real-time bag (custom_data clock: realtime); --verify "
                       "recomputes lockstep bags only, where every tick's inputs carry the "
                       "tick's stamp (a real-time controller ticks on its timer between them)")
    if custom.get("obstacles_topic") == "true":
        raise BagError(f"{path}: obstacles came on the controller's obstacles topic during the "
                       "run; --verify recomputes runs whose obstacles all come from its "
                       "obstacles_file (or a scenario's obstacles:)")
    robot = robot_config_from_bag(custom)
    config = controller_config_from_bag(custom, path)
    model = WholeBody(robot)
    # A controller with base_pose_source: odom took the base pose from odometry.
    base_topic = "odom" if custom.get("base_pose_source") == "odom" else "base_pose"
    run = _read_run(path, list(robot.arm.joint_names), base_topic)
    obstacles = ObstacleMap(np.array(json.loads(custom["obstacles"]), dtype=float)
                            if "obstacles" in custom else None)
    obstacles.origin = 0.0  # lockstep: the file's obstacles move from sim time 0, as the node's
    computed, problems = _recompute(path, run, make_controller(model, config),
                                    ReferenceGenerator(model, config), obstacles)
    if not computed and not problems:
        raise BagError(f"{path}: no controller ticks (controller_state) to verify")
    return _compare(computed, run.commands, problems)


@dataclass
class _RecordedRun:
    """What a bag holds of a run: inputs by stamp (ns), goals and ticks by record time (ns)."""

    bases: dict[int, np.ndarray] = field(default_factory=dict)
    arms: dict[int, np.ndarray] = field(default_factory=dict)
    goals: list[tuple[int, np.ndarray]] = field(default_factory=list)
    #: per tick: record time, t (s), the goal's index (None: older bags), a recorded moving
    #: reference (None: a fixed goal)
    ticks: list[tuple[int, float, int | None, Reference | None]] = field(default_factory=list)
    commands: dict[str, list[np.ndarray]] = field(default_factory=lambda: {
        "wheel_velocities": [], "arm_joint_velocities": []})

    def distinct_goals(self) -> list[np.ndarray]:
        """The goals as the controller counted them: the same pose again is not a new goal."""
        distinct: list[np.ndarray] = []
        for _r, g in self.goals:
            if not distinct or not dq.same_pose(g, distinct[-1]):
                distinct.append(g)
        return distinct


def _read_run(path: str | Path, names: list[str], base_topic: str = "base_pose"
              ) -> _RecordedRun:
    """The recorded run, its base pose from ``base_topic`` (``base_pose`` or ``odom``).  Topics
    are matched by stamps, not by their order in the bag: under sim time a tick's state and its
    commands are recorded with the same timestamp, in no defined order."""
    run = _RecordedRun()
    columns: tuple[int | None, int | None, int | None] | None = None
    topics = [base_topic if t == "base_pose" else t for t in TOPICS]
    for topic, t_rec, msg in read_messages(path, topics):
        if topic == base_topic:
            run.bases[stamp_ns(msg)] = base_configuration(msg)
        elif topic == "joint_states":
            arm = arm_configuration(msg, names)
            if arm is not None:
                run.arms[stamp_ns(msg)] = arm
        elif topic == "goal_pose":
            run.goals.append((t_rec, pose_of(msg)))
        elif topic == "controller_state":
            if columns is None:
                columns = _columns(msg)  # where the fields are in controller_state
            goal_col, final_col, ref_col = columns
            run.ticks.append((t_rec, float(msg.data[0]),
                              None if goal_col is None else round(msg.data[goal_col]),
                              _recorded_reference(msg.data, final_col, ref_col)))
        else:
            run.commands[topic].append(np.asarray(msg.data, dtype=float))
    return run


def _recompute(path: str | Path, run: _RecordedRun, law: Any, generator: ReferenceGenerator,
               obstacles: ObstacleMap | None = None) -> tuple[list[np.ndarray], list[str]]:
    """Each recorded tick's command recomputed from its inputs; the problems met (a tick
    without inputs ends the recomputation)."""
    computed: list[np.ndarray] = []
    problems: list[str] = []
    distinct = run.distinct_goals()
    for t_rec, t, goal_index, moving in run.ticks:
        stamp = round(t * 1e9)
        missing = [name for name, ok in (("base_pose", stamp in run.bases),
                                         ("joint_states", stamp in run.arms),
                                         ("goal_pose", bool(run.goals))) if not ok]
        if missing:
            if not computed and "goal_pose" not in missing:
                what = f"{path}: its first tick (t = {t:.3f} s) has no recorded " \
                       f"{' or '.join(missing)} at its stamp"
                if read_metadata(path)["custom_data"].get("clock") == "lockstep":
                    raise BagError(f"{what}, though it says it recorded a lockstep run: the "
                                   "recorder lost the run's first messages (it fell behind)")
                raise BagError(f"{what}: not a lockstep bag; --verify recomputes lockstep "
                               "bags only")
            problems.append(f"tick at t = {t:.3f} s: no recorded {' or '.join(missing)} for it")
            break
        q = np.concatenate((run.bases[stamp], run.arms[stamp]))
        if obstacles is not None:  # where the controller had them (from its first tick on)
            law.obstacles = generator.obstacles = obstacles.rows_at(t)
        if moving is not None:  # with the posture the node followed it from
            reference = generator.following.attach(moving, q, t)
        else:
            generator.set_goal(_goal_of_tick(run, distinct, goal_index, t_rec), t)
            reference = generator.reference(q, t)
        computed.append(law.step(q, reference, t).u_f)
    return computed, problems


def _goal_of_tick(run: _RecordedRun, distinct: list[np.ndarray], goal_index: int | None,
                  t_rec: int) -> np.ndarray:
    """The goal a tick was computed for: the one the controller names, or (older bags) the
    latest goal recorded by then.  The controller ticks only once it has a goal, so a goal
    recorded a little later than the first tick (clocks of different nodes) is that tick's."""
    if goal_index is not None and 1 <= goal_index <= len(distinct):
        return distinct[goal_index - 1]
    return ([g for r, g in run.goals if r <= t_rec] or [run.goals[0][1]])[-1]


def _compare(computed: list[np.ndarray], commands: dict[str, list[np.ndarray]],
             problems: list[str]) -> VerifyResult:
    """The largest difference per command topic between recomputed and recorded commands."""
    n = len(computed)
    diff: dict[str, float] = {}
    worst: dict[str, int] = {}
    for topic, part in (("wheel_velocities", slice(0, 2)), ("arm_joint_velocities",
                                                            slice(2, None))):
        rec = commands[topic]
        # Each tick sends one command; a controller that shuts down adds one zero command.
        if len(rec) < n:
            problems.append(f"{topic}: {len(rec)} recorded commands for {n} ticks")
            continue
        d = [float(np.abs(c[part] - r).max()) if r.shape == c[part].shape else math.inf
             for c, r in zip(computed, rec[:n], strict=True)]
        if d:
            worst[topic] = int(np.argmax(d))
            diff[topic] = max(d)
    return VerifyResult(n, diff, worst, problems)
