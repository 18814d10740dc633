"""One schema, two front doors: a DH table and the plan options are parsed by
the scenario file's own schema and checks, whether they come from a TOML file
or from the Python API. Each bad input below goes through both, and both must
raise the same error class naming the same field: ``robot.joint[i].key`` in the
file is ``rows[i].key`` in ``Robot.from_dh``; a plan option is named by its
TOML key (``task.margin``, ``solver.tolerance``) in both.
"""

import copy
import math
import re

import numpy as np
import pytest

import adjconf
from adjconf import errors
from adjconf.sweep_file import toml_dumps


def names(message, field):
    """Whether `message` names exactly `field` (not a longer key path)."""
    return re.search(re.escape(field) + r"(?![\w\[.])", message) is not None


def raised(call):
    with pytest.raises(errors.AdjconfError) as info:
        call()
    return info.value


# ---------------------------------------------------------------------------
# DH rows: Robot.from_dh against [[robot.joint]].
# ---------------------------------------------------------------------------

INERTIA = [[0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.03]]
ROWS = [
    dict(a=0.0, alpha=math.pi / 2, d=0.3, limits=[-3.0, 3.0], mass=1.0, com=[0.0, 0.0, 0.1],
         inertia=INERTIA, tau_max=50.0),
    dict(a=0.4, offset=0.1, limits=[-2.5, 2.5], mass=2.0, com=[-0.2, 0.0, 0.0], inertia=INERTIA,
         tau_max=30.0, tau_min=-20.0),
]


def dh_toml(rows):
    return toml_dumps({"name": "dh", "robot": {"dh": "standard", "joint": rows}})


# (change to row 1, error class, the field below the row).
BAD_ROWS = [
    ({"lenght": 0.4}, errors.ParseError, ".lenght"),
    ({"mass": "heavy"}, errors.ParseError, ".mass"),
    ({"limits": "wide"}, errors.ParseError, ".limits"),
    ({"com": [0.0, "x", 0.0]}, errors.ParseError, ".com[1]"),
    ({"a": float("nan")}, errors.NonFiniteError, ".a"),
    ({"alpha": float("inf")}, errors.NonFiniteError, ".alpha"),
    ({"d": 1e7}, errors.InvalidInputError, ".d"),
    ({"mass": -1.0}, errors.InvalidInputError, ".mass"),
    ({"mass": float("nan")}, errors.InvalidInputError, ".mass"),
    ({"inertia": [[0.01, 0.005, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.03]]}, errors.InvalidInputError,
     ".inertia"),
    ({"inertia": [[-0.01, 0.0, 0.0], [0.0, 0.02, 0.0], [0.0, 0.0, 0.03]]}, errors.InvalidInputError,
     ".inertia"),
    ({"inertia": [[0.01, 0.0], [0.0, 0.02]]}, errors.SizeMismatchError, ".inertia"),
    ({"inertia": [[0.01, 0.0, 0.0], [0.0, 0.02], [0.0, 0.0, 0.03]]}, errors.SizeMismatchError,
     ".inertia[1]"),
    ({"limits": [1.0, -1.0]}, errors.InvalidInputError, ".limits"),
    ({"limits": [-1.0, 0.0, 1.0]}, errors.SizeMismatchError, ".limits"),
    ({"com": [0.0, 0.0]}, errors.SizeMismatchError, ".com"),
    ({"kind": "spherical"}, errors.UnknownNameError, ".kind"),
    ({"tau_max": -5.0}, errors.InvalidInputError, ".tau_max"),
    ({"tau_max": float("inf")}, errors.InvalidInputError, ".tau_max"),
    ({"tau_min": 5.0}, errors.InvalidInputError, ".tau_max"),
]


@pytest.mark.parametrize("change, cls, field", BAD_ROWS, ids=[repr(c[0]) for c in BAD_ROWS])
def test_dh_rows_are_rejected_alike(change, cls, field):
    rows = copy.deepcopy(ROWS)
    rows[1].update(change)
    from_file = raised(lambda: adjconf.Scenario.from_toml(dh_toml(rows)))
    from_python = raised(lambda: adjconf.Robot.from_dh(rows))
    assert type(from_file) is cls, f"{type(from_file).__name__}: {from_file}"
    assert type(from_python) is cls, f"{type(from_python).__name__}: {from_python}"
    assert names(str(from_file), "robot.joint[1]" + field), str(from_file)
    assert names(str(from_python), "rows[1]" + field), str(from_python)


def test_a_dh_table_from_python_is_the_files_robot():
    # numpy arrays and scalars are values like lists and floats.
    rows = copy.deepcopy(ROWS)
    rows[0]["inertia"] = np.array(INERTIA)
    rows[1]["com"] = np.array(rows[1]["com"])
    rows[1]["mass"] = np.float64(2.0)
    robot = adjconf.Robot.from_dh(rows)
    reference = adjconf.Scenario.from_toml(dh_toml(ROWS)).robot
    np.testing.assert_array_equal(robot.joint_limits, [[-3.0, 3.0], [-2.5, 2.5]])
    np.testing.assert_array_equal(robot.joint_limits, reference.joint_limits)
    q = np.random.default_rng(3).uniform(-1, 1, (10, 2))
    qd = np.random.default_rng(4).uniform(-1, 1, (10, 2))
    np.testing.assert_array_equal(robot.rnea(q, qd, qd), reference.rnea(q, qd, qd))
    # Independent value: joint 2's gravity torque at q = 0. Link 2's centre of
    # mass sits at x = a2 + com_x = 0.2 m from joint 2's axis, the axis is
    # horizontal (alpha1 = π/2): τ2 = m2·g·0.2·cos(offset2).
    tau = robot.gravity([0.0, 0.0])
    assert abs(tau[1]) == pytest.approx(2.0 * 9.81 * 0.2 * math.cos(0.1), rel=1e-9)


def test_python_values_without_a_toml_form_are_errors():
    rows = copy.deepcopy(ROWS)
    rows[1]["mass"] = None
    e = raised(lambda: adjconf.Robot.from_dh(rows))
    assert isinstance(e, errors.ParseError) and names(str(e), "rows[1].mass"), str(e)
    rows[1]["mass"] = object()
    e = raised(lambda: adjconf.Robot.from_dh(rows))
    assert isinstance(e, errors.ParseError) and names(str(e), "rows[1].mass"), str(e)
    e = raised(lambda: adjconf.Robot.from_dh({"a": 1.0}))
    assert isinstance(e, errors.ParseError) and "rows" in str(e), str(e)


# ---------------------------------------------------------------------------
# Plan options: Scenario.plan / adjacent keywords against [task] and [solver].
# ---------------------------------------------------------------------------

START = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0]
TASK = dict(start=START, goal=[-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6], cells=[4, 3, 3],
            neighbourhood=6, weights=dict(a=1.0, b=1.0, c=1.0), torque_samples=21, margin=0.0, r_min=0.16)
SOLVER = dict(max_iterations=100, tolerance=1e-6, threads=0)
HEAD = {"name": "options", "robot": {"preset": "puma560"},
        "obstacle": [{"kind": "sphere", "center": [0.54, -0.32, 0.57], "radius": 0.08}]}
SOLVER_KEYS = {"max_iterations", "tolerance", "threads", "time_limit"}


def options_toml(task, solver):
    return toml_dumps({**HEAD, "task": task, "solver": solver})


# (option, bad value, error class, field). A `weights` dict changes only the
# weights it gives, in the file and in Python.
BAD_OPTIONS = [
    ("cels", [4, 3, 3], errors.ParseError, "task.cels"),
    ("margin", "big", errors.ParseError, "task.margin"),
    ("margin", float("nan"), errors.InvalidInputError, "task.margin"),
    ("margin", -0.01, errors.InvalidInputError, "task.margin"),
    ("cells", [4, 3], errors.SizeMismatchError, "task.cells"),
    ("cells", [4, -3, 3], errors.InvalidInputError, "task.cells[1]"),
    ("cells", [4.0, 3, 3], errors.ParseError, "task.cells[0]"),
    ("cells", [4, 0, 3], errors.InvalidInputError, "task.cells[1]"),
    ("neighbourhood", 7, errors.InvalidInputError, "task.neighbourhood"),
    ("neighbourhood", "six", errors.ParseError, "task.neighbourhood"),
    ("weights", {"a": -1.0}, errors.InvalidInputError, "task.weights.a"),
    ("weights", {"b": float("nan")}, errors.InvalidInputError, "task.weights.b"),
    ("weights", {"d": 1.0}, errors.ParseError, "task.weights.d"),
    ("torque_samples", 1, errors.InvalidInputError, "task.torque_samples"),
    ("torque_samples", 10**7, errors.InvalidInputError, "task.torque_samples"),
    ("r_min", 0.05, errors.InvalidInputError, "task.r_min"),
    ("r_min", -1.0, errors.InvalidInputError, "task.r_min"),
    ("start", START[:5], errors.SizeMismatchError, "task.start"),
    ("start", START[:2] + [9.0] + START[3:], errors.InvalidInputError, "task.start[2]"),
    ("goal", [0.0, float("nan"), 0.0, 0.0, 0.0, 0.0], errors.NonFiniteError, "task.goal[1]"),
    ("tolerance", -1.0, errors.InvalidInputError, "solver.tolerance"),
    ("tolerance", "tight", errors.ParseError, "solver.tolerance"),
    ("max_iterations", 0, errors.InvalidInputError, "solver.max_iterations"),
    ("threads", -1, errors.InvalidInputError, "solver.threads"),
    ("threads", 10**6, errors.InvalidInputError, "solver.threads"),
    ("time_limit", 0.0, errors.InvalidInputError, "solver.time_limit"),
]


@pytest.fixture(scope="module")
def options_scenario():
    return adjconf.Scenario.from_toml(options_toml(TASK, SOLVER))


@pytest.mark.parametrize("key, value, cls, field", BAD_OPTIONS,
                         ids=[f"{k}={v!r}" for k, v, _, _ in BAD_OPTIONS])
def test_plan_options_are_rejected_alike(options_scenario, key, value, cls, field):
    task, solver = copy.deepcopy(TASK), copy.deepcopy(SOLVER)
    section = solver if key in SOLVER_KEYS else task
    if key == "weights":
        section[key].update(value)
    else:
        section[key] = value
    from_file = raised(lambda: adjconf.Scenario.from_toml(options_toml(task, solver)))
    # `adjacent` checks its options as `plan` does, and is quick should one pass.
    from_python = raised(lambda: options_scenario.adjacent(START, [0.5, -0.3, 0.8], **{key: value}))
    from_plan = raised(lambda: options_scenario.plan(**{key: value}))
    for e in (from_file, from_python, from_plan):
        assert type(e) is cls, f"{type(e).__name__}: {e}"
        assert names(str(e), field), str(e)


def test_good_options_give_the_files_task(options_scenario):
    # The same keys through the file and as options: the same single step.
    task = dict(TASK, weights=dict(a=2.0, b=1.0, c=0.5), margin=0.01)
    solver = dict(SOLVER, max_iterations=60)
    from_file = adjconf.Scenario.from_toml(options_toml(task, solver))
    start = np.array(START)
    robot = from_file.robot
    link, at = robot.points["wrist"]
    target = robot.point(link, at, start) + [0.06, 0, 0]
    a = from_file.adjacent(start, target)
    b = options_scenario.adjacent(start, target, weights={"a": 2.0, "c": 0.5}, margin=0.01,
                                  max_iterations=60)
    assert a["converged"] and b["converged"]
    np.testing.assert_allclose(robot.point(link, at, b["q"]), target, atol=1e-6)
    np.testing.assert_array_equal(a["q"], b["q"])
    assert a["t"] == b["t"] and a["objective"] == b["objective"]
