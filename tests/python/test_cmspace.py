"""adjconf.cmspace: the centre-of-mass-space planner from Python."""

import json
import math
import re

import numpy as np
import pytest

from adjconf import cmspace, errors

TABLE = [[5.0, -1.0], [8.0, -1.0], [8.0, -0.2], [5.0, -0.2]]
BOX = [[5.5, -0.2], [6.5, -0.2], [6.5, 0.6], [5.5, 0.6]]
FAST = {"starts": 3, "budget": 400}


def doggett(**kw):
    args = dict(obstacles=[TABLE, BOX], start=(-1.04, 1.43), goal_point=(6.0, 0.6),
                goal_parity="elbow-up", duration=1.0)
    args.update(kw)
    return args


@pytest.fixture(scope="module")
def result():
    return cmspace.plan(**doggett())


def test_strategies_and_best(result):
    names = [s.name for s in result.strategies]
    assert names == ["elbow-up", "elbow-down", "inner", "outer"]
    assert result.strategy("inner").feasible and result.strategy("outer").feasible
    assert not result.strategy("elbow-down").feasible
    assert result.goal["elbow-down"]["clearance"] < -0.1
    best = result.best
    assert best is not None and best.peak_force == min(s.peak_force for s in result.strategies if s.feasible)


def test_arrays_have_consistent_shapes_and_physics(result):
    m = result.space["total_mass"]
    for s in result.strategies:
        if not s.feasible:
            continue
        n = len(s.t)
        for name in ("cm", "cm_velocity", "cm_acceleration", "q", "qd", "qdd", "tau"):
            arr = getattr(s, name)
            assert arr.shape == (n, 2), name
            assert np.all(np.isfinite(arr)), name
        # Peak force is M times the largest sampled CM acceleration (the
        # samples include every phase of the bang-bang profiles).
        acc = np.hypot(s.cm_acceleration[:, 0], s.cm_acceleration[:, 1])
        assert math.isclose(s.peak_force, m * acc.max(), rel_tol=1e-9)
        # CM position is the integral of the (continuous, piecewise linear)
        # velocity: trapezoids are exact except on intervals with a switch.
        dt = np.diff(s.t)[:, None]
        step = s.cm[1:] - s.cm[:-1]
        trap = 0.5 * (s.cm_velocity[1:] + s.cm_velocity[:-1]) * dt
        assert np.max(np.abs(step - trap)) < s.peak_acceleration * np.max(dt) ** 2
        # The CM of the sampled joint angles is the sampled CM.
        L1, L2 = result.space["L1"], result.space["L2"]
        q = s.q
        c = np.stack([L1 * np.cos(q[:, 0]) + L2 * np.cos(q.sum(1)), L1 * np.sin(q[:, 0]) + L2 * np.sin(q.sum(1))], 1)
        assert np.max(np.abs(c - s.cm)) < 1e-9
        assert s.min_clearance > -1e-9
        assert np.all(s.clearance > -1e-9)
        # Parity switches exactly once on a boundary strategy.
        assert np.count_nonzero(np.diff(s.elbow_up.astype(int))) == 1


def test_joint_velocities_finite_at_crossing(result):
    for name in ("inner", "outer"):
        s = result.strategy(name)
        k = int(np.argmin(np.abs(s.t - s.switch["time"])))
        window = s.qd[max(0, k - 5): k + 6]
        assert np.all(np.isfinite(window)) and np.abs(window).max() < 100


def test_joint_velocities_through_the_crossing(result):
    # By default the radial CM acceleration jumps at C and q̇ with it; with
    # continuous_crossing the one-sided joint velocities agree (θ̇2 ∝ √r̈, r̈
    # continuous to 1e-3 relative, so q̇ to half of that).
    for name in ("inner", "outer"):
        sw = result.strategy(name).switch
        assert abs(sw["qd_before"][1] - sw["qd_after"][1]) > 1e-2 * abs(sw["qd_after"][1])
    smooth = cmspace.plan(**doggett(options={"continuous_crossing": True}))
    for name in ("inner", "outer"):
        s = smooth.strategy(name)
        assert s.feasible, s.reason
        before, after = np.array(s.switch["qd_before"]), np.array(s.switch["qd_after"])
        assert np.max(np.abs(before - after)) <= 0.5e-3 * abs(after[1]) * 1.01


def test_single_map_reports_infeasible(result):
    one = cmspace.plan(**doggett(options=dict(FAST, single_map=True)))
    assert one.best is None
    assert "single CM map" in one.strategy("inner").reason


def test_scenario_object_hook():
    class Obj:
        pass

    sc = Obj()
    sc.robot = {"lengths": [4.0, 4.0], "masses": [0.5, 0.5], "com": [2.0, 2.0]}
    sc.obstacles = [{"vertices": TABLE}, {"vertices": BOX}]
    sc.cm_task = {"start": [-1.04, 1.43], "goal_point": [6.0, 0.6], "goal_parity": "elbow-up", "duration": 1.0}
    r = cmspace.plan(sc)
    assert r.best is not None


@pytest.mark.parametrize(
    "change, cls, field",
    [
        (dict(duration=-1.0), errors.InvalidInputError, "duration"),
        (dict(duration=float("nan")), errors.InvalidInputError, "duration"),
        (dict(start=(float("inf"), 1.0)), errors.NonFiniteError, "start"),
        (dict(goal_point=(float("nan"), 0.0)), errors.NonFiniteError, "goal_point"),
        (dict(goal_point=(9.0, 0.0)), errors.InvalidInputError, "goal_point"),
        (dict(start=(0.0, 0.3)), errors.InvalidInputError, "start"),
        (dict(start=(0.3, 0.0)), errors.InvalidInputError, "start"),
        (dict(goal_parity="sideways"), errors.UnknownNameError, "goal_parity"),
        (dict(masses=(0.5, -1.0)), errors.InvalidInputError, "masses"),
        (dict(lengths=(0.0, 4.0)), errors.InvalidInputError, "lengths"),
        (dict(com=(float("nan"), 2.0)), errors.NonFiniteError, "com"),
        (dict(inertias=(1.0, -1.0)), errors.InvalidInputError, "inertias"),
        (dict(link_radius=-0.1), errors.InvalidInputError, "link_radius"),
        (dict(obstacles=[[[0, 0], [0, 1], [1, 1], [1, 0]]]), errors.InvalidInputError, "obstacles[0]"),
        (dict(obstacles=[TABLE, [[0, 0], [1, 0]]]), errors.InvalidInputError, "obstacles[1]"),
        (dict(start=(1.0, 2.0, 3.0)), errors.SizeMismatchError, "start"),
        (dict(goal_point=[[6.0, 0.6]]), errors.SizeMismatchError, "goal_point"),
        (dict(obstacles=[[1.0, 2.0, 3.0]]), errors.SizeMismatchError, "obstacles[0]"),
        (dict(options={"colour": 1}), errors.UnknownNameError, "colour"),
        (dict(options={"grid": 2}), errors.InvalidInputError, "options.grid"),
        (dict(options={"budget": 3}), errors.InvalidInputError, "options.budget"),
        (dict(options={"contact_tolerance": -1.0}), errors.InvalidInputError, "options.contact_tolerance"),
        (dict(options={"crossing_radial_acceleration": float("nan")}), errors.InvalidInputError,
         "options.crossing_radial_acceleration"),
    ],
)
def test_bad_input_raises_the_adjconf_error_naming_the_field(change, cls, field):
    args = doggett(options=FAST)
    args.update(change)
    with pytest.raises(cls, match=re.escape(field)) as info:
        cmspace.plan(**args)
    # Every class is an AdjconfError, and a ValueError for generic callers.
    assert isinstance(info.value, errors.AdjconfError) and isinstance(info.value, ValueError)


@pytest.mark.parametrize(
    "change, field",
    [
        (dict(start=("a", 1.0)), "start"),
        (dict(duration="long"), "duration"),
        (dict(obstacles=[[["x", 0], [1, 0], [1, 1]]]), "obstacles[0]"),
        (dict(options=[("grid", 40)]), "options"),
        (dict(options={"grid": "fine"}), "options.grid"),
        (dict(options={"single_map": "yes"}), "options.single_map"),
    ],
)
def test_wrong_types_raise_type_error_naming_the_field(change, field):
    args = doggett(options=FAST)
    args.update(change)
    with pytest.raises(TypeError, match=re.escape(field)):
        cmspace.plan(**args)


def test_scenario_without_cm_task_is_invalid_input():
    with pytest.raises(errors.InvalidInputError, match="cm_task"):
        cmspace.plan({"robot": {"lengths": [4.0, 4.0]}})


def test_write_report(tmp_path, result):
    pytest.importorskip("matplotlib")
    written = cmspace.write_report(result, str(tmp_path))
    report = json.loads((tmp_path / "report.json").read_text())
    assert report["best"] == result.best.name
    assert {s["name"] for s in report["strategies"]} == {"elbow-up", "elbow-down", "inner", "outer"}
    for name in ("cm_maps", "cm_paths", "cm_joints", "cm_accelerations", "cm_torques"):
        assert (tmp_path / f"{name}.png").stat().st_size > 10_000, name
    assert len(written) == 6
