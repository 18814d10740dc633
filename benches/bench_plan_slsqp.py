"""Whole plans: adjconf's planner against the same step NLPs solved by
scipy's SLSQP, attempt for attempt.

Usage: python benches/bench_plan_slsqp.py [--scenes free sphere ...] [--every K]

For each PUMA 560 benchmark, adjconf plans the scenario (its own threads,
wall and process CPU time of the whole ``Scenario.plan(fastest=False)``
call: the graph, its connections, the path and the smoothed spline; and
the graph alone, ``report["planning_seconds"]``). Then every attempt the planner
made (``plan.attempts``: from a configured node towards a neighbouring grid
point) is posed as the same SPEC §3 step NLP for SLSQP
(``bench_step.StepProblem``: the same variables, objective, rows and exact
derivatives, the same damped-least-squares start) and solved, one after
the other on one core. SLSQP's whole plan is the sum of its step times: it
does no graph bookkeeping, no connections and no verification along the
motion, so the figure favours SLSQP. Both wall and process CPU times are given (the machine is shared: the
CPU ratio is the one to read under load). ``--every K`` solves every K-th
attempt only and scales the sum by the attempt count (an estimate, said so
in the output).

Why attempt for attempt rather than a second planner: a Python planner
whose steps fail differently would try other attempts, and the comparison
would mix the solvers with the search.
"""

from __future__ import annotations

import argparse
import os
import resource
import sys
import time
import tomllib
from pathlib import Path

import numpy as np

import adjconf

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_step import SCENARIOS, StepProblem  # noqa: E402

SCENES = ["free", "sphere", "cylinder", "plate", "two_spheres", "three_spheres", "sphere_cylinder"]


def cpu_seconds():
    usage = resource.getrusage(resource.RUSAGE_SELF)
    return usage.ru_utime + usage.ru_stime


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="*", default=SCENES)
    parser.add_argument("--every", type=int, default=1, help="solve every K-th attempt only")
    args = parser.parse_args()
    if args.every < 1:
        parser.error("--every must be at least 1")
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}; adjconf {adjconf.__version__}")
    print("| scenario | attempts | adjconf graph wall (s) | adjconf plan wall (s) | adjconf plan CPU (s) "
          "| SLSQP wall (s) | SLSQP CPU (s) | graph wall ratio | CPU ratio | SLSQP feasible / adjconf converged |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    for scene in args.scenes:
        name = f"puma560_{scene}"
        path = SCENARIOS / f"{name}.toml"
        scenario = adjconf.Scenario.load(str(path))
        task = tomllib.loads(path.read_text())["task"]
        cpu0, wall0 = cpu_seconds(), time.perf_counter()
        plan = scenario.plan(fastest=False)
        cpu_plan = cpu_seconds() - cpu0
        wall_plan = time.perf_counter() - wall0
        graph = plan.report["planning_seconds"]
        attempts = plan.attempts
        row = {int(node): r for r, node in enumerate(plan.node_numbers)}
        configs = plan.configurations
        points = plan.grid_points
        chosen = attempts[:: args.every]
        slsqp = 0.0
        feasible = 0
        cpu0 = cpu_seconds()
        for attempt in chosen:
            problem = StepProblem(scenario, task, configs[row[attempt["from"]]],
                                  points[attempt["to"]])
            t0 = time.perf_counter()
            x0 = problem.start()
            res = problem.solve_scipy(x0)
            slsqp += time.perf_counter() - t0
            ok = (res.success and np.linalg.norm(problem.equality(res.x)) < 1e-6
                  and problem.inequality(res.x).min() > -1e-6)
            feasible += bool(ok)
        scale = len(attempts) / max(len(chosen), 1)
        slsqp *= scale
        slsqp_cpu = (cpu_seconds() - cpu0) * scale
        converged = sum(a["converged"] for a in attempts)
        estimate = "" if args.every == 1 else f" (every {args.every}th, scaled)"
        print(f"| {scene} | {len(attempts)} | {graph:.3f} | {wall_plan:.3f} | {cpu_plan:.3f} "
              f"| {slsqp:.1f}{estimate} | {slsqp_cpu:.1f} | {slsqp / graph:.0f}x | {slsqp_cpu / cpu_plan:.0f}x "
              f"| {feasible}/{len(chosen)} vs {converged}/{len(attempts)} |", flush=True)


if __name__ == "__main__":
    main()
