"""Scenario loading and collision queries from Python, against closed forms
and finite differences."""

import math

import numpy as np
import pytest

import adjconf
from adjconf import errors

START = [-0.50, 1.07, -3.21, 0.0, 0.3, 0.0]
GOAL = [-0.1047, 0.5886, -2.8502, -0.8, 1.3, 0.6]


def point_segment(c, a, b):
    """Seed 001 §3.3.1: distance from a point to a segment."""
    c, a, b = map(np.asarray, (c, a, b))
    d = b - a
    t = np.clip(np.dot(c - a, d) / np.dot(d, d), 0.0, 1.0)
    return float(np.linalg.norm(a + t * d - c))


def test_every_shipped_scenario_loads(scenarios_dir):
    files = sorted(scenarios_dir.glob("*.toml"))
    assert len(files) == len(adjconf.Scenario.builtin()) == 12
    for f in files:
        s = adjconf.Scenario.load(f)
        assert s.name
        assert isinstance(s.robot, adjconf.Robot)
        assert adjconf.Scenario.from_toml(adjconf.Scenario.builtin()[f.stem]).name == s.name


def test_obstacles_are_dicts_with_their_parameters(scenarios_dir):
    s = adjconf.Scenario.load(scenarios_dir / "puma560_sphere_cylinder.toml")
    sphere, cylinder = s.obstacles
    assert sphere["kind"] == "sphere" and sphere["radius"] == 0.07
    np.testing.assert_array_equal(sphere["center"], [0.39, -0.40, 0.62])
    assert cylinder["kind"] == "cylinder"
    np.testing.assert_array_equal(cylinder["to"], [0.74, -0.43, 1.10])
    plate = adjconf.Scenario.load(scenarios_dir / "puma560_plate.toml").obstacles[0]
    assert plate["vertices"].shape == (3, 3) and plate["half_thickness"] == 0.01
    table = adjconf.Scenario.load(scenarios_dir / "doggett_table.toml").obstacles[0]
    assert table["kind"] == "polygon" and table["vertices"].shape == (4, 2)


def test_clearances_match_the_sphere_closed_form(scenarios_dir):
    s = adjconf.Scenario.load(scenarios_dir / "puma560_sphere.toml")
    c = s.clearances(START)
    assert set(c) == {"distance", "capsule", "obstacle", "witness_robot", "witness_obstacle", "normal"}
    assert c["distance"].shape == (5,) and c["normal"].shape == (5, 3)
    np.testing.assert_array_equal(c["capsule"], np.arange(5))
    np.testing.assert_array_equal(c["obstacle"], np.zeros(5))
    assert s.parts == ["column", "upper_arm", "elbow_stub", "forearm", "tool"]
    # The forearm capsule: DH frame 3, from its origin 0.4318 m along z.
    a = s.robot.point(3, [0.0, 0.0, 0.0], START)
    b = s.robot.point(3, [0.0, 0.0, 0.4318], START)
    center = np.array([0.54, -0.32, 0.57])
    assert abs(c["distance"][3] - (point_segment(center, a, b) - 0.06 - 0.08)) < 1e-9
    # Witnesses: obstacle − robot = distance · normal, normals are unit.
    np.testing.assert_allclose(
        c["witness_obstacle"] - c["witness_robot"], c["distance"][:, None] * c["normal"], atol=1e-12
    )
    np.testing.assert_allclose(np.linalg.norm(c["normal"], axis=1), 1.0)
    # The obstacle witness lies on the sphere.
    np.testing.assert_allclose(np.linalg.norm(c["witness_obstacle"] - center, axis=1), 0.08)


def test_gradient_matches_central_differences(scenarios_dir):
    s = adjconf.Scenario.load(scenarios_dir / "puma560_sphere_cylinder.toml")
    rng = np.random.default_rng(7)
    for _ in range(5):
        q = rng.uniform(-2.0, 2.0, 6)
        g = s.clearance_gradient(q)
        assert g.shape == (10, 6)
        h = 1e-6
        for j in range(6):
            e = np.zeros(6)
            e[j] = h
            fd = (s.clearances(q + e)["distance"] - s.clearances(q - e)["distance"]) / (2 * h)
            np.testing.assert_allclose(g[:, j], fd, atol=1e-5)


def test_in_collision_and_motion_clearance(scenarios_dir):
    s = adjconf.Scenario.load(scenarios_dir / "puma560_sphere.toml")
    assert not s.in_collision(START)
    assert not s.in_collision(GOAL)
    m = s.motion_clearance(START, GOAL)
    assert set(m) == {"distance", "s", "capsule", "obstacle", "poses"}
    assert 0.0 <= m["s"] <= 1.0 and m["poses"] >= 2
    # Dense sampling of the cubic never finds less than the reported minimum
    # minus the tolerance, and the reported value is a true clearance.
    dense = min(
        s.clearances(np.add(START, np.subtract(GOAL, START) * (3 * t * t - 2 * t**3)))["distance"].min()
        for t in np.linspace(0.0, 1.0, 201)
    )
    assert dense >= m["distance"] - 1e-4
    h = 3 * m["s"] ** 2 - 2 * m["s"] ** 3
    at = s.clearances(np.add(START, np.subtract(GOAL, START) * h))["distance"].min()
    assert math.isclose(at, m["distance"], abs_tol=1e-9)
    # A small sphere on the wrist's path: both ends clear, the motion is not.
    mid = s.robot.point(4, [0.0, 0.0, 0.0], np.add(START, GOAL) / 2)
    free = adjconf.Scenario.builtin()["puma560_free"]
    sphere = f"\n[[obstacle]]\nkind = \"sphere\"\ncenter = {[float(x) for x in mid]}\nradius = 0.02\n"
    blocked = adjconf.Scenario.from_toml(free.split("\n[task]")[0] + sphere)
    assert len(blocked.obstacles) == 1
    assert not blocked.in_collision(START) and not blocked.in_collision(GOAL)
    m = blocked.motion_clearance(START, GOAL)
    assert m["distance"] < 0.0 and m["obstacle"] == 0


def test_bad_arguments_raise_errors_naming_them(scenarios_dir):
    s = adjconf.Scenario.load(scenarios_dir / "puma560_sphere.toml")
    with pytest.raises(ValueError, match="q"):
        s.clearances([0.0] * 5)
    with pytest.raises(ValueError, match=r"q\[1\]"):
        s.in_collision([0.0, float("nan"), 0, 0, 0, 0])
    with pytest.raises(TypeError, match="q"):
        s.clearances("not numbers")
    with pytest.raises(ValueError, match="q1"):
        s.motion_clearance(START, [0.0] * 3)
    with pytest.raises(ValueError, match="profile"):
        s.motion_clearance(START, GOAL, profile="quintic")
    with pytest.raises(ValueError, match="tolerance"):
        s.motion_clearance(START, GOAL, tolerance=-1.0)


def test_bad_files_raise_errors_naming_the_key():
    text = adjconf.Scenario.builtin()["puma560_sphere"]
    with pytest.raises(errors.ParseError, match=r"(?s)obstacle\[0\]\.radiu.*unknown field `radiu`"):
        adjconf.Scenario.from_toml(text.replace("radius = 0.08", "radiu = 0.08"))
    with pytest.raises(ValueError, match=r"obstacle\[0\]\.radius"):
        adjconf.Scenario.from_toml(text.replace("radius = 0.08", "radius = -0.08"))
    with pytest.raises(ValueError, match=r"(?s)obstacle\[0\]\.radius.*invalid type"):
        adjconf.Scenario.from_toml(text.replace("radius = 0.08", 'radius = "big"'))
    with pytest.raises(ValueError, match=r"task\.r_min"):
        adjconf.Scenario.from_toml(text.replace("r_min = 0.16", "r_min = 0.1"))
    with pytest.raises(errors.InfeasibleError, match=r"(?s)task\.start.*collides"):
        adjconf.Scenario.from_toml(text.replace("center = [0.54, -0.32, 0.57]", "center = [0.4196, -0.4002, 0.8008]"))
    with pytest.raises(ValueError, match="line"):
        adjconf.Scenario.from_toml(text.replace("radius = 0.08", "radius = = 0.08"))
    with pytest.raises(ValueError, match="nope.toml"):
        adjconf.Scenario.load("nope.toml")
