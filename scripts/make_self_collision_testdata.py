"""Reference self-collision distances for the shipped UR5 and Panda, from
Pinocchio 4 + coal (independent of adjconf): at seeded random configurations,
for every two collision elements on different links, the signed distance of
their convex hulls (coal GJK/EPA) and whether the meshes themselves collide.

    python3 scripts/make_self_collision_testdata.py > tests/data/self_collision.json

The Panda's finger joints are locked at 0 (as adjconf's 7-DOF Panda). Part
names follow adjconf: pinocchio's `<link>_<k>` is `<link>#<k>`.
"""

import json
import pathlib

import coal
import numpy as np
import pinocchio as pin

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROBOTS = ROOT / "crates/adjconf-core/data/robots"


def hull_of(geometry):
    g = geometry.geometry
    if isinstance(g, coal.BVHModelBase):
        g.buildConvexHull(True, "Qt")
        return g.convex
    return g


def signed_distance(g1, t1, g2, t2):
    req = coal.DistanceRequest()
    req.gjk_tolerance = 1e-10
    req.epa_tolerance = 1e-10
    res = coal.DistanceResult()
    return coal.distance(g1, t1, g2, t2, req, res)


def robot(name, locked):
    urdf = str(ROBOTS / f"{name}.urdf")
    model = pin.buildModelFromUrdf(urdf)
    geom = pin.buildGeomFromUrdf(model, urdf, pin.COLLISION, package_dirs=[str(ROBOTS)])
    if locked:
        ids = [model.getJointId(j) for j in locked]
        model, geom = pin.buildReducedModel(model, geom, ids, pin.neutral(model))
    return model, geom


def main():
    rng = np.random.default_rng(17)
    out = {"source": "pinocchio " + pin.__version__ + " + coal " + coal.__version__
           + " (scripts/make_self_collision_testdata.py)", "robots": {}}
    for name, locked in (("ur5", []), ("panda", ["panda_finger_joint1", "panda_finger_joint2"])):
        model, geom = robot(name, locked)
        data = model.createData()
        hulls = [hull_of(g) for g in geom.geometryObjects]
        names = [g.name.rsplit("_", 1)[0] + "#" + g.name.rsplit("_", 1)[1]
                 for g in geom.geometryObjects]
        cases = []
        tries = 0
        while len(cases) < 6 and tries < 20000:
            tries += 1
            lo = np.maximum(model.lowerPositionLimit, -np.pi)
            hi = np.minimum(model.upperPositionLimit, np.pi)
            q = rng.uniform(lo, hi)
            pin.forwardKinematics(model, data, q)
            gdata = geom.createData()
            pin.updateGeometryPlacements(model, data, geom, gdata)
            pairs = []
            for i in range(len(hulls)):
                for j in range(i + 1, len(hulls)):
                    gi, gj = geom.geometryObjects[i], geom.geometryObjects[j]
                    if gi.parentJoint == gj.parentJoint:
                        continue
                    ti, tj = gdata.oMg[i], gdata.oMg[j]
                    ci, cj = pin.SE3ToXYZQUAT(ti), pin.SE3ToXYZQUAT(tj)
                    Ti = coal.Transform3s(ti.rotation, ti.translation)
                    Tj = coal.Transform3s(tj.rotation, tj.translation)
                    d = signed_distance(hulls[i], Ti, hulls[j], Tj)
                    creq, cres = coal.CollisionRequest(), coal.CollisionResult()
                    mesh_hit = coal.collide(gi.geometry, Ti, gj.geometry, Tj, creq, cres) > 0
                    pairs.append({"a": names[i], "b": names[j], "hull_distance": d,
                                  "meshes_collide": bool(mesh_hit)})
            folded = any(p["meshes_collide"] for p in pairs)
            # Keep folded poses and a couple of free ones.
            if folded or sum(1 for c in cases if not c["folded"]) < 2:
                cases.append({"q": list(q), "folded": folded, "pairs": pairs})
        out["robots"][name] = cases
    print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
