"""Adjacent-configuration planning through the Python API, every edge of
the plan re-checked with the robot's own dynamics and kinematics."""

import numpy as np
import pytest

import adjconf
from adjconf import errors
from conftest import SCENARIOS


@pytest.fixture(scope="module")
def free_scenario():
    return adjconf.Scenario.load(str(SCENARIOS / "puma560_free.toml"))


@pytest.fixture(scope="module")
def free_plan(free_scenario):
    return free_scenario.plan()


def cubic(q0, q1, t, s):
    d = q1 - q0
    return q0 + d * (3 * s**2 - 2 * s**3), d * (6 * s - 6 * s**2) / t, d * (6 - 12 * s) / t**2


def test_report_has_the_table_2_fields(free_plan):
    r = free_plan.report
    for key in ("attempts", "converged", "convergence_percent", "mean_motion_time", "mean_solve_seconds",
                "nodes_configured", "goal_reached", "connections", "planning_seconds", "path_time"):
        assert key in r
    assert r["goal_reached"]
    assert r["converged"] == r["attempts"], r["failures"]
    assert r["nodes_configured"] == 80
    assert r["path_time"] == pytest.approx(free_plan.path_edge_times.sum())


def test_every_edge_reaches_its_node_within_the_torque_limits(free_scenario, free_plan):
    robot = free_scenario.robot
    numbers = list(free_plan.node_numbers)
    configs = free_plan.configurations
    grid = free_plan.grid_points
    wrist_link, wrist_at = robot.points["wrist"]
    s = np.linspace(0, 1, 21)[:, None]
    for a, b, t, kind in free_plan.edges:
        qa, qb = configs[numbers.index(a)], configs[numbers.index(b)]
        if kind == "attempt":
            np.testing.assert_allclose(robot.point(wrist_link, wrist_at, qb), grid[b], atol=1e-6)
        q, qd, qdd = cubic(qa, qb, t, s)
        ratio = np.max(np.abs(robot.rnea(q, qd, qdd)) / robot.torque_limits[:, 1])
        assert ratio <= 1 + 1e-9 and ratio > 1 - 1e-6


def test_trajectory_and_path(free_scenario, free_plan):
    traj = free_plan.trajectory(0.01)
    n = free_scenario.robot.dof
    assert traj["q"].shape[1] == n and traj["tau"].shape == traj["q"].shape
    np.testing.assert_allclose(traj["q"][0], free_plan.path_configurations[0])
    np.testing.assert_allclose(traj["q"][-1], free_plan.path_configurations[-1])
    assert traj["t"][-1] == pytest.approx(free_plan.report["path_time"])
    np.testing.assert_allclose(free_scenario.robot.rnea(traj["q"], traj["qd"], traj["qdd"]), traj["tau"], atol=1e-9)
    assert free_plan.path[0] == 0 and free_plan.path[-1] == len(free_plan.grid_points) - 1


def test_smoothed_trajectory_is_the_clamped_spline_through_the_path(free_scenario, free_plan):
    from scipy.interpolate import CubicSpline

    r = free_plan.report
    assert r["smoothing_used"] and r["smoothing_status"] == "used"
    assert free_plan.smoothing["used"] and free_plan.smoothing["candidate_time"] == r["smoothed_path_time"]
    assert r["smoothed_path_time"] < r["path_time"]
    robot = free_scenario.robot
    configs = free_plan.path_configurations
    knots = free_plan.smoothed_knot_times
    assert knots.shape == (len(configs),) and knots[0] == 0
    traj = free_plan.trajectory(0.002, smoothed=True)
    assert traj["t"][-1] == pytest.approx(r["smoothed_path_time"])
    # scipy's clamped cubic spline through the same knots is the same curve.
    oracle = CubicSpline(knots, configs, bc_type="clamped")
    np.testing.assert_allclose(traj["q"], oracle(traj["t"]), atol=1e-9)
    np.testing.assert_allclose(traj["qd"], oracle(traj["t"], 1), atol=1e-7)
    np.testing.assert_allclose(traj["qdd"], oracle(traj["t"], 2), atol=1e-5)
    # Samples every dt exactly (the knots are not samples: the oracle through
    # them is the check that the curve passes them), ends at the last knot,
    # rests at both ends.
    np.testing.assert_array_equal(traj["t"][:-1], 0.002 * np.arange(len(traj["t"]) - 1))
    assert traj["t"][-1] == knots[-1]
    np.testing.assert_allclose(traj["q"][[0, -1]], configs[[0, -1]], atol=1e-12)
    np.testing.assert_allclose(traj["qd"][[0, -1]], 0, atol=1e-12)
    # Torques by the robot's own RNEA, within the limits.
    np.testing.assert_allclose(robot.rnea(traj["q"], traj["qd"], traj["qdd"]), traj["tau"], atol=1e-9)
    ratio = np.max(np.abs(traj["tau"]) / robot.torque_limits[:, 1])
    assert 0.99 < ratio <= 1 + 1e-6
    # The chain is still there, unchanged.
    chain = free_plan.trajectory(0.002)
    assert chain["t"][-1] == pytest.approx(r["path_time"])
    with pytest.raises(ValueError, match="dt"):
        free_plan.trajectory(0.0, smoothed=True)
    # kind= names the same trajectories; smoothed= stays as its alias.
    np.testing.assert_array_equal(free_plan.trajectory(0.002, kind="smoothed")["q"], traj["q"])
    np.testing.assert_array_equal(free_plan.trajectory(0.002, kind="chain")["q"], chain["q"])


def test_fastest_trajectory_holds_the_limits_and_beats_the_straight_line(free_scenario, free_plan):
    robot = free_scenario.robot
    r = free_plan.report
    assert r["fastest_used"], r["fastest_status"]
    assert r["fastest_time"] <= r["smoothed_path_time"] <= r["path_time"]
    assert free_plan.fastest["used"] and free_plan.fastest["status"] == r["fastest_status"]
    traj = free_plan.trajectory(1e-4, kind="fastest")
    assert traj["t"][-1] == pytest.approx(r["fastest_time"], abs=1e-12)
    np.testing.assert_array_equal(traj["t"][:-1], 1e-4 * np.arange(len(traj["t"]) - 1))
    configs = free_plan.path_configurations
    np.testing.assert_allclose(traj["q"][[0, -1]], configs[[0, -1]], atol=1e-9)
    np.testing.assert_allclose(traj["qd"][[0, -1]], 0, atol=1e-9)
    # Velocities and accelerations are the derivatives of the positions.
    np.testing.assert_allclose(np.gradient(traj["q"], traj["t"], axis=0)[1:-1], traj["qd"][1:-1], atol=2e-2)
    tau = robot.rnea(traj["q"], traj["qd"], traj["qdd"])
    assert np.max(np.abs(tau) / robot.torque_limits[:, 1]) <= 1 + 1e-6
    lo, hi = robot.joint_limits[:, 0], robot.joint_limits[:, 1]
    assert np.all(traj["q"] >= lo) and np.all(traj["q"] <= hi)
    # The straight start-goal line is free here: the fastest motion is no slower than its time-optimal timing.
    line = robot.time_optimal_line(configs[0], configs[-1])
    assert r["fastest_time"] <= 1.005 * line["duration"]
    with pytest.raises(ValueError, match="kind"):
        free_plan.trajectory(0.01, kind="quickest")
    with pytest.raises(ValueError, match="smoothed"):
        free_plan.trajectory(0.01, kind="chain", smoothed=True)
    with pytest.raises(ValueError, match="dt"):
        free_plan.trajectory(1e-12, kind="fastest")


def test_the_fastest_stage_can_be_switched_off(free_scenario):
    plan = free_scenario.plan(fastest=False)
    r = plan.report
    assert not r["fastest_used"] and "switched off" in r["fastest_status"]
    assert r["fastest_time"] == r["smoothed_path_time"]
    # Options are parsed by the scenario schema: a wrong type is a ParseError, as in a file.
    with pytest.raises(errors.ParseError, match="fastest"):
        free_scenario.plan(fastest="yes")


def test_adjacent_step_and_options(free_scenario):
    robot = free_scenario.robot
    start = np.array([-0.50, 1.07, -3.21, 0.0, 0.3, 0.0])
    link, at = robot.points["wrist"]
    target = robot.point(link, at, start) + [0.06, 0, 0]
    r = free_scenario.adjacent(start, target)
    assert r["converged"], r["status"]
    np.testing.assert_allclose(robot.point(link, at, r["q"]), target, atol=1e-6)
    assert 0 < r["t"] < 1
    with pytest.raises(errors.ParseError, match="task.cels"):
        free_scenario.plan(cels=[1, 1, 1])
    with pytest.raises(errors.InvalidInputError, match="task.r_min"):
        free_scenario.plan(r_min=0.05)
    with pytest.raises(ValueError, match="target"):
        free_scenario.adjacent(start, [0.1, np.nan, 0.2])


def test_cli_plan_writes_report_csv_and_plots(tmp_path):
    from adjconf.cli import main

    out = tmp_path / "out"
    assert main(["plan", str(SCENARIOS / "puma560_sphere.toml"), "--out", str(out)]) == 0
    for name in ("report.json", "trajectory.csv", "trajectory_smoothed.csv", "trajectory_fastest.csv", "joints.png",
                 "joints_smoothed.png", "joints_fastest.png", "grid.png"):
        assert (out / name).stat().st_size > 0
    import json

    report = json.loads((out / "report.json").read_text())
    assert report["goal_reached"] and report["attempts"] > 0
    assert report["smoothed_path_time"] <= report["path_time"]
    csv = np.loadtxt(out / "trajectory.csv", delimiter=",", skiprows=1)
    assert csv.shape[1] == 1 + 4 * 6
    smoothed = np.loadtxt(out / "trajectory_smoothed.csv", delimiter=",", skiprows=1)
    assert smoothed.shape[1] == 1 + 4 * 6
    assert smoothed[-1, 0] == pytest.approx(report["smoothed_path_time"])
    fastest = np.loadtxt(out / "trajectory_fastest.csv", delimiter=",", skiprows=1)
    assert fastest[-1, 0] == pytest.approx(report["fastest_time"])
    assert report["fastest_time"] <= report["smoothed_path_time"]
