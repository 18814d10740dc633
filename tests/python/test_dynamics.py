"""Kinematics and dynamics through the Python API against the reference
vectors of Pinocchio and the Robotics Toolbox, single states and batches."""

import numpy as np
import pytest

import adjconf
from adjconf import errors
from conftest import ROBOTS, load_fixture

TOL = 1e-9


def puma():
    return adjconf.Robot.preset("puma560")


def urdf_robot(name):
    if name == "ur5":
        return adjconf.Robot.from_urdf(str(ROBOTS / "ur5.urdf"), tip="tool0")
    return adjconf.Robot.from_urdf(str(ROBOTS / "panda.urdf"), tip="panda_hand_tcp")


def stacked(cases, key):
    return np.array([c[key] for c in cases])


@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_batch_dynamics_match_reference(name):
    data = load_fixture(f"{name}_rigid_body.json")
    robot = puma() if name == "puma560" else urdf_robot(name)
    cases = data["cases"]
    q, qd, qdd = (stacked(cases, k) for k in ("q", "qd", "qdd"))
    np.testing.assert_allclose(robot.rnea(q, qd, qdd), stacked(cases, "tau"), atol=TOL, rtol=0)
    np.testing.assert_allclose(robot.gravity(q), stacked(cases, "gravity_torque"), atol=TOL, rtol=0)
    np.testing.assert_allclose(robot.mass_matrix(q), stacked(cases, "mass_matrix"), atol=TOL, rtol=0)
    np.testing.assert_allclose(robot.com(q), stacked(cases, "com"), atol=TOL, rtol=0)
    np.testing.assert_allclose(robot.com_jacobian(q), stacked(cases, "com_jacobian"), atol=TOL, rtol=0)
    # One state at a time gives the same numbers as the batch.
    for c in cases:
        np.testing.assert_allclose(robot.rnea(c["q"], c["qd"], c["qdd"]), c["tau"], atol=TOL, rtol=0)


def test_puma_frames_and_wrist_jacobian():
    data = load_fixture("puma560_rigid_body.json")
    robot = puma()
    q = stacked(data["cases"], "q")
    frames = robot.frames(q)
    assert frames.shape == (len(q), 7, 4, 4)
    np.testing.assert_allclose(frames[:, :, :3, 3], stacked(data["cases"], "frame_origins"), atol=TOL, rtol=0)
    wrist_link, wrist_at = robot.points["wrist"]
    jac = robot.point_jacobian(wrist_link, wrist_at, q)
    np.testing.assert_allclose(jac, stacked(data["cases"], "wrist_jacobian"), atol=TOL, rtol=0)
    np.testing.assert_allclose(robot.point("frame4", [0, 0, 0], q), frames[:, 4, :3, 3], atol=1e-15)


@pytest.mark.parametrize("name", ["ur5", "panda"])
def test_urdf_link_origins(name):
    data = load_fixture(f"{name}_rigid_body.json")
    robot = urdf_robot(name)
    assert robot.names == data["joint_names"]
    for c in data["cases"]:
        for frame, origin in zip(data["frame_names"], c["frame_origins"]):
            np.testing.assert_allclose(robot.point(frame, [0, 0, 0], c["q"]), origin, atol=TOL, rtol=0)


def test_properties_and_limits():
    robot = puma()
    assert robot.dof == 6
    assert robot.joint_limits.shape == (6, 2)
    np.testing.assert_allclose(robot.torque_limits[:, 1], [97.6, 186.4, 89.4, 24.2, 20.1, 21.3])
    assert robot.gravity_vector == [0.0, 0.0, -9.81]
    assert robot.tracked_point == "wrist"
    assert robot.significant_points == ["elbow", "wrist", "tool"]
    assert [c["name"] for c in robot.capsules] == ["column", "upper_arm", "elbow_stub", "forearm", "tool"]


def test_dh_table_matches_puma_preset():
    import json

    spec = json.loads((ROBOTS / "puma560.json").read_text())
    tau_max = [97.6, 186.4, 89.4, 24.2, 20.1, 21.3]
    rows = [
        dict(a=l["a"], alpha=l["alpha"], d=l["d"], offset=l["theta_offset"], limits=l["qlim"],
             mass=l["m"], com=l["r"], inertia=l["I"], tau_max=t)
        for l, t in zip(spec["links"], tau_max)
    ]
    robot = adjconf.Robot.from_dh(rows)
    q = np.random.default_rng(1).uniform(-1, 1, (20, 6))
    qd = np.random.default_rng(2).uniform(-2, 2, (20, 6))
    np.testing.assert_allclose(robot.rnea(q, qd, qd), puma().rnea(q, qd, qd), atol=1e-12)


def test_planar2r_closed_form_torque():
    robot = adjconf.Robot.preset("planar2r", lengths=[1.0, 0.8], masses=[2.0, 1.0], com=[0.5, 0.4])
    # Static arm at θ2 = 0 accelerating θ1 only: τ1 = (I1 + I2 + m1 lc1² + m2 (l1 + lc2)²) q̈1.
    i1, i2 = 2.0 * 1.0 / 12, 1.0 * 0.64 / 12
    expected = i1 + i2 + 2.0 * 0.25 + 1.0 * 1.4**2
    tau = robot.rnea([0.3, 0.0], [0.0, 0.0], [1.0, 0.0])
    assert tau[0] == pytest.approx(expected, rel=1e-12)


def test_bad_inputs_raise_named_errors():
    robot = puma()
    with pytest.raises(errors.InvalidInputError, match="q"):
        robot.rnea(np.zeros(5), np.zeros(6), np.zeros(6))
    with pytest.raises(ValueError, match=r"qd\[3\]"):
        robot.rnea(np.zeros(6), [0, 0, 0, np.nan, 0, 0], np.zeros(6))
    with pytest.raises(errors.InvalidInputError, match="qdd"):
        robot.rnea(np.zeros((4, 6)), np.zeros((4, 6)), np.zeros((3, 6)))
    with pytest.raises(errors.UnknownNameError, match="elbow_pitch"):
        robot.point("elbow_pitch", [0, 0, 0], np.zeros(6))
    with pytest.raises(ValueError, match="link 9"):
        robot.point_jacobian(9, [0, 0, 0], np.zeros(6))
    with pytest.raises(errors.UnknownNameError, match="kuka"):
        adjconf.Robot.preset("kuka")
    with pytest.raises(errors.ParseError):
        adjconf.Robot.from_urdf_string("<robot name='x'><link name='a'>")
    with pytest.raises(errors.UnknownNameError, match="no_such"):
        adjconf.Robot.from_urdf(str(ROBOTS / "ur5.urdf"), tip="no_such")
    with pytest.raises(errors.InvalidInputError, match="mass"):
        adjconf.Robot.from_dh([dict(a=0.5, mass=-1.0)])
    # Parsed by the scenario schema: an unknown key is a ParseError, as in a file.
    with pytest.raises(errors.ParseError, match="rows\\[0\\].lenght"):
        adjconf.Robot.from_dh([dict(lenght=0.5)])
    with pytest.raises(errors.InvalidInputError, match="lengths"):
        adjconf.Robot.preset("planar2r", lengths=[1.0, -2.0])
    with pytest.raises(TypeError):
        robot.rnea("abc", np.zeros(6), np.zeros(6))


@pytest.mark.parametrize("name", ["puma560", "ur5", "panda"])
def test_rnea_derivatives_match_central_differences(name):
    robot = puma() if name == "puma560" else urdf_robot(name)
    cases = load_fixture(f"{name}_rigid_body.json")["cases"]
    q, qd, qdd = (stacked(cases, k) for k in ("q", "qd", "qdd"))
    by_q, by_qd = robot.rnea_derivatives(q, qd, qdd)
    n, h = robot.dof, 1e-6
    assert by_q.shape == (len(q), n, n) and by_qd.shape == (len(q), n, n)
    for j in range(n):
        e = np.zeros(n)
        e[j] = h
        fd_q = (robot.rnea(q + e, qd, qdd) - robot.rnea(q - e, qd, qdd)) / (2 * h)
        fd_qd = (robot.rnea(q, qd + e, qdd) - robot.rnea(q, qd - e, qdd)) / (2 * h)
        np.testing.assert_allclose(by_q[:, :, j], fd_q, atol=1e-6, rtol=1e-6)
        np.testing.assert_allclose(by_qd[:, :, j], fd_qd, atol=1e-6, rtol=1e-6)
    one_q, one_qd = robot.rnea_derivatives(q[0], qd[0], qdd[0])
    np.testing.assert_array_equal(one_q, by_q[0])
    np.testing.assert_array_equal(one_qd, by_qd[0])
    with pytest.raises(errors.InvalidInputError, match="qd"):
        robot.rnea_derivatives(q[0], qd[0, :2], qdd[0])


def test_time_optimal_line_matches_the_published_topp_reference():
    reference = load_fixture("puma560_toppra_reference.json")
    problem = reference["problem"]
    robot = puma()
    np.testing.assert_array_equal(robot.torque_limits[:, 1], problem["tau_max"])
    plain = robot.time_optimal_line(problem["q_start"], problem["q_end"], grid_points=100, check_per_interval=0,
                                    discretisation="collocation")
    assert abs(plain["duration"] - reference["duration_s"]) < 1e-6 * reference["duration_s"]
    np.testing.assert_allclose(plain["sd"], reference["collocation_100"]["sd_at_gridpoints"], rtol=1e-5, atol=1e-5)
    both_sides = robot.time_optimal_line(problem["q_start"], problem["q_end"], grid_points=100, check_per_interval=0)
    expected = reference["interpolation_100"]["duration_ParametrizeConstAccel_s"]
    assert abs(both_sides["duration"] - expected) < 1e-6 * expected
    np.testing.assert_allclose(both_sides["sd"], reference["interpolation_100"]["sd_at_gridpoints"], rtol=1e-5,
                               atol=1e-5)
    with pytest.raises(errors.InvalidInputError, match="discretisation"):
        robot.time_optimal_line(problem["q_start"], problem["q_end"], discretisation="spline")
    checked = robot.time_optimal_line(problem["q_start"], problem["q_end"], dt=1e-4)
    # Sampled motion: starts and ends at rest on the path, torques within the
    # limits by an independent RNEA of the returned states.
    np.testing.assert_allclose(checked["q"][0], problem["q_start"], atol=1e-12)
    np.testing.assert_allclose(checked["q"][-1], problem["q_end"], atol=1e-9)
    assert np.abs(checked["qd"][[0, -1]]).max() < 1e-9
    tau = robot.rnea(checked["q"], checked["qd"], checked["qdd"])
    np.testing.assert_allclose(tau, checked["tau"], atol=1e-9)
    assert (np.abs(tau) / np.array(problem["tau_max"])).max() <= 1.0 + 1e-3
    continuous = reference["continuous_optimum_independent"]["duration_s"]
    assert continuous <= checked["duration"] < 1.01 * continuous
    with pytest.raises(errors.InvalidInputError, match="grid_points"):
        robot.time_optimal_line(problem["q_start"], problem["q_end"], grid_points=1)
    with pytest.raises(errors.InvalidInputError, match="dt"):
        robot.time_optimal_line(problem["q_start"], problem["q_end"], dt=0.0)
