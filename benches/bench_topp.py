"""Time-optimal path parameterisation: adjconf against toppra.

Usage: python benches/bench_topp.py [--repeat 50]

The problem of tests/data/puma560_toppra_reference.json: the PUMA 560
(rigid body, the shipped DH table) along a straight joint-space segment,
rest to rest, symmetric joint-torque limits, 100 and 1000 grid points. Both
solve the same collocation discretisation; toppra gets adjconf's own RNEA
as its inverse dynamics (so the comparison times the parameterisation, not
two dynamics codes; with Pinocchio's RNEA instead toppra's time changes by
the per-call cost difference only). The peer is optional:
``pip install toppra``.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from pathlib import Path

import numpy as np

import adjconf

ROOT = Path(__file__).resolve().parents[1]
REFERENCE = ROOT / "tests" / "data" / "puma560_toppra_reference.json"


def timeit(call, repeat):
    """Median wall time, mean CPU time and the last result."""
    times = []
    c0 = time.process_time()
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = call()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), (time.process_time() - c0) / repeat, res


def toppra_solver(robot, problem, grid_points):
    import toppra as ta
    import toppra.algorithm as algo
    import toppra.constraint as constraint

    ta.setup_logging("WARNING")
    q0, q1 = np.array(problem["q_start"]), np.array(problem["q_end"])
    path = ta.SplineInterpolator([0.0, 1.0], np.vstack([q0, q1]))
    tau_max = np.array(problem["tau_max"])
    inverse_dynamics = lambda q, qd, qdd: robot.rnea(q, qd, qdd)  # noqa: E731
    torque = constraint.JointTorqueConstraint(
        inverse_dynamics,
        np.vstack([-tau_max, tau_max]).T,
        np.zeros(len(q0)),
        discretization_scheme=constraint.DiscretizationType.Collocation,
    )
    grid = np.linspace(0.0, 1.0, grid_points)

    def solve():
        instance = algo.TOPPRA([torque], path, gridpoints=grid, solver_wrapper="seidel")
        # compute_parameterization returns (sdd, sd, v, K): sd is the path speed.
        sd_grid = instance.compute_parameterization(0, 0)[1]
        ds = np.diff(grid)
        return float(np.sum(2 * ds / (sd_grid[:-1] + sd_grid[1:])))

    return solve


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=50)
    args = parser.parse_args()
    reference = json.loads(REFERENCE.read_text())
    problem = reference["problem"]
    robot = adjconf.Robot.preset("puma560")
    print(f"reference: toppra collocation 100 = {reference['duration_s']:.10f} s, "
          f"continuous optimum = {reference['continuous_optimum_independent']['duration_s']:.10f} s")
    print(f"{'grid':>5} {'solver':<34} {'wall ms':>9} {'CPU ms':>9} {'duration s':>14}")
    for grid_points in (100, 1000):
        rows = [
            ("adjconf (discretised optimum)",
             lambda: robot.time_optimal_line(problem["q_start"], problem["q_end"], grid_points=grid_points,
                                             check_per_interval=0, dt=1.0)["duration"]),
            ("adjconf (+ dense torque re-check)",
             lambda: robot.time_optimal_line(problem["q_start"], problem["q_end"], grid_points=grid_points,
                                             dt=1.0)["duration"]),
        ]
        try:
            rows.append(("toppra 0.6 (seidel)", toppra_solver(robot, problem, grid_points)))
        except ImportError:
            print("toppra not installed: skipped")
        for name, call in rows:
            repeat = args.repeat if grid_points <= 100 else max(args.repeat // 5, 3)
            wall, cpu, duration = timeit(call, repeat)
            print(f"{grid_points:>5} {name:<34} {wall * 1e3:>9.3f} {cpu * 1e3:>9.3f} {duration:>14.10f}")


if __name__ == "__main__":
    main()
