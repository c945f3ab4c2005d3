"""``study`` and ``tune`` (issue 15): many closed-loop runs, the same on a cluster as at home,
tables and pictures, and gains found for a target."""

from __future__ import annotations

import csv
import math
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest
from ros_harness import wait_for

from whole_body_control.config import load_controller_config, load_robot_config
from whole_body_control.sim.scenarios import load_scenario
from whole_body_control.tools import study, tune
from whole_body_control.tools.study import (
    Cell,
    cases_for,
    fixed_goal_sets,
    grid_cells,
    run_case,
    run_cases,
    summarize,
)


def small_cases(count=3, kinds=("any-heading",), laws=("nonlinear", "linear"), **options):
    robot = load_robot_config()
    goals = fixed_goal_sets(kinds, count, 7, robot)
    return cases_for(goals, grid_cells(laws, {}), load_controller_config(), robot,
                     max_time=options.pop("max_time", 20.0), **options)


def test_cells_cross_laws_and_grid_values():
    cells = grid_cells(["nonlinear", "linear"], {"kv": [1.0, 2.0], "kp_bar": [4.0]})
    assert [c.name for c in cells] == [
        "law=nonlinear kv=1 kp_bar=4", "law=nonlinear kv=2 kp_bar=4",
        "law=linear kv=1 kp_bar=4", "law=linear kv=2 kp_bar=4"]
    assert Cell(()).name == "default"


def test_a_pool_gives_the_runs_one_process_gives(tmp_path):
    cases = small_cases()
    assert len(cases) == 6
    # Identical, NaN where a figure does not apply (assert_equal counts NaN equal).
    np.testing.assert_equal(run_cases(cases, workers=2), [run_case(c) for c in cases])


@pytest.mark.slow
def test_a_dask_cluster_gives_the_local_pools_results():
    import distributed
    cases = small_cases(count=2, kinds=("ahead", "behind"))
    local = run_cases(cases, workers=2)
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1, processes=False,
                                  protocol="tcp://", host="127.0.0.1",
                                  dashboard_address=None) as cluster:
        assert cluster.scheduler_address.startswith("tcp://127.0.0.1:")
        done = []
        remote = run_cases(cases, scheduler=cluster.scheduler_address, progress=done.append)
    np.testing.assert_equal(remote, local)
    assert done[-1] == len(cases)


def test_the_summary_counts_misses_and_takes_medians_over_the_reached():
    cases = small_cases(count=4, laws=("nonlinear",))
    results = [{"reached": 1.0, "time": t, "effort": e, "peak_command": p,
                "peak_acceleration": a} for t, e, p, a in
               ((2.0, 1.0, 3.0, 5.0), (4.0, 3.0, 1.0, 2.0), (6.0, 2.0, 2.0, 1.0),
                (math.nan, 9.0, 9.0, 9.0))]
    results[3]["reached"] = 0.0
    (row,) = summarize(cases, results)
    assert row["goals"] == 4
    assert row["reached"] == 0.75
    assert row["median_time"] == 4.0
    assert row["worst_time"] == math.inf  # a goal was missed
    assert row["median_effort"] == 2.5
    assert row["peak_command"] == 9.0
    assert row["peak_acceleration"] == 9.0  # the default law limits accelerations


def test_study_writes_tables_maps_and_heat_maps(tmp_path, capsys):
    out = tmp_path / "s"
    assert study.main(["--goals", "ahead", "--count", "2", "--grid", "kv=1,2", "kp_bar=2,4",
                       "--set", "reference=direct", "limit_acceleration=false",
                       "--max-time", "20", "--workers", "2", "--output", str(out)]) == 0
    text = (out / "study.md").read_text()
    assert text.count("| kv=") == 4
    with (out / "study.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [r["cell"] for r in rows] == ["kv=1 kp_bar=2", "kv=1 kp_bar=4", "kv=2 kp_bar=2",
                                         "kv=2 kp_bar=4"]
    assert all(r["goals"] == "2" for r in rows)
    # Without the acceleration limit the peak acceleration is not reported.
    assert all(r["peak_acceleration"] == "nan" for r in rows)
    # A cell's figures are those of its runs made one by one.
    robot = load_robot_config()
    base = load_controller_config().replace(reference="direct", limit_acceleration=False,
                                            kv=2.0, kp_bar=4.0)
    runs = [run_case(c) for c in cases_for(fixed_goal_sets(["ahead"], 2, 2026, robot),
                                           [Cell(())], base, robot, max_time=20.0)]
    row = next(r for r in rows if r["cell"] == "kv=2 kp_bar=4")
    assert float(row["reached"]) == np.mean([r["reached"] for r in runs])
    assert float(row["median_effort"]) == pytest.approx(np.median([r["effort"] for r in runs]))
    times = [r["time"] for r in runs if r["reached"]]
    if times:
        assert float(row["median_time"]) == pytest.approx(np.median(times))
    for png in ("convergence_map.png", "gains_heatmap.png"):
        assert (out / png).stat().st_size > 10_000
    assert "study.md" in capsys.readouterr().out


def test_study_of_a_described_robot_starts_mid_range(tmp_path):
    """``--robot``: the TIAGo-like URDF robot, from the base at the origin and its joints
    mid-range; its goals are its own (11 coordinates), and it reaches them."""
    from whole_body_control.config import default_config_dir

    out = tmp_path / "s"
    robot_file = default_config_dir() / "robots" / "tiago_like.yaml"
    assert study.main(["--robot", str(robot_file), "--goals", "ahead", "--count", "2",
                       "--law", "linear", "--workers", "1", "--output", str(out)]) == 0
    with (out / "study.csv").open() as f:
        rows = list(csv.DictReader(f))
    assert [(r["cell"], r["goals"], r["reached"]) for r in rows] == [("law=linear", "2", "1.0")]
    from whole_body_control.model.whole_body import WholeBody
    from whole_body_control.sim.scenarios import rest_configuration

    # The middle of the URDF's ranges: torso 0..0.35 m, arm_1 0.07..2.68 rad, ...
    np.testing.assert_allclose(
        rest_configuration(WholeBody(load_robot_config(robot_file))),
        [0.0, 0.0, 0.0, 0.175, 1.375, -0.24, -0.98, -0.985, 0.0, 0.0, 0.0], atol=1e-15)


@pytest.mark.parametrize(("argv", "message"), [
    (["--grid", "kd=1,2"], "expected NAME=V1,V2"),
    (["--grid", "kv=fast"], "kv: 'fast' is not a float"),
    (["--grid", "kv=-1"], "controller.kv must be > 0"),
    (["--count", "0"], "--count must be >= 1"),
    (["--goals-file", "/nonexistent/goals.yaml"], "cannot be read"),
    (["--robot", "/nonexistent/robot.yaml"], "robot.yaml"),
])
def test_bad_study_input_is_one_line_and_exit_2(argv, message, capsys, tmp_path):
    assert study.main([*argv, "--output", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert message in err


def test_an_unreachable_scheduler_is_one_line_and_exit_2(capsys, tmp_path):
    assert study.main(["--goals", "ahead", "--count", "1", "--scheduler", "tcp://127.0.0.1:9",
                       "--output", str(tmp_path)]) == 2
    err = capsys.readouterr().err
    assert err.startswith("study: cannot reach the Dask scheduler at tcp://127.0.0.1:9")
    assert err.count("\n") == 1


@pytest.mark.slow
def test_tune_match_linear_gives_the_linear_laws_convergence_within_5_percent():
    """The thesis's 5.2.2 comparison goal: nonlinear gains tuned to the linear law's time to
    1e-4, checked by running both anew (not from tune's own bookkeeping)."""
    scenario = load_scenario("thesis_comparison.yaml")
    stop = scenario.phases[0].stop
    base = scenario.runs[0].controller
    goals = [("cmp", {"goal": tuple(float(v) for v in scenario.phases[0].goal)})]
    cases = cases_for(goals, [Cell(())], base, scenario.robot,
                      start=tuple(float(v) for v in scenario.start),
                      threshold=stop.threshold, hold_ticks=stop.hold_ticks)
    result = tune.tune(cases, law="nonlinear", match="linear", workers=1)
    assert set(result.settings) == {"kv", "kp_bar"}
    # The damping ratio of the thesis's gains is kept.
    zeta = base.kv / math.sqrt(base.kp_bar)
    assert result.settings["kv"] == pytest.approx(zeta * math.sqrt(result.settings["kp_bar"]))
    (case,) = cases
    linear = run_case(study.replace_cell(case, law="linear"))
    tuned = run_case(study.replace_cell(case, law="nonlinear", **result.settings))
    assert linear["reached"] == tuned["reached"] == 1.0
    assert abs(tuned["time"] - linear["time"]) <= 0.05 * linear["time"]
    assert tuned["effort"] == pytest.approx(result.effort)
    snippet = tune.snippet(result, "a test", tune.tuned_under(base, result.settings))
    assert "      law: nonlinear" in snippet
    assert f"      kp_bar: {result.settings['kp_bar']:.6g}" in snippet
    # Issue 24 item 7: the scenario's settings the gains were tuned under come with them, read
    # as the controller node reads a params file.
    import yaml

    from whole_body_control.config import controller_config_from_flat, flatten

    tree = yaml.safe_load(snippet)["controller"]["ros__parameters"]
    got = controller_config_from_flat(flatten(tree))
    assert base.reference == "direct"
    assert got.reference == "direct"
    assert got.limit_acceleration == base.limit_acceleration
    assert (got.kv, got.kp_bar) == pytest.approx((result.settings["kv"],
                                                  result.settings["kp_bar"]), rel=1e-5)


def test_tune_says_when_no_gain_meets_the_target(capsys):
    assert tune.main(["--time", "0.01", "--goals", "ahead", "--count", "1",
                      "--max-time", "5", "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("tune: no nonlinear gain between")
    assert err.count("\n") == 1


def test_moving_goals_are_judged_by_their_tracking_error():
    robot = load_robot_config()
    goals = fixed_goal_sets(["moving"], 2, 3, robot)
    assert all(g["goal"] is None and g["motion"][0] in ("line", "circle") for _, g in goals)
    cases = cases_for(goals, [Cell(())], load_controller_config(), robot)
    for case in cases:
        r = run_case(case)
        assert r["reached"] == float(r["max_error_after_15s"] < case.threshold)
        assert np.isnan(r["time"])


def test_a_compiled_case_summarises_as_the_single_run_runner_does():
    """study's run_case (compiled) and run_case_stepwise (run_closed_loop + metrics) give the
    same summary, key for key, for fixed and moving goals."""
    robot = load_robot_config()
    goals = fixed_goal_sets(["behind", "moving"], 1, 5, robot)
    cases = cases_for(goals, grid_cells(["nonlinear", "linear"], {}), load_controller_config(),
                      robot, max_time=20.0)
    for case in cases:
        compiled, stepwise = run_case(case), study.run_case_stepwise(case)
        assert compiled.keys() == stepwise.keys()
        for key, value in stepwise.items():
            assert compiled[key] == pytest.approx(value, rel=1e-12, abs=1e-15, nan_ok=True), \
                (case.group, dict(case.cell), key)
    assert {c.group for c in cases} == {"behind", "moving"}


def _children(pid: int) -> list[int]:
    out = []
    for stat in Path("/proc").glob("[0-9]*/stat"):
        try:
            fields = stat.read_text().rsplit(")", 1)[1].split()
        except OSError:
            continue
        if int(fields[1]) == pid:
            out.append(int(stat.parent.name))
    return out


def _gone(pid: int) -> bool:
    try:
        return Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0] == "Z"
    except OSError:
        return True


def test_the_workers_of_a_killed_study_stop_with_it(tmp_path):
    """SIGKILL cannot be handled: the pool's workers get the kernel's parent-death signal and
    stop at once, not after their current run (here up to 60 s of regulation each)."""
    study_proc = subprocess.Popen(
        [sys.executable, "-m", "whole_body_control.tools.study", "--goals", "behind",
         "--count", "40", "--set", "reference=direct", "--workers", "2",
         "--output", str(tmp_path)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    try:
        wait_for(lambda: len(_children(study_proc.pid)) >= 2, 60, "the study's two workers",
                 poll=lambda: time.sleep(0.1))
        time.sleep(1.0)  # the workers are inside their first runs
        workers = _children(study_proc.pid)
    finally:
        study_proc.kill()
        study_proc.wait()
    wait_for(lambda: all(_gone(p) for p in workers), 5, "the workers to stop with the study",
             poll=lambda: time.sleep(0.05))


def test_a_grid_of_parameters_one_law_ignores_says_so(capsys):
    """Issue 24 item 7: ``--law nonlinear linear --grid kv=1,2 kp_bar=1,4`` printed four
    identical linear rows without saying kv and kp_bar do not apply to it."""
    args = study._parser().parse_args(["--law", "nonlinear", "linear", "--grid", "kv=1,2",
                                       "kp_bar=1,4", "--goals", "ahead", "--count", "1"])
    study.build_cases(args)
    err = capsys.readouterr().err
    assert ("study: kv, kp_bar do not apply to the linear law: its cells differ only in the "
            "other parameters") in err
    assert "nonlinear law" not in err
    assert study.law_notes(["nonlinear"], ["linear_gain", "damping"]) == [
        "linear_gain does not apply to the nonlinear law: its cells differ only in the other "
        "parameters"]
