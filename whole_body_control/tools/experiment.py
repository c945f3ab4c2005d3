"""``experiment``: run a scenario's runs as separate ROS processes and record each one.

    experiment SCENARIO.yaml [--output DIR] [--runs NAME ...] [--clock lockstep|realtime]
               [--topics TOPIC ...] [--max-time S] [--no-report]

For each run it starts ``recorder``, ``controller``, ``goal_publisher`` and ``kinematic_robot``
(``mujoco_robot`` for a scenario with ``plant: {type: mujoco}``)
as their own processes (no ``launch``), waits for the run to end (the last goal's stop criterion,
or the scenario's time), stops every process (SIGINT, then SIGKILL after a grace period; also on
Ctrl-C), and writes ``DIR/<scenario>/<run>/`` (the bag), ``DIR/<scenario>/report/`` (tables and
plots, as ``report`` makes them) and ``DIR/metrics.json`` (with ``dropped_messages``, the
recorder's own count); then prints a table per scenario beside the thesis's figures.  Each
lockstep bag must reproduce its run tick by tick (``replay --verify``), or the experiment fails.

``lockstep`` (default): the kinematic robot owns ``/clock`` and advances one tick per command,
so a run goes as fast as the machine allows and two runs publish identical commands.
``realtime``: everything ticks on the wall clock at the controller's rate, as on the robot.

``--topics`` records only these topics (default: all the recorder knows); ``--max-time`` ends
every run after S simulated seconds (the reference bags in ``bags/`` are made with both, see
``make reference-bags``).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import shutil
import signal
import subprocess
import sys
import tempfile
import time
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import yaml

from whole_body_control import __version__
from whole_body_control.config import ConfigError, flatten, robot_config_to_flat
from whole_body_control.model import dual_quaternion as dq
from whole_body_control.model.collision import obstacle_entries
from whole_body_control.model.whole_body import WholeBody
from whole_body_control.nodes.recorder import DEFAULT_TOPICS
from whole_body_control.nodes.run_watcher import RunWatcher, ros_session
from whole_body_control.records.bag_frames import add_robot_frames
from whole_body_control.records.bag_io import (
    BagError,
    read_metadata,
    settings_custom_data,
    trajectory_from_bag,
)
from whole_body_control.records.verify import verify_bag
from whole_body_control.report.analysis import write_report
from whole_body_control.sim.metrics import REAL_ROBOT_CRITERION, metrics
from whole_body_control.sim.mujoco_plant import WHEEL_INTEGRAL
from whole_body_control.sim.runner import StopCriterion, Trajectory
from whole_body_control.sim.scenarios import (
    TABLE_LEGEND,
    RunSpec,
    Scenario,
    format_table,
    load_scenario,
)
from whole_body_control.tools.children import popen
from whole_body_control.tools.progress import bar

__all__ = ["main", "node_params", "run_experiment"]

GRACE = 10.0  # s between SIGINT and SIGKILL (a node waits up to 4 s for acknowledgements)
DRAIN = 0.5  # s after the end of a run before the nodes are stopped
VERIFY_TOLERANCE = 1e-9  # rad/s: a lockstep bag against the library, as `replay --verify`


#: The controller's status period in experiments (sim time) and the wall time without a status
#: after which a run that reached its tick cap is over.
STATUS_PERIOD = 0.1
IDLE = 0.5

#: What a run's bag must have for its report and for ``replay --verify``.
NEEDED_TOPICS = frozenset({"base_pose", "joint_states", "goal_pose", "wheel_velocities",
                           "arm_joint_velocities", "controller_state"})


def _flat_lists(flat: dict[str, Any]) -> dict[str, Any]:
    """Dotted keys as they are (``lockstep`` and ``lockstep.subscribers`` cannot nest in
    YAML); tuples as lists."""
    return {k: list(v) if isinstance(v, tuple) else v for k, v in flat.items()}


def _total_ticks(scenario: Scenario, run: RunSpec, max_time: float | None = None) -> int:
    """Ticks of the scenario's whole time (or of ``max_time`` s if shorter): the robot's cap and
    the watcher's end of a run."""
    ticks = int(sum(round(p.max_time / run.controller.period) for p in scenario.phases))
    if max_time is not None:
        ticks = min(ticks, round(max_time / run.controller.period))
    return ticks


def node_params(scenario: Scenario, run: RunSpec, *, lockstep: bool, bag: Path,
                goals_file: Path, topics: Sequence[str] | None = None,
                max_time: float | None = None, obstacles_file: Path | None = None
                ) -> dict[str, dict[str, Any]]:
    """ROS parameters of each node for one run (the params files the experiment writes)."""
    import dataclasses

    # The robot as built (the kinematic robot) and as the controller models it (a run may give
    # the controller tighter joint limits than the hardware's: thesis 5.2.3.2).
    robot = robot_config_to_flat(scenario.robot)
    controller_robot = robot_config_to_flat(run.controller_robot(scenario))
    controller = flatten({"controller": dataclasses.asdict(run.controller)})
    total_ticks = _total_ticks(scenario, run, max_time)
    stops = [p.stop for p in scenario.phases]
    recorded = list(topics) if topics else list(DEFAULT_TOPICS)
    # In lockstep the controller computes no tick before everyone who listens has matched:
    # the recorder (on what it records), the robot (commands), the goal publisher and the
    # experiment's watcher (status).
    listeners = {"wheel_velocities": 1, "arm_joint_velocities": 1, "status": 2}
    for topic in ("wheel_velocities", "arm_joint_velocities", "controller_state",
                  "end_effector_pose", "status"):
        n = listeners.get(topic, 0) + (topic in recorded)
        if n:
            listeners[topic] = n
    return {
        "controller": {**controller_robot, **controller, "use_sim_time": lockstep,
                       "lockstep": lockstep,
                       "latency_compensation": bool((scenario.sensing or {}).get(
                           "compensation", True)),
                       "base_pose_source": scenario.base_pose_source,
                       "hold_when_converged": True, "status_period": STATUS_PERIOD,
                       # as the pure runs: an unreachable goal's nearest pose is gone to
                       "unreachable": "nearest",
                       # In real time too: a recorder that matched the controller's outputs
                       # late (a loaded machine) once left a bag shorter than the run.
                       "lockstep.wait_subscribers": [f"{t}={n}" for t, n in listeners.items()],
                       "stop.threshold": [s.threshold if s else 0.0 for s in stops],
                       "stop.hold_ticks": [s.hold_ticks if s else 10**9 for s in stops],
                       "stop.measure": [s.measure if s else "error" for s in stops],
                       "obstacles_file": str(obstacles_file) if obstacles_file else ""},
        robot_node(scenario): {
            **robot, "initial_configuration": [float(v) for v in scenario.start],
            "period": run.controller.period, "lockstep": lockstep, "lockstep.subscribers": 2,
            "lockstep.max_ticks": total_ticks, **_tracker_params(scenario),
            **({"model": scenario.plant.get("model", ""),
                "wheel_integral": scenario.plant.get("wheel_integral", WHEEL_INTEGRAL)}
               if scenario.plant["type"] == "mujoco" else {})},
        # A moving goal moves on the experiment's clock (sim time in lockstep); a fixed one
        # stays off /clock, whose message every tick would slow the loop.
        # The first goal goes out once the controller and the recorder both listen: a moving
        # goal's first sample, missed by a recorder that matched late, once left the bag
        # without the goal the controller's first tick used (verify then missed by 6e-5).
        "goal_publisher": {**robot, "goals_file": str(goals_file),
                           "use_sim_time": lockstep and run.phases(scenario)[-1].motion
                           is not None,
                           "wait_subscribers": 1 + ("goal_pose" in recorded)},
        # In lockstep the bag is verified tick by tick, a stricter check than the recorder's
        # sequence numbers, whose single-threaded executor would slow every tick: the events
        # executor records there.
        "recorder": {"output": str(bag), "use_sim_time": lockstep, "topics": recorded,
                     "sequence_check": not lockstep,
                     "custom_data": [
            f"scenario={scenario.name}", f"run={run.name}", f"controller={run.controller.law}",
            *(f"{k}={v}" for k, v in settings_custom_data(
                run.controller, run.controller_robot(scenario), lockstep=lockstep,
                base_pose_source=scenario.base_pose_source,
                obstacles=scenario.obstacles).items()),
            f"package_version={__version__}"]},
    }


def _tracker_params(scenario: Scenario) -> dict[str, Any]:
    """The kinematic robot's stand-in for a scenario's ``sensing:`` (real time only: in
    lockstep the robot publishes exact poses)."""
    s = scenario.sensing or {}
    if not s or scenario.odometry:
        return {}
    return {"base_pose_rate": float(s.get("rate", 30.0)), "delay": float(s.get("latency", 0.05)),
            "noise.position_std": float(s.get("position_std", 0.0)),
            "noise.heading_std": float(s.get("heading_std", 0.0)), "seed": int(s.get("seed", 0))}


def _goals_yaml(scenario: Scenario, run: RunSpec) -> str:
    goals = []
    phases = run.phases(scenario)
    for phase in phases:
        p, r = dq.pose_from_dual_quaternion(phase.goal)
        goals.append({"position": [float(v) for v in p], "orientation": [float(v) for v in r]})
    moving = phases[-1].motion
    return yaml.safe_dump({"goals": goals, **({"moving": dict(moving)} if moving else {})})


class _progress:
    """A progress bar of one run on a terminal (ticks, rate, error), nothing otherwise."""

    def __init__(self, what: str, total: int) -> None:
        self._bar = bar(total=total, what=what, unit="tick")
        self._shown = 0

    def __enter__(self) -> _progress:
        return self

    def __exit__(self, *exc: object) -> None:
        self._bar.close()

    def show(self, ticks: int, error: float) -> None:
        if ticks > self._shown:
            self._bar.set_postfix_str(f"error {error:.2e}", refresh=False)
            self._bar.update(ticks - self._shown)
            self._shown = ticks


def robot_node(scenario: Scenario) -> str:
    """The node that stands in for the robot: ``kinematic_robot``, or ``mujoco_robot`` for a
    scenario with ``plant: {type: mujoco}``."""
    return "mujoco_robot" if scenario.plant["type"] == "mujoco" else "kinematic_robot"


def _start(module: str, params_file: Path, log: Path) -> subprocess.Popen:
    with log.open("w") as out:
        return popen(
            [sys.executable, "-m", f"whole_body_control.nodes.{module}", "--ros-args",
             "--params-file", str(params_file)],
            stdout=out, stderr=subprocess.STDOUT, stdin=subprocess.DEVNULL)


def _stop(procs: Sequence[subprocess.Popen]) -> None:
    """SIGINT, then SIGKILL after GRACE; the recorder (the first) last, once the others have
    flushed what they published to it."""
    recorder, others = procs[:1], procs[1:]
    for group in (others, recorder):
        for p in group:
            if p.poll() is None:
                p.send_signal(signal.SIGINT)
        deadline = time.monotonic() + GRACE
        for p in group:
            try:
                p.wait(timeout=max(0.1, deadline - time.monotonic()))
            except subprocess.TimeoutExpired:
                os.killpg(p.pid, signal.SIGKILL)
                p.wait()


def run_once(scenario: Scenario, run: RunSpec, out_dir: Path, *, lockstep: bool,
             wall_timeout: float | None = None, topics: Sequence[str] | None = None,
             max_time: float | None = None) -> tuple[dict[str, Any], Trajectory]:
    """One run as four processes; its metrics and record, both from the bag it recorded."""
    bag = out_dir / scenario.name / run.name
    bag.parent.mkdir(parents=True, exist_ok=True)
    if bag.exists():
        raise ConfigError(f"{bag} exists already; choose another --output")
    work = Path(tempfile.mkdtemp(prefix=f"wbc_{run.name}_"))
    files = _write_params(scenario, run, work, lockstep=lockstep, bag=bag, topics=topics,
                          max_time=max_time)
    sim_time = sum(p.max_time for p in scenario.phases)
    if max_time is not None:
        sim_time = min(sim_time, max_time)
    timeout = wall_timeout if wall_timeout is not None else (
        60.0 + (10.0 * sim_time if lockstep else 2.0 * sim_time))
    rate = _run_processes(scenario, run, files, work, timeout=timeout, max_time=max_time,
                          lockstep=lockstep)
    shutil.rmtree(work, ignore_errors=True)  # the logs are kept only when a run fails
    return _results_of_bag(scenario, run, bag, lockstep=lockstep, rate=rate)


def _write_params(scenario: Scenario, run: RunSpec, work: Path, *, lockstep: bool, bag: Path,
                  topics: Sequence[str] | None, max_time: float | None) -> dict[str, Path]:
    """The goals file and each node's params file of one run, in ``work``."""
    goals_file = work / "goals.yaml"
    goals_file.write_text(_goals_yaml(scenario, run))
    obstacles_file = None
    if len(scenario.obstacles):
        obstacles_file = work / "obstacles.yaml"
        obstacles_file.write_text(yaml.safe_dump(
            {"obstacles": obstacle_entries(scenario.obstacles)}))
    files = {}
    for name, params in node_params(scenario, run, lockstep=lockstep, bag=bag,
                                    goals_file=goals_file, topics=topics, max_time=max_time,
                                    obstacles_file=obstacles_file).items():
        files[name] = work / f"{name}.yaml"
        files[name].write_text(yaml.safe_dump({name: {"ros__parameters": _flat_lists(params)}}))
    return files


def _run_processes(scenario: Scenario, run: RunSpec, files: dict[str, Path], work: Path, *,
                   timeout: float, max_time: float | None, lockstep: bool = True) -> float:
    """Start the four nodes, follow the run to its end, stop them; the ticks per wall second."""
    watcher = RunWatcher(len(scenario.phases))
    procs: list[subprocess.Popen] = []
    try:
        for module in ("recorder", "controller", "goal_publisher", robot_node(scenario)):
            procs.append(_start(module, files[module], work / f"{module}.log"))
        max_ticks = _total_ticks(scenario, run, max_time)
        # The status comes every status_period (sim time), so the last one can show up to that
        # many ticks fewer than the robot's cap; once it is that close and the clock has
        # stopped (no status for IDLE s of wall time), the run is over.
        slack = math.ceil(STATUS_PERIOD / run.controller.period) + 1

        def over() -> bool:
            # (a refused goal's ticks are still ones, not counted as computed: the stamp is)
            near_end = max(watcher.ticks, round(watcher.stamp / run.controller.period)
                           if lockstep else 0) >= max_ticks - slack
            return watcher.done or watcher.ticks >= max_ticks or (
                near_end and time.monotonic() - watcher.last_status_wall > IDLE)

        deadline = time.monotonic() + timeout
        with _progress(f"{scenario.name}/{run.name}", max_ticks) as bar:
            while time.monotonic() < deadline and not over():
                watcher.spin_once(0.05)
                bar.show(watcher.ticks, watcher.error)
                dead = [p for p in procs if p.poll() is not None]
                if dead:
                    raise RuntimeError(f"a node exited early (code {dead[0].returncode}); "
                                       f"see {work}")
        if not over():
            raise RuntimeError(f"run {run.name} did not finish within {timeout:.0f} s (wall); "
                               f"logs in {work}")
        # The run is over (the controller holds, the clock stands still); let the recorder
        # take the last tick's messages off the wire before it is stopped.
        drain = time.monotonic() + DRAIN
        while time.monotonic() < drain:
            watcher.spin_once(0.05)
        span = watcher.last_tick_wall - (watcher.first_tick_wall or watcher.last_tick_wall)
        return (watcher.ticks - watcher.first_tick) / span if span > 0 else float("nan")
    finally:
        _stop(procs)
        watcher.destroy_node()


def _results_of_bag(scenario: Scenario, run: RunSpec, bag: Path, *, lockstep: bool,
                    rate: float) -> tuple[dict[str, Any], Trajectory]:
    """A finished run's record and metrics from its bag, which a lockstep run must reproduce
    tick by tick; the bag gains the robot's frames."""
    model = WholeBody(run.controller_robot(scenario))  # limits as the controller has them
    traj = trajectory_from_bag(bag, period=run.controller.period, q_min=model.q_min,
                               q_max=model.q_max)
    dropped = recorder_drops(bag)
    if lockstep:
        # A recording with a hole is an error, not a result.
        check = verify_bag(bag)
        if not check.ok(VERIFY_TOLERANCE):
            raise RuntimeError(f"run {run.name}: the bag {bag} does not reproduce the run "
                               f"(the recorder reported {dropped} dropped message(s)):\n"
                               + check.report(VERIFY_TOLERANCE))
    elif dropped:
        print(f"[{scenario.name}] {run.name}: the recorder reported {dropped} dropped "
              f"message(s); the bag has holes", file=sys.stderr, flush=True)
    add_robot_frames(bag)  # /tf, /tf_static, /robot_description: the robot in Foxglove, RViz
    m: dict[str, Any] = dict(metrics(traj, scenario.phases[-1].stop))
    m["clock"] = "lockstep" if lockstep else "realtime"
    m["ticks_per_wall_second"] = rate
    m["dropped_messages"] = dropped
    return m, traj


def recorder_drops(bag: Path) -> int:
    """Messages the recorder reported lost (``custom_data.dropped_messages``; 0 if absent)."""
    entry = read_metadata(bag).get("custom_data", {}).get("dropped_messages")
    return int(json.loads(entry)["total"]) if entry else 0


def run_experiment(scenario: Scenario, out_dir: Path, *, lockstep: bool = True,
                   runs: Sequence[str] | None = None, topics: Sequence[str] | None = None,
                   max_time: float | None = None, report: bool = True
                   ) -> list[dict[str, Any]]:
    """Run, record and check ``scenario``'s runs (or those in ``runs``) into ``out_dir``; one
    ``{name, metrics}`` per run, and the report unless ``report`` is False."""
    results = []
    trajectories = {}
    for run in scenario.select(runs):
        print(f"[{scenario.name}] {run.name} ...", file=sys.stderr, flush=True)
        t0 = time.monotonic()
        m, trajectories[run.name] = run_once(scenario, run, out_dir, lockstep=lockstep,
                                             topics=topics, max_time=max_time)
        wall = time.monotonic() - t0
        m["wall_time"] = wall
        print(f"[{scenario.name}] {run.name}: {int(m['ticks'])} ticks in {wall:.1f} s",
              file=sys.stderr, flush=True)
        results.append({"name": run.name, "metrics": m})
    if trajectories and report:
        print(f"[{scenario.name}] writing the report ...", file=sys.stderr, flush=True)
        write_report(trajectories, scenario.model(), out_dir / scenario.name / "report",
                     scenario.name, lambda t: metrics(t, StopCriterion(REAL_ROBOT_CRITERION, 1)),
                     thesis=scenario.thesis)
    return results


class _StopOnSignals:
    """SIGINT and SIGTERM end the experiment the same way: KeyboardInterrupt, which stops every
    node of the current run (rclpy's own handlers would turn SIGTERM into a traceback).  The
    previous handlers come back on exit (``main`` is also a library call)."""

    def __init__(self) -> None:
        self.received: list[int] = []
        self._previous = {s: signal.signal(s, self._handle)
                          for s in (signal.SIGINT, signal.SIGTERM)}

    def _handle(self, signum: int, frame: Any) -> None:  # a signal handler's signature
        self.received.append(signum)
        if len(self.received) == 1:  # a second signal while stopping: let the stopping finish
            raise KeyboardInterrupt

    @property
    def signum(self) -> int:
        return self.received[0] if self.received else signal.SIGINT

    def restore(self) -> None:
        for s, handler in self._previous.items():
            signal.signal(s, handler)


def _check_runnable(scenarios: Sequence[Scenario], runs: Sequence[str] | None, out: Path
                    ) -> None:
    """ConfigError unless every run of ``scenarios`` can run across processes into ``out``: no
    bag's place taken."""
    for scenario in scenarios:
        taken = [out / scenario.name / r.name for r in scenario.select(runs)
                 if (out / scenario.name / r.name).exists()]
        if taken:
            raise ConfigError(f"{taken[0]} exists already (bags are never overwritten); "
                              "choose another --output")


def main(argv: Sequence[str] | None = None) -> int:
    """The ``experiment`` executable; returns its exit code."""
    argv = list(sys.argv[1:] if argv is None else argv)
    ros_args = []
    if "--ros-args" in argv:
        i = argv.index("--ros-args")
        argv, ros_args = argv[:i], argv[i:]
    parser = argparse.ArgumentParser(
        prog="experiment", description=__doc__.split("\n\n")[1],
        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=(
            "Scenario names are looked up in the package's config/scenarios/ when not a "
            "path.\nExit codes: 0 done, 1 a run or its check failed, 2 bad input, 128+N "
            "stopped by signal N.\n\nexamples:\n"
            "  experiment thesis_comparison.yaml\n"
            "  experiment thesis_gains.yaml --runs kv1_kp0.6 kv2_kp0.6 --output out/gains\n"
            "  experiment reach_anywhere.yaml --clock realtime --no-report"))
    parser.add_argument("scenarios", nargs="*", default=["thesis_comparison.yaml"])
    parser.add_argument("--output", default="out/experiments", help="folder for bags and "
                        "metrics.json (default: out/experiments)")
    parser.add_argument("--runs", nargs="*", help="only these runs")
    parser.add_argument("--clock", choices=("lockstep", "realtime"), default="lockstep")
    parser.add_argument("--topics", nargs="*", help="record only these topics (default: all "
                        "of " + ", ".join(DEFAULT_TOPICS) + ")")
    parser.add_argument("--max-time", type=float, help="end every run after this many "
                        "simulated seconds")
    parser.add_argument("--no-report", action="store_true", help="bags and metrics.json only "
                        "(no plots)")
    args = parser.parse_args(argv)
    if args.topics is not None:
        unknown = sorted(set(args.topics) - set(DEFAULT_TOPICS))
        missing = sorted(NEEDED_TOPICS - set(args.topics))
        if unknown or missing:
            parser.error("--topics: " + (f"unknown {', '.join(unknown)}" if unknown else
                                         f"{', '.join(missing)} needed (report and --verify "
                                         f"use them)"))
    out = Path(args.output)
    # Every scenario and run checked, and every bag's place free, before anything starts.
    try:
        scenarios = [load_scenario(name) for name in args.scenarios]
        _check_runnable(scenarios, args.runs, out)
    except ConfigError as exc:
        print(f"experiment: {exc}", file=sys.stderr)
        return 2
    signals = _StopOnSignals()
    try:
        session = ros_session(["experiment", *ros_args])
    except ConfigError as exc:
        signals.restore()
        print(f"experiment: {exc}", file=sys.stderr)
        return 2
    report: dict[str, Any] = {}
    try:
        for scenario in scenarios:
            results = run_experiment(scenario, out, lockstep=args.clock == "lockstep",
                                     runs=args.runs, topics=args.topics,
                                     max_time=args.max_time, report=not args.no_report)
            print(format_table(scenario, results, legend=False))
            print()
            report[scenario.name] = {r["name"]: r["metrics"] for r in results}
            out.mkdir(parents=True, exist_ok=True)
            (out / "metrics.json").write_text(json.dumps(report, indent=2, sort_keys=True,
                                                         default=float))
        print("\n".join(TABLE_LEGEND))
    except ConfigError as exc:  # bad input: a scenario, a run name, an option
        print(f"experiment: {exc}", file=sys.stderr)
        return 2
    except (BagError, RuntimeError) as exc:  # a run or its check failed
        print(f"experiment: {exc}", file=sys.stderr)
        return 1
    except KeyboardInterrupt:
        print(f"experiment: interrupted ({signal.Signals(signals.signum).name}); every node "
              "was stopped", file=sys.stderr)
        return 128 + signals.signum
    finally:
        session.close()
        signals.restore()
    return 0


if __name__ == "__main__":
    sys.exit(main())


