"""The collision-free optimum of the plain profile family on the doggett
scene's inner boundary, by a dense brute force independent of the planner.

Usage: python benches/cmspace_plain_optimum.py [--below 30.26] [--fine 161]

The plain family (each sub-path A -> C -> E a per-axis bang-bang profile,
no obstacle-peak split; `r''` at C at least 0.5 m/s^2 away from the circle,
as the planner asks) has three variables: t_C, C's polar angle on the inner
circle and the signed tangent speed. Its peak is closed form, so every
point of a grid can be ranked; the collision test is what costs. This
script

1. evaluates the peak on the whole range (61 x 720 x 193) and keeps the
   points below `--below` N (default: the planner's result);
2. scans the bounding box of those points, grown by two coarse cells, on a
   `--fine`^3 grid, and keeps again the points below `--below`;
3. tests every kept point, cheapest first, at 200, 2000, 20 000 and
   200 000 instants per sub-path (the robot's links against the polygons,
   separating axes, touching allowed; the annulus): a point with one
   colliding instant is certainly infeasible;
4. prints how many points survive each level and the best survivors.

At 200 000 instants per sub-path the links' ends move at most about
0.05 mm between instants. Uses the numpy formulas of
tests/python/test_cmspace.py (its own bang-bang profiles, two-link inverse
and collision test), not the planner.
"""

from __future__ import annotations

import argparse
import math
import os
import sys
import time

import numpy as np

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "tests", "python"))
import test_cmspace as bf  # noqa: E402


def peaks(scene, tcs, phis, vs, rdd_min=0.5):
    """Peak CM acceleration (m/s^2, inf where r'' at C does not curve away)
    of the inner plain paths of the grid, flattened with the arrays of its
    variables."""
    T, r = scene.T, scene.rin
    TC, PH, V = [g.ravel() for g in np.meshgrid(tcs, phis, vs, indexing="ij")]
    cx, cy = r * np.cos(PH), r * np.sin(PH)
    vx, vy = -V * np.sin(PH), V * np.cos(PH)
    A, E = scene.A, scene.E
    prof = [
        bf._bang_bang(A[0], 0.0, cx, vx, TC), bf._bang_bang(A[1], 0.0, cy, vy, TC),
        bf._bang_bang(cx, vx, E[0], 0.0, T - TC), bf._bang_bang(cy, vy, E[1], 0.0, T - TC),
    ]
    peak = np.maximum(np.hypot(prof[0][0], prof[1][0]), np.hypot(prof[2][0], prof[3][0]))
    acc_end = [np.where(ts < TC, -a, a) for a, ts in prof[:2]]
    acc_start = [np.where(ts > 0, a, -a) for a, ts in prof[2:]]
    rdd1 = (cx * acc_end[0] + cy * acc_end[1] + V * V) / r
    rdd2 = (cx * acc_start[0] + cy * acc_start[1] + V * V) / r
    ok = (rdd1 >= rdd_min) & (rdd2 >= rdd_min)
    return np.where(ok, peak, np.inf), TC, PH, V


def collides(scene, tc, phi, v, samples):
    """Whether the inner plain path through (t_C, phi, v) collides or leaves
    the annulus at one of its `samples + 1` instants per sub-path (the start
    and the goal, in contact, are allowed to touch)."""
    s = np.linspace(0.0, 1.0, samples + 1)
    for p0, v0, p1, v1, dur, up in bf._plain_subpaths(scene, tc, phi, v):
        ax = bf._bang_bang(p0[0], v0[0], p1[0], v1[0], dur)
        ay = bf._bang_bang(p0[1], v0[1], p1[1], v1[1], dur)
        # In chunks: 200 000 instants at once would need gigabytes.
        for chunk in np.array_split(s, max(1, len(s) // 20000)):
            X = bf._bb_position(p0[0], v0[0], ax[0], ax[1], chunk * dur)
            Y = bf._bb_position(p0[1], v0[1], ay[0], ay[1], chunk * dur)
            R = np.hypot(X, Y)
            if np.any((R < scene.rin - 1e-9) | (R > scene.rout + 1e-9)):
                return True
            if np.any(scene.collides(X, Y, np.full(X.shape, up))):
                return True
    return False


def collides_batch(scene, tc, phi, v, samples):
    """`collides` for arrays of points at once (for the coarse levels)."""
    T, r, A, E = scene.T, scene.rin, scene.A, scene.E
    tc, phi, v = tc[:, None], phi[:, None], v[:, None]
    cx, cy = r * np.cos(phi), r * np.sin(phi)
    vx, vy = -v * np.sin(phi), v * np.cos(phi)
    s = np.linspace(0.0, 1.0, samples + 1)[None, :]
    bad = np.zeros(len(tc), bool)
    for p0, v0, p1, v1, dur, up in (
        ((A[0], A[1]), (0.0, 0.0), (cx, cy), (vx, vy), tc, scene.start_up),
        ((cx, cy), (vx, vy), (E[0], E[1]), (0.0, 0.0), T - tc, not scene.start_up),
    ):
        ax = bf._bang_bang(p0[0], v0[0], p1[0], v1[0], dur)
        ay = bf._bang_bang(p0[1], v0[1], p1[1], v1[1], dur)
        X = bf._bb_position(p0[0], v0[0], ax[0], ax[1], s * dur)
        Y = bf._bb_position(p0[1], v0[1], ay[0], ay[1], s * dur)
        R = np.hypot(X, Y)
        bad |= np.any((R < scene.rin - 1e-9) | (R > scene.rout + 1e-9), axis=1)
        bad |= np.any(scene.collides(X, Y, np.full(X.shape, up)), axis=1)
    return bad


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--below", type=float, default=30.26, help="peak force bound (N)")
    parser.add_argument("--fine", type=int, default=161, help="values per variable of the fine grid")
    parser.add_argument("--box", help="t0,t1,angle0,angle1,v0,v1: scan this box instead of the grown bounding box")
    args = parser.parse_args()
    scene = bf._Scene(**bf.SCENES["doggett"])
    T, vmax = scene.T, 4.0 * scene.rout / scene.T
    bound = args.below / scene.mass
    t0 = time.perf_counter()
    axes = (np.linspace(0.05 * T, 0.95 * T, 61), np.linspace(-math.pi, math.pi, 720, endpoint=False),
            np.linspace(-vmax, vmax, 193))
    p, TC, PH, V = peaks(scene, *axes)
    below = p < bound
    print(f"coarse grid {len(p)} points, {below.sum()} below {args.below} N "
          f"(best {scene.mass * p.min():.4f} N)")
    cells = [a[1] - a[0] for a in axes]
    box = [(X[below].min() - 2 * c, X[below].max() + 2 * c) for X, c in zip((TC, PH, V), cells)]
    print("box t_C [%.4f, %.4f] s, angle [%.4f, %.4f] rad, speed [%.3f, %.3f] m/s" % sum(box, ()))
    if args.box:
        b = [float(x) for x in args.box.split(",")]
        box = [(b[0], b[1]), (b[2], b[3]), (b[4], b[5])]
        print("scanning the box given instead")
    fine = [np.linspace(lo, hi, args.fine) for lo, hi in box]
    fine[0] = np.clip(fine[0], 0.05 * T, 0.95 * T)
    p, TC, PH, V = peaks(scene, *fine)
    order = np.argsort(p, kind="stable")
    order = order[p[order] < bound]
    steps = [f[1] - f[0] for f in fine]
    print(f"fine grid {len(p)} points (steps {steps[0]:.2e} s, {steps[1]:.2e} rad, {steps[2]:.2e} m/s), "
          f"{len(order)} below {args.below} N")
    survivors = order
    for samples in (200, 2000, 20000, 200000):
        if samples <= 2000:
            keep = [c[~collides_batch(scene, TC[c], PH[c], V[c], samples)]
                    for c in np.array_split(survivors, max(1, len(survivors) // 2000))]
            survivors = np.concatenate(keep) if keep else survivors
        else:
            survivors = np.array([i for i in survivors if not collides(scene, TC[i], PH[i], V[i], samples)],
                                 dtype=int)
        print(f"  {samples:6d} instants per sub-path: {len(survivors)} collision-free "
              f"({time.perf_counter() - t0:.0f} s)")
        if len(survivors) == 0:
            break
    for i in survivors[:10]:
        print(f"  {scene.mass * p[i]:.4f} N at t_C {TC[i]:.5f} s, angle {PH[i]:.5f} rad, speed {V[i]:.4f} m/s")
    if len(survivors) == 0:
        print(f"no point of the plain family below {args.below} N is collision-free on this grid")


if __name__ == "__main__":
    main()
