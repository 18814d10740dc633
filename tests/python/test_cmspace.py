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
    # With continuous_crossing the one-sided joint velocities agree (θ̇2 ∝
    # √r̈, r̈ continuous to 1e-3 relative, so q̇ to half of that); a
    # strategy whose verified points cannot meet it is infeasible.
    smooth = cmspace.plan(**doggett(options={"continuous_crossing": True}))
    assert smooth.strategy("inner").feasible
    for name in ("inner", "outer"):
        s = smooth.strategy(name)
        if not s.feasible:
            assert s.reason
            continue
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
        (dict(options={"budget": 0}), errors.InvalidInputError, "options.budget"),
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


# --------------------------------------------------------------------------
# Brute force of the plain profile family (SPEC §5), written from the seed's
# formulas with numpy only: each sub-path A -> C -> E a per-axis bang-bang
# profile (no obstacle-peak split), scanned over (t_C, C's polar angle, the
# signed tangent speed) and checked densely against the obstacles. The
# planner's family contains this one, so its peak may not exceed the brute
# force's (by more than the brute force's own grid error).


def _bang_bang(x0, v0, x1, v1, T):
    """Acceleration ``a`` and switch time ``Ts`` of the minimum-peak
    one-switch profile (seed eqs. 3, 10-11), broadcasting."""
    dv = v1 - v0
    D = x1 - x0 - v0 * T
    E = D - dv * T / 2.0
    R = np.sqrt(E * E + dv * dv * T * T / 4.0)
    const = np.abs(E) <= 1e-13 * (np.abs(D) + np.abs(dv) * T + np.maximum(np.abs(x0), np.abs(x1)) + 1e-300)
    sgn = np.where(E >= 0, 1.0, -1.0)
    a = np.where(const, dv / T, 2.0 * (E + sgn * R) / (T * T))
    with np.errstate(divide="ignore", invalid="ignore"):
        ts = np.where(const, T, np.clip(T / 2.0 + dv / (2.0 * a), 0.0, T))
    return a, ts


def _bb_position(x0, v0, a, ts, t):
    """Position of the profile at ``t`` (broadcasting)."""
    before = x0 + v0 * t + 0.5 * a * t * t
    xs = x0 + v0 * ts + 0.5 * a * ts * ts
    vs = v0 + a * ts
    tau = t - ts
    after = xs + vs * tau - 0.5 * a * tau * tau
    return np.where(t < ts, before, after)


class _Scene:
    def __init__(self, lengths, masses, com, obstacles, start, goal_point, goal_parity, duration):
        (self.l1, self.l2), (m1, m2), (c1, c2) = lengths, masses, com
        M = m1 + m2
        self.L1, self.L2 = (m1 * c1 + m2 * self.l1) / M, m2 * c2 / M
        self.mass = M
        self.rin, self.rout = abs(self.L1 - self.L2), self.L1 + self.L2
        self.obstacles = [np.asarray(o, float) for o in obstacles]
        self.T = duration
        t1, t2 = start
        self.A = self.L1 * np.array([math.cos(t1), math.sin(t1)]) + self.L2 * np.array([math.cos(t1 + t2), math.sin(t1 + t2)])
        self.start_up = math.sin(t2) < 0
        # The goal configuration of the parity the path ends in.
        up = (not self.start_up) if goal_parity == "switch" else goal_parity == "elbow-up"
        px, py = goal_point
        k = (px * px + py * py - self.l1 ** 2 - self.l2 ** 2) / (2 * self.l1 * self.l2)
        g2 = (-1.0 if up else 1.0) * math.acos(max(-1.0, min(1.0, k)))
        g1 = math.atan2(py, px) - math.atan2(self.l2 * math.sin(g2), self.l1 + self.l2 * math.cos(g2))
        self.E = self.L1 * np.array([math.cos(g1), math.sin(g1)]) + self.L2 * np.array([math.cos(g1 + g2), math.sin(g1 + g2)])

    def arm(self, cx, cy, up):
        """Elbow and end point of the CM points (cx, cy) in the parity
        ``up`` (array of bools), by the two-link inverse of the CM."""
        k = np.clip((cx * cx + cy * cy - self.L1 ** 2 - self.L2 ** 2) / (2 * self.L1 * self.L2), -1.0, 1.0)
        t2 = np.where(up, -1.0, 1.0) * np.arccos(k)
        t1 = np.arctan2(cy, cx) - np.arctan2(self.L2 * np.sin(t2), self.L1 + self.L2 * np.cos(t2))
        ex, ey = self.l1 * np.cos(t1), self.l1 * np.sin(t1)
        return ex, ey, ex + self.l2 * np.cos(t1 + t2), ey + self.l2 * np.sin(t1 + t2)

    def collides(self, cx, cy, up):
        """Whether either link strictly overlaps a polygon (separating
        axes: the polygon's edge normals and the link's normal; touching
        is allowed)."""
        ex, ey, px, py = self.arm(cx, cy, up)
        hit = np.zeros(cx.shape, bool)
        for (ax, ay, bx, by) in ((0.0 * ex, 0.0 * ey, ex, ey), (ex, ey, px, py)):
            for poly in self.obstacles:
                overlap = np.ones(cx.shape, bool)
                normals = [(e[1], -e[0]) for e in np.roll(poly, -1, axis=0) - poly]
                axes = [(np.full(cx.shape, n[0]), np.full(cx.shape, n[1])) for n in normals]
                axes.append((-(by - ay), bx - ax))
                for nx, ny in axes:
                    pa, pb = ax * nx + ay * ny, bx * nx + by * ny
                    proj = poly[:, 0][:, None] * nx.reshape(1, -1) + poly[:, 1][:, None] * ny.reshape(1, -1)
                    lo_p, hi_p = proj.min(axis=0).reshape(cx.shape), proj.max(axis=0).reshape(cx.shape)
                    scale = np.hypot(nx, ny) + 1e-300
                    gap = np.maximum(np.minimum(pa, pb) - hi_p, lo_p - np.maximum(pa, pb)) / scale
                    overlap &= gap < -1e-9
                hit |= overlap
        return hit


def _brute_force(scene, boundary, n_t=61, n_phi=360, n_v=97, samples=200, rdd_min=0.5, margin=0.0,
                 zoom=None):
    """Best collision-free path of the plain family through ``boundary``:
    ``(peak force, (t_C, phi, v))``; ``zoom = (centre, half widths)`` scans
    a box around a point instead of the whole range."""
    T, r = scene.T, (scene.rin if boundary == "inner" else scene.rout)
    sign = 1.0 if boundary == "inner" else -1.0
    vmax = 4.0 * scene.rout / T
    if zoom is None:
        tcs = np.linspace(0.05 * T, 0.95 * T, n_t)
        phis = np.linspace(-math.pi, math.pi, n_phi, endpoint=False)
        vs = np.linspace(-vmax, vmax, n_v)
    else:
        (t0, p0, v0), (dt, dp, dv) = zoom
        tcs = np.linspace(max(0.05 * T, t0 - dt), min(0.95 * T, t0 + dt), n_t)
        phis = np.linspace(p0 - dp, p0 + dp, n_phi)
        vs = np.linspace(v0 - dv, v0 + dv, n_v)
    TC, PH, V = [g.ravel() for g in np.meshgrid(tcs, phis, vs, indexing="ij")]
    cx, cy = r * np.cos(PH), r * np.sin(PH)
    vx, vy = -V * np.sin(PH), V * np.cos(PH)
    A, E = scene.A, scene.E
    prof = [
        _bang_bang(A[0], 0.0, cx, vx, TC), _bang_bang(A[1], 0.0, cy, vy, TC),
        _bang_bang(cx, vx, E[0], 0.0, T - TC), _bang_bang(cy, vy, E[1], 0.0, T - TC),
    ]
    peak = np.maximum(np.hypot(prof[0][0], prof[1][0]), np.hypot(prof[2][0], prof[3][0]))
    # Accelerations at C from each side; r'' = (c.c'' + v^2)/r away from the circle.
    acc_end = [np.where(ts < TC, -a, a) for a, ts in prof[:2]]
    acc_start = [np.where(ts > 0, a, -a) for a, ts in prof[2:]]
    rdd1 = (cx * acc_end[0] + cy * acc_end[1] + V * V) / r
    rdd2 = (cx * acc_start[0] + cy * acc_start[1] + V * V) / r
    ok = (sign * rdd1 >= rdd_min) & (sign * rdd2 >= rdd_min)
    order = np.argsort(np.where(ok, peak, np.inf), kind="stable")
    order = order[ok[order]]
    def bad_paths(idx, samples):
        s = np.linspace(0.0, 1.0, samples + 1)
        tc = TC[idx][:, None]
        bad = np.zeros(len(idx), bool)
        dist = []
        for k, (px, py, up, dur) in enumerate((
            (prof[0], prof[1], scene.start_up, tc),
            (prof[2], prof[3], not scene.start_up, T - tc),
        )):
            t = s[None, :] * dur
            x0 = (A[0] if k == 0 else cx[idx][:, None])
            y0 = (A[1] if k == 0 else cy[idx][:, None])
            vx0 = 0.0 if k == 0 else vx[idx][:, None]
            vy0 = 0.0 if k == 0 else vy[idx][:, None]
            X = _bb_position(x0, vx0, px[0][idx][:, None], px[1][idx][:, None], t)
            Y = _bb_position(y0, vy0, py[0][idx][:, None], py[1][idx][:, None], t)
            R = np.hypot(X, Y)
            bad |= np.any((R < scene.rin - 1e-6) | (R > scene.rout + 1e-6), axis=1)
            bad |= np.any(scene.collides(X, Y, np.full(X.shape, up)), axis=1)
            dist.append(np.minimum(R - scene.rin, scene.rout - R))
        if margin > 0:
            # Closer than the margin only on the run of samples next to C.
            for d in (dist[0][:, ::-1], dist[1]):
                run = np.cumprod(d < margin, axis=1).astype(bool)
                bad |= np.any(~run & (d < margin - 1e-6), axis=1)
        return bad

    for start in range(0, len(order), 4000):
        idx = order[start:start + 4000]
        # A coarse test of the batch, then the survivors in order at the
        # planner's dense-check resolution (about 0.25 ms).
        for i in idx[~bad_paths(idx, samples)]:
            if not bad_paths(np.array([i]), 2000)[0]:
                return scene.mass * peak[i], (TC[i], PH[i], V[i])
    return math.inf, None


def _brute_force_refined(scene, boundary, margin=0.0):
    """The brute force on the whole grid, then on a finer grid around its
    best point (cells of the coarse grid, both sides)."""
    force, best = _brute_force(scene, boundary, margin=margin)
    if best is None:
        return force, best
    T, vmax = scene.T, 4.0 * scene.rout / scene.T
    cells = (0.9 * T / 60, 2 * math.pi / 360, 2 * vmax / 96)
    fine, at = _brute_force(scene, boundary, n_t=41, n_phi=41, n_v=41, margin=margin,
                            zoom=(best, tuple(2 * c for c in cells)))
    return (fine, at) if fine < force else (force, best)


TALL = [[3.6, -3.2], [4.2, -3.2], [4.2, 2.6], [3.6, 2.6]]

# Scenes: the public doggett table; a lighter forearm of other lengths with a
# tall wall in front of the base; a start and goal near the stretched arm,
# where the outer boundary is the better crossing (as in the seed).
SCENES = {
    "doggett": dict(lengths=(4.0, 4.0), masses=(0.5, 0.5), com=(2.0, 2.0), obstacles=[TABLE, BOX],
                    start=(-1.04, 1.43), goal_point=(6.0, 0.6), goal_parity="elbow-up", duration=1.0),
    "tall_wall": dict(lengths=(3.0, 2.5), masses=(1.2, 0.6), com=(1.4, 1.1), obstacles=[TALL],
                      start=(-2.2, 1.2), goal_point=(-1.0, 4.2), goal_parity="elbow-up", duration=1.2),
    "outer_wins": dict(lengths=(4.0, 4.0), masses=(0.5, 0.5), com=(2.0, 2.0),
                       obstacles=[[[2.0, -7.5], [3.0, -7.5], [3.0, -6.6], [2.0, -6.6]]],
                       start=(-0.3, 0.4), goal_point=(5.5, 4.5), goal_parity="elbow-up", duration=1.0),
}


def _plan_scene(name, **options):
    args = dict(SCENES[name])
    return cmspace.plan(options=dict(options), **args)


@pytest.mark.parametrize("name", sorted(SCENES))
def test_planner_reaches_the_brute_force_optimum_of_the_plain_family(name):
    args = SCENES[name]
    result = _plan_scene(name, singular_margin=0.0)
    scene = _Scene(**{**args, "goal_parity": "switch" if args["goal_parity"] == "any" else args["goal_parity"]})
    found = {}
    for boundary in ("inner", "outer"):
        force, at = _brute_force_refined(scene, boundary)
        s = result.strategy(boundary)
        found[boundary] = (force, s.peak_force if s.feasible else math.inf)
        if math.isfinite(force):
            assert s.feasible, f"{name} {boundary}: brute force {force:.3f} N at {at}, planner: {s.reason}"
            assert s.peak_force <= 1.005 * force, f"{name} {boundary}: {s.peak_force:.3f} N vs brute force {force:.3f} N at {at}"
    print(name, found)
    if name == "doggett":
        # The dense brute force of benches/cmspace_plain_optimum.py finds
        # collision-free plain paths from 30.182 N (200 000 instants per
        # sub-path); the planner's family contains them.
        assert result.strategy("inner").peak_force <= 30.2
    if name == "outer_wins":
        assert result.best.name == "outer"


def test_planner_reaches_the_brute_force_optimum_with_the_singular_margin():
    args = SCENES["doggett"]
    result = _plan_scene("doggett")
    scene = _Scene(**args)
    # The planner's margin rows bound the distance to the circles over each
    # interval (conservative), the brute force reads it at its samples; the
    # planner is still within the 0.5 % on both boundaries (it was
    # 0.64 % above on the outer one before the margin rows had a gradient).
    for boundary, slack in (("inner", 1.005), ("outer", 1.005)):
        force, at = _brute_force_refined(scene, boundary, margin=0.02)
        s = result.strategy(boundary)
        assert s.feasible and s.peak_force <= slack * force, (boundary, s.peak_force, force, at)


def test_scenario_tau_max_becomes_the_torque_limits(tmp_path):
    import adjconf

    src = """
name = "planar-tau"
[robot]
preset = "planar2r"
tau_max = [1e-3, 1e-3]
[[obstacle]]
kind = "polygon"
vertices = [[5.0, -1.0], [8.0, -1.0], [8.0, -0.2], [5.0, -0.2]]
[cm_task]
start = [-1.04, 1.43]
goal_point = [6.0, 0.6]
goal_parity = "elbow-up"
duration = 1.0
"""
    path = tmp_path / "planar.toml"
    path.write_text(src)
    scenario = adjconf.Scenario.load(str(path))
    assert scenario.planar2r["tau_max"] == [1e-3, 1e-3]
    # Limits no path meets: every strategy infeasible, none silently dropped.
    result = cmspace.plan(scenario)
    assert result.best is None
    assert all(not s.feasible and s.reason for s in result.strategies)


def _plain_subpaths(scene, tc, phi, v):
    """The sub-paths A -> C and C -> E of the plain inner path through
    (t_C, phi, v): (start, its velocity, end, its velocity, duration,
    elbow up)."""
    T, r, A, E = scene.T, scene.rin, scene.A, scene.E
    cx, cy = r * math.cos(phi), r * math.sin(phi)
    vx, vy = -v * math.sin(phi), v * math.cos(phi)
    return (
        (A, (0.0, 0.0), (cx, cy), (vx, vy), tc, scene.start_up),
        ((cx, cy), (vx, vy), E, (0.0, 0.0), T - tc, not scene.start_up),
    )


def _plain_path_collisions(scene, tc, phi, v, samples):
    """Peak force of the plain inner path through (t_C, phi, v) and how many
    of its ``samples + 1`` instants per sub-path collide."""
    peak, hits = 0.0, 0
    s = np.linspace(0.0, 1.0, samples + 1)
    for p0, v0, p1, v1, dur, up in _plain_subpaths(scene, tc, phi, v):
        ax = _bang_bang(p0[0], v0[0], p1[0], v1[0], dur)
        ay = _bang_bang(p0[1], v0[1], p1[1], v1[1], dur)
        peak = max(peak, math.hypot(ax[0], ay[0]))
        X = _bb_position(p0[0], v0[0], ax[0], ax[1], s * dur)
        Y = _bb_position(p0[1], v0[1], ay[0], ay[1], s * dur)
        hits += int(np.sum(scene.collides(X, Y, np.full(X.shape, up))))
    return scene.mass * peak, hits


def test_the_30_19_newton_plain_path_clips_the_table_between_samples():
    # The plain inner path of 30.18 N at t_C = 0.458 s, C = (1.994, -0.160) m,
    # tangent speed +10.71 m/s passes a collision check at 2000 samples per
    # sub-path but not at 20 000: the forearm sweeps past the table's
    # corner between the coarser samples. Its neighbours 0.1 mrad away do
    # not collide (benches/cmspace_plain_optimum.py); see docs/cmspace.md.
    scene = _Scene(**SCENES["doggett"])
    phi = math.atan2(-0.160, 1.994)
    force, coarse = _plain_path_collisions(scene, 0.458, phi, 10.71, 2000)
    assert abs(force - 30.18) < 0.01
    assert coarse == 0
    _, fine = _plain_path_collisions(scene, 0.458, phi, 10.71, 200000)
    assert fine > 0


def test_the_inner_path_below_30_2_newtons_is_collision_free_at_100001_samples():
    # The planner's inner path (no margin) passes the table's corner closer
    # than its 4001-sample re-check resolves; its clearance rows are the
    # minimum over each interval, so the path is collision-free at any
    # resolution: here 1e-5 s (the links' ends move about 0.1 mm between
    # instants), by this file's own inverse and separating-axis test.
    result = _plan_scene("doggett", singular_margin=0.0, samples=100001)
    s = result.strategy("inner")
    assert s.feasible and s.peak_force <= 30.2, (s.peak_force, s.reason)
    scene = _Scene(**SCENES["doggett"])
    cm = np.asarray(s.cm)
    assert cm.shape[0] >= 100001
    hits = scene.collides(cm[:, 0], cm[:, 1], np.asarray(s.elbow_up))
    assert not hits.any(), np.asarray(s.t)[hits][:5]
