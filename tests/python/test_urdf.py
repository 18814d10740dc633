"""URDF robots from Python: collision meshes through package_dirs, missing
meshes, SRDF, warnings; the hull clearance against coal's."""

import numpy as np
import pytest

import adjconf
from adjconf import errors


def test_from_urdf_reads_the_meshes_and_names_the_parts(robots_dir, tmp_path):
    robot = adjconf.Robot.from_urdf(robots_dir / "ur5.urdf", tip="tool0")
    assert robot.dof == 6 and robot.warnings == []
    text = (robots_dir / "ur5.urdf").read_text()
    # From a string, package:// needs package_dirs.
    with pytest.raises(errors.ModelError, match="base_link"):
        adjconf.Robot.from_urdf_string(text, tip="tool0")
    r = adjconf.Robot.from_urdf_string(text, tip="tool0", package_dirs=[robots_dir])
    assert r.dof == 6
    r = adjconf.Robot.from_urdf_string(
        text, tip="tool0", package_dirs=[tmp_path], ignore_missing_meshes=True
    )
    assert len(r.warnings) == 7 and "base.stl" in r.warnings[0]


def test_scenario_parts_self_pairs_and_hull_clearance_against_coal(robots_dir, tmp_path):
    coal = pytest.importorskip("coal")
    scenario = tmp_path / "ur5.toml"
    scenario.write_text(
        f"""name = "ur5"
[robot]
urdf = "{robots_dir / 'ur5.urdf'}"
tip = "tool0"
srdf = "{robots_dir / 'ur5.srdf'}"
[[obstacle]]
kind = "sphere"
center = [0.3, 0.2, 0.4]
radius = 0.05
"""
    )
    s = adjconf.Scenario.load(scenario)
    assert "forearm_link#0" in s.parts and s.self_pairs
    q = [0.3, -1.2, 1.4, -0.5, 0.8, 0.2]
    c = s.clearances(q)
    k = s.parts.index("forearm_link#0")
    # coal on the hull of the same file, placed by Pinocchio.
    import pinocchio as pin

    urdf = str(robots_dir / "ur5.urdf")
    model = pin.buildModelFromUrdf(urdf)
    geom = pin.buildGeomFromUrdf(model, urdf, pin.COLLISION, package_dirs=[str(robots_dir)])
    data, gdata = model.createData(), geom.createData()
    pin.forwardKinematics(model, data, np.array(q))
    pin.updateGeometryPlacements(model, data, geom, gdata)
    i = geom.getGeometryId("forearm_link_0")
    bvh = geom.geometryObjects[i].geometry
    bvh.buildConvexHull(True, "Qt")
    m = gdata.oMg[i]
    req, res = coal.DistanceRequest(), coal.DistanceResult()
    want = coal.distance(
        bvh.convex,
        coal.Transform3s(m.rotation, m.translation),
        coal.Sphere(0.05),
        coal.Transform3s(np.eye(3), np.array([0.3, 0.2, 0.4])),
        req,
        res,
    )
    assert abs(c["distance"][k] - want) < 1e-6


def test_builtin_ur5_and_panda_families():
    builtin = adjconf.Scenario.builtin()
    for name, dof, meshes in [("ur5_free", 6, 7), ("ur5_obstacles", 6, 7), ("panda_free", 7, 9), ("panda_obstacles", 7, 9)]:
        s = adjconf.Scenario.from_toml(builtin[name])
        assert s.robot.dof == dof and s.warnings == []
        # One part per collision element: the meshes, and boxes (UR5 ee_link, Panda fingers).
        assert len(s.parts) > meshes and all("#" in p for p in s.parts)
        assert len(s.self_pairs) > 0
        assert s.robot.tracked_point == "wrist"


def test_ignored_meshes_are_listed_in_the_plan_report(robots_dir, tmp_path):
    from adjconf import cli

    scenario = tmp_path / "ur5.toml"
    scenario.write_text(
        f"""name = "ur5-no-meshes"
[robot]
urdf = "{robots_dir / 'ur5.urdf'}"
tip = "tool0"
package_dirs = ["{tmp_path}"]
ignore_missing_meshes = true
tracked = "wrist"
significant = ["wrist"]
[[robot.point]]
name = "wrist"
link = "wrist_3_link"
at = [0.0, 0.0, 0.0]
[task]
start = [-0.7464, -1.4626, 2.0296, -2.13, -1.5708, 0.0]
goal = [-0.6, -1.45, 1.95, -2.05, -1.5708, 0.1]
cells = [1, 1, 1]
r_min = 0.3
"""
    )
    s = adjconf.Scenario.load(scenario)
    plan = s.plan(progress=False)
    warnings = plan.report["warnings"]
    assert len(warnings) == 7 and warnings == s.warnings and "base.stl" in warnings[0]
    cli.write_plan_outputs(s, plan, tmp_path / "out", plots=False)
    import json

    assert json.loads((tmp_path / "out" / "report.json").read_text())["warnings"] == warnings
    # The demo's dense re-check of the returned trajectories.
    checks = cli.dense_recheck(s, plan)
    assert set(checks) >= {"chain"} and all(v >= -1e-4 for v in checks.values())
