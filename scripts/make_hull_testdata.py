"""Reference signed distances between the convex hulls of the shipped UR5 and
Panda collision meshes and spheres / boxes, computed with coal (hpp-fcl) so
the Rust hull clearance is checked against an independent implementation.

    python3 scripts/make_hull_testdata.py > tests/data/hull_clearance.json

Each case places one mesh at a pose (xyz, rpy: R = Rz(yaw)·Ry(pitch)·Rx(roll),
as URDF) and one obstacle; `distance` is coal's signed distance (GJK when
apart, EPA when overlapping) between the mesh's convex hull and the obstacle.
"""

import json
import pathlib

import coal
import numpy as np

ROOT = pathlib.Path(__file__).resolve().parent.parent
ROBOTS = ROOT / "crates/adjconf-core/data/robots"
MESHES = [
    "example-robot-data/robots/ur_description/meshes/ur5/collision/shoulder.stl",
    "example-robot-data/robots/ur_description/meshes/ur5/collision/upperarm.stl",
    "example-robot-data/robots/ur_description/meshes/ur5/collision/forearm.stl",
    "example-robot-data/robots/ur_description/meshes/ur5/collision/wrist1.stl",
    "example-robot-data/robots/panda_description/meshes/collision/link2.stl",
    "example-robot-data/robots/panda_description/meshes/collision/link4.stl",
    "example-robot-data/robots/panda_description/meshes/collision/link6.stl",
    "example-robot-data/robots/panda_description/meshes/collision/hand.stl",
]


def rotation(rpy):
    r, p, y = rpy
    rx = np.array([[1, 0, 0], [0, np.cos(r), -np.sin(r)], [0, np.sin(r), np.cos(r)]])
    ry = np.array([[np.cos(p), 0, np.sin(p)], [0, 1, 0], [-np.sin(p), 0, np.cos(p)]])
    rz = np.array([[np.cos(y), -np.sin(y), 0], [np.sin(y), np.cos(y), 0], [0, 0, 1]])
    return rz @ ry @ rx


def transform(xyz, rpy):
    t = coal.Transform3s()
    t.setRotation(rotation(rpy))
    t.setTranslation(np.array(xyz, dtype=float))
    return t


def signed_distance(g1, t1, g2, t2):
    req = coal.DistanceRequest()
    req.gjk_tolerance = 1e-10
    req.epa_tolerance = 1e-10
    req.gjk_max_iterations = 1000
    req.epa_max_iterations = 1000
    res = coal.DistanceResult()
    return coal.distance(g1, t1, g2, t2, req, res)


def main():
    rng = np.random.default_rng(20261217)
    cases = []
    for rel in MESHES:
        bvh = coal.MeshLoader().load(str(ROBOTS / rel), np.ones(3))
        bvh.buildConvexHull(True, "Qt")
        hull = bvh.convex
        pts = np.array([bvh.vertices(i) for i in range(bvh.num_vertices)])
        centre, size = pts.mean(axis=0), np.ptp(pts, axis=0).max()
        for _ in range(2):
            xyz = rng.uniform(-0.3, 0.3, 3)
            rpy = rng.uniform(-np.pi, np.pi, 3)
            pose = transform(xyz, rpy)
            world_centre = rotation(rpy) @ centre + xyz
            # Spheres from deep inside to well apart.
            for reach in (0.0, 0.3, 0.6, 1.0, 1.5):
                direction = rng.normal(size=3)
                direction /= np.linalg.norm(direction)
                c = world_centre + direction * reach * size
                radius = float(rng.uniform(0.02, 0.08))
                d = signed_distance(hull, pose, coal.Sphere(radius), transform(c, [0, 0, 0]))
                cases.append({"mesh": rel, "xyz": list(xyz), "rpy": list(rpy),
                              "obstacle": {"kind": "sphere", "center": list(c), "radius": radius},
                              "distance": d})
            for reach in (0.4, 0.9, 1.6):
                direction = rng.normal(size=3)
                direction /= np.linalg.norm(direction)
                c = world_centre + direction * reach * size
                half = rng.uniform(0.02, 0.1, 3)
                brpy = rng.uniform(-np.pi, np.pi, 3)
                d = signed_distance(hull, pose, coal.Box(*(2 * half)), transform(c, brpy))
                cases.append({"mesh": rel, "xyz": list(xyz), "rpy": list(rpy),
                              "obstacle": {"kind": "box", "center": list(c),
                                           "half_extents": list(half), "rpy": list(brpy)},
                              "distance": d})
    print(json.dumps({"source": "coal " + coal.__version__ + " (scripts/make_hull_testdata.py)",
                      "cases": cases}, indent=1))


if __name__ == "__main__":
    main()
