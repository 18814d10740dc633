"""The standard pipeline, as a robotics engineer would assemble it from the usual tools.

- :func:`toppra_time`: TOPP-RA (toppra, its Interpolation discretisation)
  along a joint-space path, with the joint torque constraint from Pinocchio's
  RNEA and the scenario's ±τ_max, rest to rest.
- :func:`straight_line`: peer A, the straight joint line start → goal, timed
  by toppra when adjconf's dense motion check says it is collision-free.
- :func:`rrt_connect`, :func:`shortcut`, :func:`smooth_path`: peer B,
  RRT-Connect in joint space (joint limits respected; configurations checked
  with ``Scenario.clearances`` ≥ margin, edges with ``Scenario.motion_clearance``
  along the straight segment, conservative advancement), random
  shortcutting, a cubic spline through the shortcut waypoints (re-checked
  densely; where it strays into an obstacle, waypoints are added on the
  polyline there and the spline refitted), then toppra.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np

from .puma import Kinematics, Task

#: Joint step of the pipeline's own dense configuration checks (rad).
SPLINE_CHECK_STEP = 2e-3


class Collision:
    """adjconf's collision checks of a task's scenario, counted."""

    def __init__(self, task: Task, tolerance=1e-4):
        self.scenario = task.scenario
        self.margin = task.margin
        self.tolerance = tolerance
        self.configurations = 0
        self.edges = 0

    def free(self, q) -> bool:
        self.configurations += 1
        d = self.scenario.clearances(q)["distance"]
        return len(d) == 0 or float(np.min(d)) >= self.margin

    def edge_free(self, q0, q1) -> bool:
        """The straight joint segment keeps the margin (its true minimum within `tolerance`)."""
        self.edges += 1
        m = self.scenario.motion_clearance(q0, q1, profile="straight", tolerance=self.tolerance)
        return m["distance"] - self.tolerance >= self.margin

    def batch_free(self, qs) -> np.ndarray:
        return np.array([self.free(q) for q in np.asarray(qs, float)], bool)


@dataclass
class Timed:
    """A toppra-timed path: duration, sampler and what it took."""

    duration: float
    trajectory: object = field(repr=False)
    path: object = field(repr=False)
    gridpoints: int = 0
    seconds: float = 0.0

    def sample(self, dt):
        """t = 0, dt, 2dt, …, T (the last step shorter) with q, qd, qdd."""
        t = np.arange(0.0, self.duration, dt)
        t = np.append(t, self.duration) if self.duration - t[-1] > 1e-12 else t
        t[-1] = self.duration
        return {
            "t": t,
            "q": np.asarray(self.trajectory(t)),
            "qd": np.asarray(self.trajectory(t, 1)),
            "qdd": np.asarray(self.trajectory(t, 2)),
        }


def toppra_time(task: Task, path, gridpoints=None) -> Timed:
    """TOPP-RA, Interpolation scheme, torque limits ±τ_max from Pinocchio's RNEA, rest to rest."""
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    kin = Kinematics()
    torque = constraint.JointTorqueConstraint(
        lambda q, qd, qdd: kin.rnea(np.asarray(q, float), np.asarray(qd, float), np.asarray(qdd, float)),
        np.column_stack([-task.tau_max, task.tau_max]),
        np.zeros(6),
        discretization_scheme=constraint.DiscretizationType.Interpolation,
    )
    if gridpoints is None:
        gridpoints = 1000
    lo, hi = path.path_interval
    grid = np.linspace(lo, hi, gridpoints)
    t0 = time.perf_counter()
    instance = algo.TOPPRA([torque], path, gridpoints=grid, solver_wrapper="seidel", parametrizer="ParametrizeConstAccel")
    trajectory = instance.compute_trajectory(0.0, 0.0)
    seconds = time.perf_counter() - t0
    if trajectory is None:
        raise RuntimeError("toppra found no parameterisation")
    return Timed(float(trajectory.duration), trajectory, path, gridpoints, seconds)


#: toppra grid sizes tried in turn by :func:`toppra_holding_limits`.
GRIDPOINTS = (1000, 3000, 10000)


def toppra_holding_limits(task: Task, path) -> Timed:
    """toppra on the finest of GRIDPOINTS needed for its trajectory to hold the torque limits.

    TOPP-RA's Interpolation scheme bounds the torque at both ends of every
    grid interval; inside an interval of a sharply curved spline it can still
    exceed the limit (0.2–0.6 % at 1000 grid points on some RRT splines here).
    A careful user refines the grid until the trajectory is feasible; so
    does the pipeline: the first grid whose trajectory passes the
    independent checker's torque test (0.1 ms grid, 0.1 % tolerance) is
    kept, else the finest.
    """
    from .check import check_trajectory

    timed = None
    for gridpoints in GRIDPOINTS:
        timed = toppra_time(task, path, gridpoints)
        if check_trajectory(task, timed.sample, clearance=False).ok:
            break
    return timed


def line_path(q0, q1):
    import toppra as ta

    return ta.SplineInterpolator([0.0, 1.0], np.vstack([q0, q1]))


def straight_line(task: Task):
    """Peer A: (timed line, None) when the line is free, else (None, why)."""
    collision = Collision(task)
    if not collision.edge_free(task.q_start, task.q_goal):
        m = task.scenario.motion_clearance(task.q_start, task.q_goal, profile="straight")
        return None, f"collides (clearance {m['distance']:.4f} m at s = {m['s']:.3f})"
    return toppra_holding_limits(task, line_path(task.q_start, task.q_goal)), None


def _steer(a, b, step):
    d = b - a
    n = np.linalg.norm(d)
    return b.copy() if n <= step else a + d * (step / n)


def rrt_connect(task: Task, rng, collision: Collision, step=0.3, max_iterations=20000):
    """RRT-Connect (Kuffner & LaValle 2000) in joint space; returns the waypoint list."""
    lo, hi = task.q_lo, task.q_hi
    trees = [([task.q_start.copy()], [-1]), ([task.q_goal.copy()], [-1])]

    def nearest(tree, q):
        nodes = np.asarray(tree[0])
        return int(np.argmin(np.sum((nodes - q) ** 2, axis=1)))

    def extend(tree, q):
        """One step towards q: 'reached', 'advanced' or 'trapped'."""
        i = nearest(tree, q)
        new = _steer(tree[0][i], q, step)
        if collision.free(new) and collision.edge_free(tree[0][i], new):
            tree[0].append(new)
            tree[1].append(i)
            return "reached" if np.allclose(new, q) else "advanced"
        return "trapped"

    def connect(tree, q):
        while True:
            status = extend(tree, q)
            if status != "advanced":
                return status

    def branch(tree, i):
        out = []
        while i >= 0:
            out.append(tree[0][i])
            i = tree[1][i]
        return out

    if collision.edge_free(task.q_start, task.q_goal):
        return [task.q_start.copy(), task.q_goal.copy()]
    a, b = 0, 1
    for _ in range(max_iterations):
        sample = rng.uniform(lo, hi)
        if extend(trees[a], sample) != "trapped":
            new = trees[a][0][-1]
            if connect(trees[b], new) == "reached":
                pa, pb = branch(trees[a], len(trees[a][0]) - 1), branch(trees[b], len(trees[b][0]) - 1)
                path = pa[::-1] + pb[1:] if a == 0 else pb[::-1] + pa[1:]
                return path
        a, b = b, a
    raise RuntimeError(f"RRT-Connect found no path in {max_iterations} iterations")


def shortcut(path, rng, collision: Collision, iterations=300):
    """Random shortcutting: join two random points of the polyline where the segment is free."""
    path = [np.asarray(p, float) for p in path]
    for _ in range(iterations):
        if len(path) <= 2:
            break
        lengths = np.r_[0.0, np.cumsum([np.linalg.norm(b - a) for a, b in zip(path, path[1:])])]
        s1, s2 = np.sort(rng.uniform(0.0, lengths[-1], 2))
        i1, i2 = np.searchsorted(lengths, s1, "right") - 1, np.searchsorted(lengths, s2, "right") - 1
        if i1 == i2:
            continue
        p1 = path[i1] + (path[i1 + 1] - path[i1]) * (s1 - lengths[i1]) / (lengths[i1 + 1] - lengths[i1])
        p2 = path[i2] + (path[i2 + 1] - path[i2]) * (s2 - lengths[i2]) / (lengths[i2 + 1] - lengths[i2])
        if collision.edge_free(p1, p2):
            path = path[: i1 + 1] + [p1, p2] + path[i2 + 1 :]
            # drop waypoints that coincide with their neighbours
            path = [p for k, p in enumerate(path) if k == 0 or np.linalg.norm(p - path[k - 1]) > 1e-9]
    # a last greedy pass: skip every waypoint whose neighbours see each other
    k = 0
    while k + 2 < len(path):
        if collision.edge_free(path[k], path[k + 2]):
            del path[k + 1]
        else:
            k += 1
    return path


def _spline(path):
    import toppra as ta

    waypoints = np.asarray(path)
    s = np.r_[0.0, np.cumsum(np.linalg.norm(np.diff(waypoints, axis=0), axis=1))]
    s /= s[-1]
    if len(waypoints) == 2:
        return ta.SplineInterpolator(s, waypoints)
    return ta.SplineInterpolator(s, waypoints, bc_type="natural")


def smooth_path(task: Task, path, collision: Collision, rounds=12):
    """A cubic spline through the waypoints, free of collision and within the joint limits.

    Where the spline leaves free space or the joint box, the polyline segment
    there is split at its midpoint, which pulls the spline towards the
    (collision-free) polyline; after `rounds` the polyline itself is returned
    as a path of straight pieces.
    """
    path = [np.asarray(p, float) for p in path]
    for _ in range(rounds):
        spline = _spline(path)
        waypoints = np.asarray(path)
        s_knots = spline.ss_waypoints
        length = np.abs(np.diff(waypoints, axis=0)).max(axis=1).sum()
        ss = np.linspace(0.0, 1.0, max(int(3 * length / SPLINE_CHECK_STEP), 200))
        qs = np.asarray(spline(ss))
        bad = ~collision.batch_free(qs) | np.any(qs < task.q_lo, axis=1) | np.any(qs > task.q_hi, axis=1)
        if not bad.any():
            return spline, path
        segments = sorted({int(np.searchsorted(s_knots, s, "right") - 1) for s in ss[bad]})
        for seg in reversed([min(max(k, 0), len(path) - 2) for k in segments]):
            path.insert(seg + 1, (path[seg] + path[seg + 1]) / 2)
    raise RuntimeError("the spline through the shortcut path kept colliding")


@dataclass
class PipelineRun:
    seed: int
    duration: float
    waypoints: int
    raw_waypoints: int
    configuration_checks: int
    edge_checks: int
    planning_seconds: float
    timing_seconds: float
    gridpoints: int
    timed: Timed = field(repr=False)
    path: list = field(repr=False)


def rrt_pipeline(task: Task, seed: int) -> PipelineRun:
    """Peer B for one seed: RRT-Connect → shortcut → spline → toppra."""
    rng = np.random.default_rng(seed)
    collision = Collision(task)
    t0 = time.perf_counter()
    raw = rrt_connect(task, rng, collision)
    short = shortcut(raw, rng, collision)
    spline, final = smooth_path(task, short, collision)
    planning = time.perf_counter() - t0
    timed = toppra_holding_limits(task, spline)
    return PipelineRun(
        seed=seed,
        duration=timed.duration,
        waypoints=len(final),
        raw_waypoints=len(raw),
        configuration_checks=collision.configurations,
        edge_checks=collision.edges,
        planning_seconds=planning,
        timing_seconds=timed.seconds,
        gridpoints=timed.gridpoints,
        timed=timed,
        path=[p.tolist() for p in final],
    )
