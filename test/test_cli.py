"""Every executable as a new user meets it: --help, careless input, parameters (issue 12).

Each test drives the installed executable (or the library call behind it) with the input a user
gets wrong and asserts the one line it answers with, the exit code, and that nothing else
happened: no bag folder, no file in the working directory, no goal published, no parameter
changed where the change was refused.
"""

from __future__ import annotations

import json
import os
import pty
import re
import select
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
import rclpy
from diagnostic_msgs.msg import DiagnosticStatus
from geometry_msgs.msg import PoseStamped
from rclpy.executors import SingleThreadedExecutor
from rclpy.parameter import Parameter
from ros_harness import private_node, wait_for
from rosbags.rosbag2 import StoragePlugin, Writer
from rosbags.typesys import Stores, get_typestore
from sensor_msgs.msg import JointState

from whole_body_control.nodes.cli import Param, section_applies, warnings_for
from whole_body_control.nodes.conversions import base_pose_msg, joint_state_msg
from whole_body_control.records.bag_io import read_metadata

REPO = Path(__file__).resolve().parents[1]
ARM = [f"arm_joint_{i}" for i in range(1, 6)]
Q_ARM = [0.0, 0.1, -1.5, -1.3, 1.3]
BAGS = REPO / "bags" / "thesis_comparison"
BIN = Path(sys.executable).parent
#: Every console script setup.py installs (so that a new one cannot miss these checks).
EXECUTABLES = tuple(re.findall(r'"(\w+) = whole_body_control\.tools\.entry:\w+"',
                               (Path(__file__).resolve().parents[1] / "setup.py").read_text()))
NODE_MODULES = {"controller", "kinematic_robot", "mujoco_robot", "goal_publisher", "recorder",
                "replay", "experiment", "visualizer", "param"}


def command(name: str) -> list[str]:
    """The installed console script, else the module it runs."""
    script = BIN / name
    if script.exists():
        return [str(script)]
    package = "nodes" if name in NODE_MODULES else "tools"
    return [sys.executable, "-m", f"whole_body_control.{package}.{name}"]


def run(name: str, *args: str, cwd: Path, timeout: float = 60.0) -> subprocess.CompletedProcess:
    return subprocess.run([*command(name), *args], cwd=cwd, capture_output=True, text=True,
                          timeout=timeout, stdin=subprocess.DEVNULL)


def one_line(proc: subprocess.CompletedProcess) -> str:
    """The process's whole output, which must be a single line."""
    out = (proc.stdout + proc.stderr).strip()
    assert "Traceback" not in out, out
    assert len(out.splitlines()) == 1, out
    return out


def params_file(tmp: Path, node: str, body: str, name: str = "params.yaml") -> Path:
    path = tmp / name
    path.write_text(f"{node}:\n  ros__parameters:\n" + "".join(
        f"    {line}\n" for line in body.splitlines()))
    return path


def test_every_console_script_runs_its_programs_main():
    """setup.py's console scripts are tools/entry.py's, one per program, each the
    main() of the module it names."""
    import importlib

    from whole_body_control.tools import entry

    pairs = re.findall(r'"(\w+) = whole_body_control\.tools\.entry:(\w+)"',
                       (REPO / "setup.py").read_text())
    assert len(pairs) == 16
    assert all(script == function for script, function in pairs)
    assert sorted(entry.SCRIPTS) == sorted(EXECUTABLES)
    for name, module in entry.SCRIPTS.items():
        assert callable(getattr(entry, name))
        assert callable(importlib.import_module(module).main), module


@pytest.mark.parametrize("delay", [0.15, 0.3, 0.6])
def test_ctrl_c_while_a_program_imports_ends_it_quietly(delay, ros_domain):
    """Issue 24 item 7: Ctrl-C in a node's first 0.3 s printed a 20-line traceback from the
    middle of an import.  Through the console scripts' entry, at any moment of the start: no
    traceback, exit code 0 (or the default SIGINT death before Python is up)."""
    code = ("import sys; from whole_body_control.tools.entry import controller; "
            "sys.exit(controller())")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, stdin=subprocess.DEVNULL)
    try:
        time.sleep(delay)
        proc.send_signal(signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            proc.kill()
    if ", in run" not in out and ", in on_sigint" not in out and (
            out.startswith("Fatal Python error: init_import_site")
            or out.rstrip().endswith("KeyboardInterrupt")):
        # Python's own start, before the entry's handler is in place: site and the venv's .pth
        # files (among them the ROS wheels' bootstrapper, which starts the interpreter a second
        # time), then the small modules on the way to the entry and the entry's own imports
        # (signal, importlib).  Out of the package's reach: 0.02-0.07 s here with a test suite
        # beside it, longer on a loaded machine.
        assert proc.returncode in (1, -signal.SIGINT), (proc.returncode, out)
        return
    assert "Traceback" not in out, out
    assert proc.returncode in (0, -signal.SIGINT), (proc.returncode, out)


def _children(pid: int) -> list[int]:
    """The processes ``pid`` started (Linux's /proc)."""
    found: list[int] = []
    for task in Path(f"/proc/{pid}/task").iterdir():
        found += [int(child) for child in (task / "children").read_text().split()]
    return found


@pytest.mark.parametrize("after", [0.0, 0.3])
def test_ctrl_c_at_a_terminal_while_the_planner_starts_ends_quietly(after, ros_domain):
    """A terminal's Ctrl-C goes to the whole process group.  Sent just after the controller's
    start lines, it reached the planning worker too, which was still importing and printed a
    traceback.  Now: no traceback, exit code 0, and the worker is gone with the node."""
    proc = subprocess.Popen(command("controller"), stdout=subprocess.PIPE,
                            stderr=subprocess.STDOUT, text=True, stdin=subprocess.DEVNULL,
                            start_new_session=True)  # a terminal's foreground group
    lines: list[str] = []
    try:
        assert proc.stdout is not None
        for line in proc.stdout:  # its start lines: the worker has just been started
            lines.append(line)
            if "waiting for" in line:
                break
        time.sleep(after)
        workers = _children(proc.pid)
        assert workers, "".join(lines)
        os.killpg(proc.pid, signal.SIGINT)
        out, _ = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
            proc.wait()
    out = "".join(lines) + out
    assert "Traceback" not in out, out
    assert proc.returncode == 0, (proc.returncode, out)
    wait_for(lambda: not any(Path(f"/proc/{w}").exists() for w in workers), 10.0,
             f"the planning worker to end with the node: {out}")


def test_ctrl_c_inside_a_c_extensions_initialisation_ends_quietly(monkeypatch):
    """rclpy's C library, interrupted while it initialises, raises ImportError "initialization
    failed" from the KeyboardInterrupt (a CI run met it at 0.15 s): that ends quietly too, and
    any other ImportError still says what is missing.  numpy's, interrupted, raises one that
    lost the KeyboardInterrupt: the entry's own SIGINT handler noted it, so that too ends
    quietly."""
    import whole_body_control.tools.entry as entry

    def interrupted(_name):
        try:
            raise KeyboardInterrupt
        except KeyboardInterrupt as exc:
            raise ImportError("initialization failed") from exc

    monkeypatch.setattr(entry.importlib, "import_module", interrupted)
    assert entry.controller() == 0

    def missing(_name):
        raise ImportError("No module named 'rclpy'")

    monkeypatch.setattr(entry.importlib, "import_module", missing)
    with pytest.raises(ImportError, match="rclpy"):
        entry.controller()

    def swallowed(_name):
        # numpy, interrupted while its C code imports datetime, raises an ImportError that
        # does not carry the KeyboardInterrupt (a loaded machine at 0.05 s).
        try:
            os.kill(os.getpid(), signal.SIGINT)
            time.sleep(1.0)
        except KeyboardInterrupt:
            pass
        raise ImportError('PyCapsule_Import could not import module "datetime"')

    monkeypatch.setattr(entry.importlib, "import_module", swallowed)
    before = signal.getsignal(signal.SIGINT)  # (SIG_IGN where the suite runs in the background)
    assert entry.controller() == 0
    assert signal.getsignal(signal.SIGINT) is before  # given back


def test_ctrl_c_while_a_class_binds_its_attributes_ends_quietly(monkeypatch, tmp_path):
    """A SIGINT that lands in a descriptor's ``__set_name__`` (scipy.spatial's dataclasses,
    a CI run at 0.6 s) comes out of the import, on Python 3.11, as RuntimeError "Error
    calling __set_name__" from the KeyboardInterrupt: quiet too.  A RuntimeError with no
    interrupt behind it is still raised."""
    import whole_body_control.tools.entry as entry

    (tmp_path / "wbc_interrupted_class.py").write_text(
        "import os, signal, time\n"
        "class Field:\n"
        "    def __set_name__(self, owner, name):\n"
        "        os.kill(os.getpid(), signal.SIGINT)\n"
        "        time.sleep(1.0)\n"
        "class MetricInfo:\n"
        "    types = Field()\n")
    (tmp_path / "wbc_broken_module.py").write_text("raise RuntimeError('broken')\n")
    monkeypatch.syspath_prepend(str(tmp_path))
    assert entry._entry("wbc_interrupted_class")() == 0
    with pytest.raises(RuntimeError, match="broken"):
        entry._entry("wbc_broken_module")()


# ----------------------------------------------------------------------------- --help (item 3)
@pytest.mark.parametrize("name", EXECUTABLES)
def test_help_prints_usage_and_starts_nothing(name, tmp_path, ros_domain):
    t0 = time.monotonic()
    proc = run(name, "--help", cwd=tmp_path, timeout=30)
    took = time.monotonic() - t0
    assert proc.returncode == 0, proc.stderr
    text = proc.stdout
    assert text.startswith("usage:"), text[:200]
    assert "example" in text.lower()
    if name in ("controller", "kinematic_robot", "mujoco_robot", "goal_publisher", "recorder",
                "visualizer"):
        assert "parameters" in text
        assert ("publishes" in text or "subscribes" in text)
        assert "read-only" in text
    else:
        assert "--" in text  # its options
    assert list(tmp_path.iterdir()) == []  # no bag folder, nothing written
    assert took < 30  # the 5 s is measured by the note's command, not asserted here
    assert run(name, "-h", cwd=tmp_path, timeout=30).stdout == text


def test_node_help_lists_every_declared_parameter_with_its_description():
    from whole_body_control.nodes import controller

    text = controller.SPEC.usage()
    for p in controller.PARAMETERS:
        assert f"  {p.name} = " in text
    assert "controller.kv = 2" in text
    assert "damping of the twist generator" in text
    assert "robot.base.wheel_radius = 0.036 [read-only]" in text
    assert "/**/controller:" in text  # the namespaced params-file form


def test_unexpected_argument_is_refused_before_ros_starts(tmp_path):
    proc = run("controller", "params.yaml", cwd=tmp_path)
    assert proc.returncode == 2
    assert "unexpected argument 'params.yaml'" in one_line(proc)


# ----------------------------------------------------------------------------- bad params (5)
@pytest.mark.parametrize(("node", "body", "expected"), [
    ("controller", "controller.kp_bar: 500.0",
     "controller.kp_bar: 500.0 is not allowed: must be > 0 and <= 100"),
    ("controller", "controller.law: banana",
     "controller.law: 'banana' is not allowed: one of nonlinear, linear"),
    ("controller", "stop.hold_ticks: [0]", "stop.hold_ticks: [0] is not allowed: must be >= 1"),
    ("controller", "stop.measure: [speed]", "entries are error or command"),
    ("controller", "controller.kv: fast", "controller.kv: 'fast' is not allowed: expected a "
                                          "number"),
    ("kinematic_robot", "initial_configuration: [0.0, 0.0]",
     "initial_configuration: [0.0, 0.0] is not allowed: needs 8 entries"),
    ("kinematic_robot", "dropout: 1.5", "dropout: 1.5 is not allowed: must be between 0 and 1"),
    ("recorder", "custom_data: [novalue]", "entries are KEY=VALUE"),
])
def test_a_bad_value_in_a_params_file_is_one_line_and_exit_2(node, body, expected, tmp_path,
                                                             ros_domain):
    f = params_file(tmp_path, node, body)
    proc = run(node, "--ros-args", "--params-file", str(f), cwd=tmp_path)
    assert proc.returncode == 2
    line = one_line(proc)
    assert line.startswith(f"{node}: "), line
    assert expected in line, line
    assert sorted(p.name for p in tmp_path.iterdir()) == ["params.yaml"]  # no bag, nothing


def test_an_unreadable_params_file_is_one_line_and_exit_2(tmp_path, ros_domain):
    proc = run("controller", "--ros-args", "--params-file", "missing.yaml", cwd=tmp_path)
    assert proc.returncode == 2
    assert one_line(proc) == ("controller: params file missing.yaml: cannot be read (No such "
                              "file or directory)")
    bad = tmp_path / "bad.yaml"
    bad.write_text("controller:\n  ros__parameters:\n    controller.kv: [1\n")
    proc = run("controller", "--ros-args", "--params-file", str(bad), cwd=tmp_path)
    assert proc.returncode == 2
    assert "not valid YAML at line 4" in one_line(proc)
    flat = tmp_path / "flat.yaml"
    flat.write_text("controller.kv: 1.0\n")  # a config file, not a params file
    proc = run("controller", "--ros-args", "--params-file", str(flat), cwd=tmp_path)
    assert proc.returncode == 2
    assert "has no 'ros__parameters:'" in one_line(proc)


def test_a_bad_command_line_parameter_is_one_line_and_exit_2(tmp_path, ros_domain):
    proc = run("goal_publisher", "--ros-args", "-p", "goal.position:=[1.0,0.5,0.3]",
               "-p", "goal.orientation:=[1.0,0.0,0.0,1.0]", cwd=tmp_path)
    assert proc.returncode == 2
    assert one_line(proc) == ("goal_publisher: goal.orientation: [1.0, 0.0, 0.0, 1.0] is not "
                              "allowed: must be a unit quaternion [w, x, y, z] (its norm is "
                              "1.414)")


def _controller(context_args: list[str]):
    """A controller in a private context started with ``context_args`` (ROS arguments)."""
    from whole_body_control.nodes.controller import ControllerNode

    context = rclpy.Context()
    rclpy.init(args=["controller", "--ros-args", *context_args], context=context)
    return ControllerNode(context=context), context


def test_a_slow_warm_up_says_what_it_is_doing(monkeypatch, capfd, ros_domain):
    """Issue 24 item 5: after an install the controller printed nothing for 47.6 s while
    numba compiled.  A warm-up longer than WARM_UP_NOTICE (2 s) says what it does, and when it
    is done.  A cold cache takes a minute; here the notice comes after 0.1 s and the warm-up is
    made 0.6 s slower (a sleep before the real one).  An immediate notice against a cached
    warm-up raced: loading the cache holds the GIL, and the notice's thread first ran after the
    warm-up had cancelled it (a CI run)."""
    from whole_body_control.nodes import controller as controller_module

    real_warm_up = controller_module.warm_up

    def slow_warm_up(*args, **kwargs):
        time.sleep(0.6)
        return real_warm_up(*args, **kwargs)

    monkeypatch.setattr(controller_module, "WARM_UP_NOTICE", 0.1)
    monkeypatch.setattr(controller_module, "warm_up", slow_warm_up)
    node, context = _controller([])
    node.destroy_node()
    rclpy.try_shutdown(context=context)
    err = capfd.readouterr().err
    assert "compiling the control kernels (the first start after an install" in err
    assert "control kernels ready after" in err


def test_integers_for_doubles_and_scalars_for_lists_are_accepted(tmp_path, ros_domain):
    f = params_file(tmp_path, "controller", "controller.kv: 1\nstop.threshold: 0.04\n"
                                            "timeouts.base_pose: 2")
    node, context = _controller(["--params-file", str(f)])
    try:
        assert node.config.kv == 1.0
        assert isinstance(node.config.kv, float)
        assert [c.threshold for c in node.goals.stops] == [0.04]
        assert node.inputs.timeouts["base_pose"] == 2.0
        assert node.get_parameter("stop.threshold").type_ == Parameter.Type.DOUBLE_ARRAY
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_misspelt_names_and_sections_that_miss_a_namespaced_node_are_named():
    declared = ["controller.kv", "controller.kp_bar", "stop.threshold"]
    sections = {"controller": {"controller.kvv": 1.0}}
    warnings = warnings_for("/robot1/controller", "controller", sections, declared,
                            ["controller.kvv", "use_sim_time"])
    assert warnings == [
        "params-file section 'controller' does not apply to /robot1/controller (namespace "
        "/robot1): key it '/**/controller' or '/robot1/controller'",
        "unknown parameter 'controller.kvv' ignored; did you mean 'controller.kv'?"]
    # rcl's matching rules: a bare name is the root namespace's node; ** any namespace.
    assert section_applies("controller", "/controller")
    assert not section_applies("controller", "/robot1/controller")
    assert section_applies("/**/controller", "/robot1/controller")
    assert section_applies("/**", "/a/b/controller")
    assert section_applies("/robot1/*", "/robot1/controller")
    assert not section_applies("/robot2/controller", "/robot1/controller")


# ----------------------------------------------------------------------------- namespaces (4)
def test_a_namespaced_goal_publisher_says_why_it_has_no_goal_and_publishes_none(
        processes, tmp_path):
    bare = params_file(tmp_path, "goal_publisher", "goal.position: [1.0, 0.5, 0.3]",
                       "bare.yaml")
    proc = processes.node("goal_publisher", "--params-file", str(bare), "-r", "__ns:=/robot1",
                          name="bare")
    seen: list[PoseStamped] = []
    with private_node("listener") as (node, executor):
        node.create_subscription(PoseStamped, "/robot1/goal_pose", seen.append, 10)
        wait_for(lambda: "no goal configured" in processes.log("bare"), 20, "the waiting line")
        log = processes.log("bare")
        assert ("params-file section 'goal_publisher' does not apply to /robot1/goal_publisher"
                in log)
        assert ("'/**/goal_publisher'" in log)
        deadline = time.monotonic() + 1.5  # it republishes at 10 Hz when it has a goal
        while time.monotonic() < deadline:
            executor.spin_once(timeout_sec=0.05)
        assert seen == []  # no invented goal: nothing for a robot to drive to
    assert processes.stop(proc) == 0

    keyed = tmp_path / "keyed.yaml"
    keyed.write_text(bare.read_text().replace("goal_publisher:", "/**/goal_publisher:"))
    processes.node("goal_publisher", "--params-file", str(keyed), "-r", "__ns:=/robot1",
                   name="keyed")
    with private_node("listener") as (node, executor):
        node.create_subscription(PoseStamped, "/robot1/goal_pose", seen.append, 10)
        wait_for(lambda: bool(seen), 20, "the goal on /robot1/goal_pose",
                 poll=lambda: executor.spin_once(timeout_sec=0.05))
    log = processes.log("keyed")
    assert "goal 1: position [1.000, 0.500, 0.300] m" in log
    assert "does not apply" not in log


def test_a_node_logs_its_effective_configuration_and_remapped_topics(processes, tmp_path):
    f = params_file(tmp_path, "/**/controller", "controller.law: linear\ncontroller.kvv: 1.0")
    processes.node("controller", "--params-file", str(f), "-r", "goal_pose:=/target",
                   "-r", "__ns:=/r1")
    wait_for(lambda: "law linear" in processes.log("controller"), 30, "the start lines")
    log = processes.log("controller")
    assert ("subscribes /r1/base_pose, /r1/goal_twist, /r1/joint_states, /r1/obstacles, "
            "/target") in log
    assert "unknown parameter 'controller.kvv' ignored; did you mean 'controller.kv'?" in log
    assert "law linear (linear_gain 0.5), reference planned" in log


# ----------------------------------------------------------------------------- runtime sets (2)
def test_runtime_parameter_changes_take_effect_or_are_refused_with_a_reason(ros_domain):
    node, context = _controller([])
    try:
        def set_(name, value):
            return node.set_parameters([Parameter(name, value=value)])[0]

        assert set_("stop.threshold", 0.04).successful  # a scalar for the list
        assert [c.threshold for c in node.goals.stops] == [0.04]
        assert set_("stop.hold_ticks", [7]).successful
        assert [c.hold_ticks for c in node.goals.stops] == [7]
        assert set_("timeouts.base_pose", 2).successful  # an integer for the double
        assert node.inputs.timeouts["base_pose"] == 2.0
        assert set_("goal_twist.window", 1.5).successful
        assert node.estimator.window == 1.5
        assert set_("latency_compensation", False).successful
        assert node.predictor is None
        refused = set_("stop.hold_ticks", [0])
        assert not refused.successful
        assert "must be >= 1" in refused.reason
        assert [c.hold_ticks for c in node.goals.stops] == [7]
        for name, value in (("frame_id", "map"), ("lockstep", True),
                            ("publish_cmd_vel", True), ("robot.base.wheel_radius", 0.05)):
            result = set_(name, value)
            assert not result.successful, name
            assert "read-only" in result.reason, name
        assert node.frame_id == "world"
        assert node.lockstep is False
        assert node.get_parameter("frame_id").value == "world"
        bad = set_("controller.kp_bar", 500.0)
        assert not bad.successful
        assert node.config.kp_bar == 4.0
    finally:
        node.destroy_node()
        rclpy.try_shutdown(context=context)


def test_param_reads_and_changes_a_running_nodes_parameter_without_the_ros2_cli(processes,
                                                                                 tmp_path):
    """Issue 24 item 7: the .venv has no ``ros2 param``; ``param`` does its get and set across
    processes, and a value the node refuses prints the node's own reason (exit 1)."""
    processes.node("controller", "-r", "__ns:=/r2")

    def param(*args: str, timeout: float = 60.0) -> subprocess.CompletedProcess:
        return run("param", *args, cwd=tmp_path, timeout=timeout + 30.0)

    done = param("set", "/r2/controller", "controller.kv", "2", "--timeout", "60")
    assert done.returncode == 0, done.stdout + done.stderr
    assert done.stdout.strip() == "/r2/controller: controller.kv = 2"
    assert param("get", "/r2/controller", "controller.kv").stdout.strip() == "2.0"
    refused = param("set", "/r2/controller", "controller.kv", "-1")
    assert refused.returncode == 1
    line = one_line(refused)
    assert line.startswith("param: /r2/controller refused controller.kv = -1: "), line
    assert "controller.kv" in line.split(": ", 2)[2], line  # the node's reason names it
    assert param("get", "/r2/controller", "controller.kv").stdout.strip() == "2.0"
    assert param("set", "/r2/controller", "controller.law", "linear").returncode == 0
    assert param("get", "/r2/controller", "controller.law").stdout.strip() == "linear"
    assert param("set", "/r2/controller", "stop.threshold", "[1, 0.5]").returncode == 0
    assert param("get", "/r2/controller", "stop.threshold").stdout.strip() == "[1.0, 0.5]"
    missing = param("get", "/r2/controller", "controller.kvv")
    assert missing.returncode == 1
    assert one_line(missing) == "param: /r2/controller has no parameter controller.kvv"
    nobody = param("get", "/nobody", "x", "--timeout", "1", timeout=1.0)
    assert nobody.returncode == 1
    assert one_line(nobody).startswith("param: no node /nobody answered within 1 s")
    bad = param("set", "/r2/controller", "controller.kv", "[1,")
    assert bad.returncode == 2
    assert "is not YAML" in one_line(bad)
    usage = param("set", "/r2/controller", "controller.kv")
    assert usage.returncode == 2
    assert "set needs a VALUE" in usage.stderr


def test_the_launch_file_starts_installed_executables_with_the_arguments_it_documents():
    """Issue 24 item 7: a launch file for users who have ``ros2 launch``.  ``launch`` is not
    installed here, so it is checked by parsing: its arguments and defaults are the ones its
    doc lists, it starts only executables setup.py installs, imports nothing but launch, and
    setup.py installs it where ``ros2 launch`` looks."""
    import ast

    path = REPO / "launch" / "whole_body_control.launch.py"
    tree = ast.parse(path.read_text())
    functions = {n.name for n in tree.body if isinstance(n, ast.FunctionDef)}
    assert "generate_launch_description" in functions
    calls = [n for n in ast.walk(tree) if isinstance(n, ast.Call) and isinstance(n.func, ast.Name)]
    declared = {c.args[0].value: next(k.value.value for k in c.keywords
                                      if k.arg == "default_value")
                for c in calls if c.func.id == "DeclareLaunchArgument"}
    assert declared == {"robot": "kinematic", "params_file": "", "goals_file": "",
                        "namespace": ""}
    doc = ast.get_docstring(tree) or ""
    for name in declared:
        assert f"\n  {name} " in doc, name
    robots = next(ast.literal_eval(n.value) for n in tree.body if isinstance(n, ast.Assign)
                  and any(isinstance(t, ast.Name) and t.id == "ROBOTS" for t in n.targets))
    assert set(robots) == {"kinematic", "mujoco", "none"}
    robot_doc = doc.split("\n  robot ")[1].split("\n  params_file ")[0]
    for robot in robots:
        assert f"{robot} (" in robot_doc, robot
    started = {k.value.value for c in calls if c.func.id == "Node" for k in c.keywords
               if k.arg == "executable" and isinstance(k.value, ast.Constant)}
    started |= {v for v in robots.values() if v}
    assert started == {"controller", "kinematic_robot", "mujoco_robot", "goal_publisher"}
    assert started <= set(EXECUTABLES)
    imported = {n.module for n in ast.walk(tree) if isinstance(n, ast.ImportFrom)}
    assert {m.split(".")[0] for m in imported} == {"launch", "launch_ros"}
    assert '("share/" + package_name + "/launch", glob("launch/*.launch.py"))' in (
        REPO / "setup.py").read_text()


def test_kinematic_robot_and_goal_publisher_runtime_parameters(ros_domain):
    from whole_body_control.model.dual_quaternion import translation
    from whole_body_control.nodes.goal_publisher import GoalPublisherNode
    from whole_body_control.nodes.kinematic_robot import KinematicRobotNode

    context = rclpy.Context()
    rclpy.init(context=context)
    robot = KinematicRobotNode(context=context)
    goals = GoalPublisherNode(context=context)
    try:
        ok = robot.set_parameters([Parameter("noise.position_std", value=0.01),
                                   Parameter("frame_id", value="map")])
        assert all(r.successful for r in ok)
        assert robot.p["noise.position_std"] == 0.01
        assert robot.p["frame_id"] == "map"
        for name, value in (("period", 0.02), ("lockstep", True), ("seed", 3)):
            result = robot.set_parameters([Parameter(name, value=value)])[0]
            assert not result.successful
            assert "read-only" in result.reason
        assert robot.period == 0.01
        assert not robot.set_parameters([Parameter("dropout", value=2.0)])[0].successful
        assert robot.p["dropout"] == 0.0

        assert goals.goals == []  # none configured: it waits
        assert goals.set_parameters([Parameter("goal.position", value=[0.8, -0.4, 0.3])]
                                    )[0].successful
        assert list(translation(goals.goals[0])) == pytest.approx([0.8, -0.4, 0.3])
        result = goals.set_parameters([Parameter("goal.orientation", value=[1.0, 1.0, 0.0,
                                                                           0.0])])[0]
        assert not result.successful
        assert "unit quaternion" in result.reason
    finally:
        robot.destroy_node()
        goals.destroy_node()
        rclpy.try_shutdown(context=context)


# ----------------------------------------------------------------------------- status (11)
def test_status_warns_while_inputs_are_rejected_during_a_run(ros_domain):
    node, context = _controller([])
    helper = rclpy.create_node("helper", context=context)
    executor = SingleThreadedExecutor(context=context)
    executor.add_node(node)
    executor.add_node(helper)
    levels: list[tuple[str, int]] = []
    from diagnostic_msgs.msg import DiagnosticArray

    helper.create_subscription(DiagnosticArray, "status", lambda m: levels.append(
        (m.status[0].message, m.status[0].level)), 10)
    base = helper.create_publisher(PoseStamped, "base_pose", 10)
    joints = helper.create_publisher(JointState, "joint_states", 10)
    goal = helper.create_publisher(PoseStamped, "goal_pose", 10)
    try:
        def feed(bad: bool = False) -> None:
            executor.spin_once(timeout_sec=0.01)
            now = helper.get_clock().now().to_msg()
            base.publish(base_pose_msg(np.zeros(3), now, "world"))
            joints.publish(joint_state_msg(ARM, np.array(Q_ARM), np.zeros(5), now))
            g = PoseStamped()
            g.header.stamp = now
            g.pose.position.x, g.pose.position.z = (float("nan") if bad else 0.6), 0.3
            g.pose.orientation.w = 1.0
            goal.publish(g)

        wait_for(lambda: node.mode == "moving", 20, "moving", poll=feed)
        levels.clear()
        wait_for(lambda: any(lv == DiagnosticStatus.WARN and m == "moving" for m, lv in levels),
                 10, "a WARN status while moving", poll=lambda: feed(bad=True))
        assert node.status.rejected["goal_pose"] >= 1
    finally:
        executor.shutdown()
        helper.destroy_node()
        node.destroy_node()
        rclpy.try_shutdown(context=context)


# ----------------------------------------------------------------------------- bags (1, 8, 9)
def _copy_bag(src: Path, dst: Path, custom: dict[str, str]) -> Path:
    """``src`` (a .mcap) re-written to the bag folder ``dst`` with ``custom`` as custom_data."""
    ts = get_typestore(Stores.ROS2_JAZZY)
    from rosbags.rosbag2 import Reader

    with Reader(src) as reader, Writer(dst, version=9,
                                       storage_plugin=StoragePlugin.MCAP) as writer:
        conns = {c.id: writer.add_connection(c.topic, c.msgtype, typestore=ts)
                 for c in reader.connections}
        for conn, t, raw in reader.messages():
            writer.write(conns[conn.id], t, raw)
        for key, value in custom.items():
            writer.set_custom_data(key, value)
    return dst


@pytest.mark.slow
def test_a_lone_mcap_file_verifies_and_reports_with_what_it_holds(tmp_path, capsys):
    from whole_body_control.nodes import replay
    from whole_body_control.tools import report

    mcap = BAGS / "nonlinear" / "nonlinear.mcap"
    assert read_metadata(mcap)["custom_data"]["run"] == "nonlinear"  # from the file itself
    assert replay.main([str(mcap), "--verify"]) == 0
    assert "ok" in capsys.readouterr().out
    files = [str(mcap), str(BAGS / "linear" / "linear.mcap")]
    assert report.main([*files, "--output", str(tmp_path / "r")]) == 0
    text = (tmp_path / "r" / "report.md").read_text()
    assert "| nonlinear |" in text
    assert "| linear |" in text
    assert "thesis effort" in text
    assert "(thesis Table 5.1: 0.5293)" in text
    assert "assuming" not in capsys.readouterr().err  # nothing was missing


def test_verify_refuses_bags_it_cannot_recompute_with_the_reason(tmp_path, capsys):
    from whole_body_control.nodes import replay

    mcap = BAGS / "nonlinear" / "nonlinear.mcap"
    custom = read_metadata(mcap)["custom_data"]
    realtime = _copy_bag(mcap, tmp_path / "realtime", {**custom, "clock": "realtime"})
    assert replay.main([str(realtime), "--verify"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "a real-time bag" in err
    assert "lockstep" in err
    bare = _copy_bag(mcap, tmp_path / "bare", {k: v for k, v in custom.items() if k != "gains"})
    assert replay.main([str(bare), "--verify"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "records no controller settings" in err
    changed = _copy_bag(mcap, tmp_path / "changed", {**custom, "settings_changed": "true"})
    assert replay.main([str(changed), "--verify"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1
    assert "settings changed during the run" in err


def test_replay_remaps_relative_names_and_follows_ros_remapping(processes, tmp_path):
    from whole_body_control.nodes.replay import published_name

    assert published_name("/base_pose", {"base_pose": "/zz/base_pose"}) == "/zz/base_pose"
    assert published_name("/r1/base_pose", {"base_pose": "/zz/p"}) == "/zz/p"
    assert published_name("/base_pose", {"/base_pose": "moved"}) == "moved"
    assert published_name("/joint_states", {"base_pose": "/zz/p"}) == "joint_states"
    bag = BAGS / "nonlinear"
    got: dict[str, int] = {"/zz/base_pose": 0, "/rp/joint_states": 0}
    with private_node("listener") as (node, executor):
        for topic, msgtype in (("/zz/base_pose", PoseStamped), ("/rp/joint_states", JointState)):
            node.create_subscription(msgtype, topic,
                                     lambda _m, t=topic: got.__setitem__(t, got[t] + 1), 100)
        processes.start("replay", [*command("replay"), str(bag), "--topics", "base_pose",
                                   "joint_states", "--rate", "20", "--wait-for-subscribers",
                                   "1", "--remap", "base_pose:=/zz/base_pose", "--ros-args",
                                   "-r", "__ns:=/rp"])
        wait_for(lambda: got["/zz/base_pose"] > 10 and got["/rp/joint_states"] > 10, 30,
                 "the remapped and the namespaced topic",
                 poll=lambda: executor.spin_once(timeout_sec=0.05))


# ----------------------------------------------------------------------------- scenarios (6)
SCENARIO = """\
name: careless
start: [0.0, 0.0, 0.0, 0.0, 0.1, -1.5, -1.3, 1.3]
phases:
  - goal: {configuration: GOAL}
    stop: STOP
    max_time: 1.0
runs:
  - name: a
"""
GOAL = "[0.9, 0.6, 0.5, 0.2, 0.3, -1.7, -1.1, 1.0]"


@pytest.mark.parametrize(("goal", "stop", "expected"), [
    (GOAL, "{treshold: 0.01}", "phases[0].stop: unknown key 'treshold' (did you mean "
                               "'threshold'?); allowed: threshold, hold_ticks, measure"),
    ("[0.9, 0.6, 0.5]", "{threshold: 0.01}", "phases[0].goal.configuration: [0.9, 0.6, 0.5] "
                                             "is not allowed: needs 8 numbers"),
    (GOAL, "{threshold: 0.01, hold_ticks: 0.5}", "hold_ticks must be a whole number >= 1"),
])
@pytest.mark.parametrize("tool", ["simulate", "experiment"])
def test_scenario_errors_are_one_line_and_exit_2_in_every_tool(tool, goal, stop, expected,
                                                               tmp_path, capsys):
    from whole_body_control.tools import experiment, simulate

    path = tmp_path / "careless.yaml"
    path.write_text(SCENARIO.replace("GOAL", goal).replace("STOP", stop))
    main = simulate.main if tool == "simulate" else experiment.main
    args = [str(path)] + (["--output", str(tmp_path / "out")] if tool == "experiment" else [])
    assert main(args) == 2
    err = capsys.readouterr().err.strip()
    assert err == f"{tool}: careless.yaml: {expected}" or (
        err.startswith(f"{tool}: careless.yaml: ") and expected in err), err
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize(("change", "expected"), [
    (("runs:", "controler: {kv: 4.0}\nruns:"),
     "unknown key 'controler' (did you mean 'controller'?); allowed: name, description"),
    (("    max_time: 1.0", "    max_tme: 1.0"),
     "phases[0]: unknown key 'max_tme' (did you mean 'max_time'?)"),
    (("  - goal:", "  - lable: x\n    goal:"),
     "phases[0]: unknown key 'lable' (did you mean 'label'?)"),
    (("  - name: a", "  - name: a\n    contoller: {kv: 1.0}"),
     "runs[0]: unknown key 'contoller' (did you mean 'controller'?)"),
])
def test_a_misspelt_scenario_key_is_refused_not_ignored(change, expected, tmp_path, capsys):
    """Issue 24 item 4: a top-level ``controler:`` ran with other numbers and exit 0; phase
    keys ``max_tme:``, ``lable:`` too.  Now each is named, with the key meant."""
    from whole_body_control.tools import simulate

    path = tmp_path / "careless.yaml"
    path.write_text(SCENARIO.replace("GOAL", GOAL).replace("STOP", "{threshold: 0.01}")
                    .replace(*change))
    assert simulate.main([str(path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert expected in err, err


def test_a_scenarios_robot_file_is_found_next_to_it_first(tmp_path):
    from whole_body_control.sim.scenarios import load_scenario

    robot = (REPO / "config" / "robot.yaml").read_text().replace(
        "wheel_radius: 0.036", "wheel_radius: 0.05")
    (tmp_path / "robot.yaml").write_text(robot)  # the package has a robot.yaml too
    path = tmp_path / "s.yaml"
    path.write_text(SCENARIO.replace("GOAL", GOAL).replace("STOP", "{threshold: 0.01}")
                    .replace("name: careless", "name: s\nrobot: robot.yaml"))
    assert load_scenario(path).robot.base.wheel_radius == 0.05
    (tmp_path / "robot.yaml").unlink()
    assert load_scenario(path).robot.base.wheel_radius == 0.036  # then the package's


# ----------------------------------------------------------------------------- signals (10)
def test_sigterm_stops_an_experiment_as_cleanly_as_sigint(tmp_path, ros_domain):
    proc = subprocess.Popen([*command("experiment"), "thesis_comparison.yaml", "--output",
                             str(tmp_path / "out")], cwd=tmp_path, stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True, start_new_session=True)
    try:
        bag = tmp_path / "out" / "thesis_comparison" / "nonlinear"
        wait_for(lambda: (bag / "nonlinear.mcap").exists() or proc.poll() is not None, 60,
                 "the first run's recording")
        time.sleep(1.0)
        nodes = subprocess.run(["pgrep", "-P", str(proc.pid)], capture_output=True,
                               text=True).stdout.split()
        assert len(nodes) == 4  # recorder, controller, goal_publisher, kinematic_robot
        proc.send_signal(signal.SIGTERM)
        _out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 128 + signal.SIGTERM
    assert "Traceback" not in err
    assert "ExternalShutdownException" not in err
    assert err.strip().splitlines()[-1] == ("experiment: interrupted (SIGTERM); every node was "
                                            "stopped")
    assert (bag / "metadata.yaml").exists()  # the recorder closed its bag
    assert [n for n in nodes if Path(f"/proc/{n}").exists()] == []  # no node outlived it


def test_nodes_of_a_killed_parent_are_stopped(tmp_path, ros_domain):
    """SIGKILL cannot be handled: the kernel's parent-death signal stops the children."""
    script = tmp_path / "parent.py"
    script.write_text(
        "import subprocess, sys, time\n"
        "from whole_body_control.tools.children import popen\n"
        "p = popen([sys.executable, '-m', 'whole_body_control.nodes.kinematic_robot'],"
        " stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)\n"
        "print(p.pid, flush=True)\n"
        "time.sleep(600)\n")
    parent = subprocess.Popen([sys.executable, str(script)], stdout=subprocess.PIPE, text=True)
    child = int(parent.stdout.readline())
    time.sleep(2.0)
    parent.kill()
    parent.wait()
    parent.stdout.close()
    wait_for(lambda: not Path(f"/proc/{child}").exists() or
             Path(f"/proc/{child}/stat").read_text().split()[2] == "Z", 20,
             "the child to stop after its parent was killed")


# ----------------------------------------------------------------------------- progress (15)
def test_experiment_shows_progress_on_a_terminal(tmp_path, ros_domain):
    leader, follower = pty.openpty()
    proc = subprocess.Popen([*command("experiment"), "thesis_comparison.yaml", "--runs",
                             "linear", "--max-time", "4", "--no-report", "--output",
                             str(tmp_path / "out")], cwd=tmp_path, stdout=subprocess.DEVNULL,
                            stderr=follower, stdin=subprocess.DEVNULL)
    os.close(follower)
    seen = b""
    try:
        while True:
            ready, _, _ = select.select([leader], [], [], 120)
            if not ready:
                break
            try:
                chunk = os.read(leader, 4096)
            except OSError:  # the child closed the terminal
                break
            if not chunk:
                break
            seen += chunk
    finally:
        proc.wait(timeout=120)
        os.close(leader)
    text = seen.decode(errors="replace")
    assert proc.returncode == 0, text
    assert "thesis_comparison/linear" in text
    assert "tick" in text
    assert "error" in text
    assert "it/s" in text or "tick/s" in text  # the rate


# ----------------------------------------------------------------------------- tables (13)
def test_the_console_table_puts_comparable_figures_side_by_side(capsys):
    from whole_body_control.tools import simulate

    assert simulate.main(["thesis_comparison.yaml"]) == 0
    out = capsys.readouterr().out
    head = next(line for line in out.splitlines() if line.startswith("| run |"))
    cols = [c.strip() for c in head.strip("|").split("|")]
    assert cols[1:5] == ["ticks to 0.04", "thesis ticks", "ticks to stop (0.0001)",
                         "ticks run"]
    assert cols[cols.index("effort") + 1] == "thesis effort"
    row = next(line for line in out.splitlines() if line.startswith("| nonlinear |"))
    cells = [c.strip() for c in row.strip("|").split("|")]
    assert cells[2] == "650"  # the thesis's figure beside ticks to 0.04
    assert int(cells[3]) + 50 == int(cells[4])  # to the threshold, then held 50 ticks
    assert "ticks to 0.04: first tick from which" in out
    assert "overshoot:" in out


def test_every_metric_is_documented():
    from whole_body_control.sim.scenarios import load_scenario, run_scenario

    result = run_scenario(load_scenario("pick_and_place.yaml"))[0]
    doc = (REPO / "docs" / "results.md").read_text()
    metrics_section = doc[doc.index("## Metrics"):]
    for key in result.metrics:
        key = "phase<i>_converged_tick" if key.startswith("phase") else key
        assert f"`{key}`" in metrics_section, key


# ----------------------------------------------------------------------------- docs (16)
def test_files_the_config_and_docs_cite_exist():
    """Every relative link of the README and docs/ opens; config/ cites nothing missing."""
    import re

    for md in [REPO / "README.md", *sorted((REPO / "docs").glob("*.md"))]:
        for target in re.findall(r"\]\(([^)#\s]+)(?:#[^)]*)?\)", md.read_text()):
            if "://" not in target:
                assert (md.parent / target).exists(), f"{md.name} links to missing {target}"
    for cfg in (REPO / "config").rglob("*.yaml"):
        for name in re.findall(r"\b([\w/]+\.(?:md|yaml|csv))\b", cfg.read_text()):
            if "/" in name or name.endswith(".md"):
                assert (REPO / name).exists() or (REPO / "config" / name).exists() or \
                    (REPO / "docs" / name).exists(), f"{cfg.name} cites missing {name}"


def test_param_validation_messages_name_value_and_allowed():
    p = Param("rate", 10.0, "Hz", low=0.001, high=1000.0)
    with pytest.raises(ValueError, match=r"^rate: 0\.0 is not allowed: must be between "
                                         r"0\.001 and 1000$"):
        p.validate(0)
    assert p.validate(5) == 5.0
    lst = Param("stop.threshold", [1e-4], "")
    assert lst.validate(0.04) == [0.04]
    with pytest.raises(ValueError, match="expected a list of numbers"):
        lst.validate(["a"])


def test_the_suite_keeps_the_working_tree_clean_after_help(tmp_path):
    """--help writes nothing (item 3: git status clean after every --help)."""
    before = subprocess.run(["git", "status", "--porcelain"], cwd=REPO, capture_output=True,
                            text=True).stdout
    for name in ("recorder", "controller"):
        assert run(name, "--help", cwd=REPO).returncode == 0
    after = subprocess.run(["git", "status", "--porcelain"], cwd=REPO, capture_output=True,
                           text=True).stdout
    assert after == before


def test_a_moving_goals_table_says_there_is_no_stop_not_nan(capsys):
    """Issue 24 item 7: a moving goal has no stop criterion; its table showed ``nan``."""
    from whole_body_control.tools import simulate

    assert simulate.main(["moving_goal.yaml"]) == 0
    out = capsys.readouterr().out
    assert "nan" not in out.lower()
    head = next(line for line in out.splitlines() if line.startswith("| run |"))
    row = next(line for line in out.splitlines() if line.startswith("| nonlinear_line |"))
    cells = dict(zip((c.strip() for c in head.strip("|").split("|")),
                     (c.strip() for c in row.strip("|").split("|")), strict=True))
    assert cells["ticks to stop"] == "—"
    assert cells["ticks run"] == "3000"
    assert "— : no stop criterion (a moving goal)" in out


def test_a_progress_bar_shows_no_time_left_until_its_rate_means_something():
    """Issue 24 item 7: the first estimate read ``<15:57:04`` for a run of a minute (the rate of
    the start, while nodes came up).  The time left shows once 2 % of the work is done and 3 s
    have passed, then it is the work left at the rate so far."""
    import io

    from whole_body_control.tools.progress import Bar

    progress = Bar(total=1000, file=io.StringIO(), desc="run", unit="tick")
    progress.update(1)
    assert "[00:00<?, " in str(progress)
    progress.start_t -= 10.0  # 10 s later, 10 of 1000: still too early
    progress.update(9)
    assert "<?, " in str(progress)
    progress.update(490)  # half done in 10 s: 10 s left
    assert "[00:10<00:10, " in str(progress)
    progress.close()


def test_simulate_says_a_goal_is_out_of_reach_and_a_run_is_stuck(tmp_path):
    """Issue 24 item 1, scenario runs: a goal 10 m up ran to its nearest pose and `simulate`
    reported it converged (final 9.6e-4, the error to that pose) without a word.  Now a line says
    the goal is out of reach and by how much, and `--json` has it (``phase0_unreachable``); the
    thesis's original clamping, which stalls on the way back to the start (thesis 5.2.3.1,
    thesis_clamping.yaml), is reported stuck."""
    (tmp_path / "far.yaml").write_text(f"""
name: far
robot: {REPO / "config" / "robot.yaml"}
start: [0.0, 0.0, 0.0, 0.0, 0.3, -1.2, -1.0, 1.0]
phases:
  - label: ten metres up
    goal: {{position: [1.0, 0.5, 10.0], orientation: [1.0, 0.0, 0.0, 0.0]}}
    stop: {{threshold: 1.0e-3, hold_ticks: 50}}
    max_time: 20.0
runs:
  - {{name: nonlinear, controller: {{law: nonlinear}}}}
""")
    proc = run("simulate", "far.yaml", "thesis_clamping.yaml", "--json", "m.json",
               cwd=tmp_path, timeout=600)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    far = [line for line in lines if "out of reach" in line]
    assert len(far) == 1, lines
    assert far[0].startswith("nonlinear, ten metres up: "), far
    miss = float(re.search(r"misses it by ([0-9.e+-]+)", far[0]).group(1))
    # ||vec8(1 - x~)|| of a pure translation t is |t| / 2: the tool rises well under a metre,
    # so the nearest pose misses a goal 10 m up by about 5
    assert 4.5 < miss < 5.5, far
    metrics = json.loads((tmp_path / "m.json").read_text())
    assert abs(metrics["far"]["nonlinear"]["phase0_unreachable"] - miss) < 5e-3 * miss
    stuck = [line for line in lines if "stuck" in line]
    assert stuck == [line for line in stuck if line.startswith("original, back to start: ")]
    assert len(stuck) == 1, lines
    assert "phase1_stuck_at" in metrics["thesis_clamping"]["original"]
    assert not any("stuck" in key for key in metrics["thesis_clamping"]["modified"])
