"""Whole plans: adjconf's planner against the same step NLPs solved by
scipy's SLSQP, every attempt of the graph.

Usage: python benches/bench_plan_slsqp.py [--scenes free sphere ...]
           [--every K] [--plans R] [--jitter J] [--json FILE]

What is compared. For each PUMA 560 benchmark adjconf plans the scenario
(``Scenario.plan(fastest=False)``: the graph, its connections, the path and
the smoothed spline), ``--plans`` times, with the scenario's threads and
again with ``threads=1``; its figure is the median process CPU time of one
such call. SLSQP's whole plan is every attempt that graph makes
(``plan.attempts``: from a configured node towards a neighbouring grid
point, in the planner's fixed order: level, frontier node, direction),
the ones adjconf proves hopeless by a certificate included (SLSQP has no
certificate, so it must solve them), each posed as the same SPEC §3 step
NLP (``bench_step.StepProblem``: the same variables, objective, rows and
exact derivatives, the same damped-least-squares start) and solved once by
SLSQP (``maxiter = 300``, ``ftol = 1e-10``) on one core; an attempt
succeeds for SLSQP when SLSQP says so and its answer is on the target and
inside every row (1e-6). SLSQP's figure is the process CPU time of those
solves, start included.

What favours SLSQP, on purpose: it is handed the graph adjconf built (no
bookkeeping, no frontier, no connections between configured nodes, no path
and no smoothing on its side), its answers are not verified along the
motion (adjconf checks every step densely), and it gets one start where
adjconf retries a failed first round from the source configuration.

Sampling. ``--every 1`` (the default) solves every attempt. ``--every K``
takes a stratified sample: the attempts are split by adjconf's outcome
(converged, certified hopeless, failed in the SQP or the verification) and
every K-th attempt of each stratum (at least one) is solved; each
stratum's SLSQP time is scaled by its size over its sample (an estimate,
said so in the output).

Why SLSQP's figure is a random variable. On an infeasible step SLSQP
either stops after a few iterations ("Inequality constraints
incompatible", "Positive directional derivative for linesearch") or runs
to its iteration limit, 100-300 times as long, and which one happens
changes with the last bit of the start: a start moved by 1e-15 switches
some attempts between the two. Two builds of adjconf whose plans differ in
the 17th digit therefore give SLSQP figures that differ by up to 10x when
only a few failures are sampled. ``--jitter J`` re-solves every attempt
SLSQP failed J more times from its start moved by a relative 1e-15
(seeded, so the run is reproducible) and reports the spread of SLSQP's
whole-plan time over those J + 1 draws.

BLAS: OPENBLAS_NUM_THREADS, OMP_NUM_THREADS and MKL_NUM_THREADS are set to
1 before numpy is imported (SLSQP's linear algebra is tiny; threads would
only spin). ``--json`` writes every attempt's record (adjconf's status and
in-worker seconds, SLSQP's exit, iterations, CPU time and verdict).
"""

from __future__ import annotations

import os

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ[_var] = "1"

import argparse  # noqa: E402
import json  # noqa: E402
import statistics  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
import tomllib  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
import scipy  # noqa: E402

import adjconf  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_step import SCENARIOS, StepProblem  # noqa: E402

#: The plans recorded before any certificate existed: every attempt the graph
#: makes, with the attempts that failed.
BASELINE = Path(__file__).resolve().parents[1] / "tests" / "data" / "planning_baseline.json"
SCENES = ["free", "sphere", "cylinder", "plate", "two_spheres", "three_spheres", "sphere_cylinder"]
#: Relative size of the start perturbation of ``--jitter``: the last bits.
JITTER = 1e-15
#: SLSQP's exit codes (scipy.optimize.minimize, method SLSQP).
EXITS = {0: "success", 4: "incompatible", 8: "line search", 9: "iteration limit"}


def stratum(attempt):
    """adjconf's outcome of an attempt: converged, certified or failed."""
    if attempt["converged"]:
        return "converged"
    if attempt["status"].startswith("certified"):
        return "certified"
    return "failed"


def plan_cpu(scenario, plans, **options):
    """Median process CPU (s) of ``plans`` calls of the plan, and the last plan."""
    times = []
    plan = None
    for _ in range(plans):
        cpu0 = time.process_time()
        plan = scenario.plan(fastest=False, **options)
        times.append(time.process_time() - cpu0)
    return statistics.median(times), plan


def solve(problem, x0):
    """One SLSQP solve from ``x0``: (CPU seconds, result, SLSQP's verdict)."""
    cpu0 = time.process_time()
    res = problem.solve_scipy(x0)
    cpu = time.process_time() - cpu0
    ok = bool(res.success and np.linalg.norm(problem.equality(res.x)) < 1e-6
              and problem.inequality(res.x).min() > -1e-6)
    return cpu, res, ok


def sample(attempts, every):
    """Indices to solve and the scale of each (stratum size / sample size)."""
    by_stratum = {}
    for i, a in enumerate(attempts):
        by_stratum.setdefault(stratum(a), []).append(i)
    chosen = {}
    for members in by_stratum.values():
        picked = members[::every]
        for i in picked:
            chosen[i] = len(members) / len(picked)
    return dict(sorted(chosen.items()))


def check_against_baseline(name, attempts):
    """The attempts are those of the plan recorded before the certificates
    (same count, same failed (from, to) pairs): none is left out because a
    certificate proved it hopeless."""
    recorded = {entry["name"]: entry for entry in json.loads(BASELINE.read_text())}.get(name)
    if recorded is None:
        return
    failed = sorted([a["from"], a["to"]] for a in attempts if not a["converged"])
    if len(attempts) != recorded["attempts"] or failed != sorted(recorded["failed_attempts"]):
        raise SystemExit(f"{name}: the plan's attempts differ from {BASELINE.name}")


def bench_scene(scene, args, records):
    name = f"puma560_{scene}"
    path = SCENARIOS / f"{name}.toml"
    scenario = adjconf.Scenario.load(str(path))
    task = tomllib.loads(path.read_text())["task"]
    cpu_default, plan = plan_cpu(scenario, args.plans)
    cpu_one, plan_one = plan_cpu(scenario, args.plans, threads=1)
    attempts = plan.attempts
    if [(a["from"], a["to"], a["converged"]) for a in attempts] != [
            (a["from"], a["to"], a["converged"]) for a in plan_one.attempts]:
        raise SystemExit(f"{scene}: the one-thread plan made other attempts")
    check_against_baseline(name, attempts)
    report = plan_one.report
    row = {int(node): r for r, node in enumerate(plan.node_numbers)}
    configs = plan.configurations
    points = plan.grid_points
    chosen = sample(attempts, args.every)
    rng = np.random.default_rng(20261217)
    slsqp = {"converged": 0.0, "certified": 0.0, "failed": 0.0}
    draws = np.zeros(args.jitter + 1)
    agree = {}
    exits = {}
    for i, scale in chosen.items():
        a = attempts[i]
        problem = StepProblem(scenario, task, configs[row[a["from"]]], points[a["to"]])
        cpu0 = time.process_time()
        x0 = problem.start()
        start_cpu = time.process_time() - cpu0
        cpu, res, ok = solve(problem, x0)
        cpu += start_cpu
        slsqp[stratum(a)] += cpu * scale
        jittered = []
        for _ in range(args.jitter if not ok else 0):
            x = x0 * (1 + JITTER * rng.standard_normal(x0.shape))
            j_cpu, j_res, _ = solve(problem, x)
            jittered.append((j_cpu + start_cpu, int(j_res.status), int(j_res.nit)))
        for d in range(args.jitter + 1):
            draws[d] += scale * (cpu if ok or d == 0 else jittered[d - 1][0])
        key = (ok, bool(a["converged"]))
        agree[key] = agree.get(key, 0) + 1
        exits[EXITS.get(int(res.status), str(res.status))] = exits.get(
            EXITS.get(int(res.status), str(res.status)), 0) + 1
        records.append({"scene": scene, "index": i, "level": a["level"], "from": a["from"],
                        "to": a["to"], "adjconf": stratum(a), "adjconf_status": a["status"],
                        "adjconf_seconds": a["seconds"], "slsqp_cpu": cpu,
                        "slsqp_status": int(res.status), "slsqp_iterations": int(res.nit),
                        "slsqp_ok": ok, "jitter": jittered})
    total = sum(slsqp.values())
    strata = {s: sum(stratum(a) == s for a in attempts) for s in slsqp}
    return {
        "scene": scene, "attempts": len(attempts), "solved": len(chosen), "strata": strata,
        "cpu_default": cpu_default, "cpu_one": cpu_one, "slsqp": slsqp, "total": total,
        "draws": draws, "agree": agree, "exits": exits,
        "planning_seconds": report["planning_seconds"],
        "smoothing_seconds": report["smoothing_seconds"],
        "attempt_seconds": sum(a["seconds"] for a in plan_one.attempts),
        "connections_tried": report["connections_tried"],
        "median_converged": statistics.median(
            [a["seconds"] for a in plan_one.attempts if a["converged"]] or [float("nan")]),
    }


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenes", nargs="*", default=SCENES)
    parser.add_argument("--every", type=int, default=1,
                        help="solve every K-th attempt of each stratum only (default 1: all)")
    parser.add_argument("--plans", type=int, default=5,
                        help="adjconf plans per scene and thread count (the median CPU is used)")
    parser.add_argument("--jitter", type=int, default=0,
                        help="re-solve SLSQP's failures J more times from starts moved by 1e-15")
    parser.add_argument("--json", type=Path, help="write every attempt's record here")
    args = parser.parse_args()
    if args.every < 1 or args.plans < 1 or args.jitter < 0:
        parser.error("--every and --plans must be at least 1, --jitter at least 0")
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}; adjconf "
          f"{adjconf.__version__}, scipy {scipy.__version__}, numpy {np.__version__}; "
          f"OPENBLAS_NUM_THREADS={os.environ['OPENBLAS_NUM_THREADS']}; "
          f"{time.strftime('%Y-%m-%d %H:%M UTC', time.gmtime())}")
    sampled = "all attempts" if args.every == 1 else f"every {args.every}th of each stratum, scaled"
    print(f"SLSQP solves: {sampled}; adjconf: median of {args.plans} plans")
    records, rows = [], []
    for scene in args.scenes:
        r = bench_scene(scene, args, records)
        rows.append(r)
        print(f"  {scene}: done, load {os.getloadavg()[0]:.1f}", file=sys.stderr, flush=True)
    print()
    print("| scenario | attempts (conv. / cert. / failed) | solved by SLSQP | adjconf plan CPU (s), "
          "default threads / 1 thread | SLSQP CPU (s): conv. + cert. + failed = whole | "
          "CPU ratio, default / 1 thread |")
    print("|---|---|---|---|---|---|")
    for r in rows:
        s, st = r["slsqp"], r["strata"]
        print(f"| {r['scene']} | {r['attempts']} ({st['converged']} / {st['certified']} / "
              f"{st['failed']}) | {r['solved']} | {r['cpu_default']:.3f} / {r['cpu_one']:.3f} "
              f"| {s['converged']:.2f} + {s['certified']:.2f} + {s['failed']:.2f} = "
              f"{r['total']:.2f} | {r['total'] / r['cpu_default']:.0f}x / "
              f"{r['total'] / r['cpu_one']:.0f}x |")
    print()
    print("| scenario | both succeed | both fail | SLSQP only | adjconf only | agree | SLSQP exits |"
          + (" SLSQP whole CPU over the jitter draws: min / median / max (s) | ratio min (1 thread) |"
             if args.jitter else ""))
    print("|---|---|---|---|---|---|---|" + ("---|---|" if args.jitter else ""))
    for r in rows:
        ag = r["agree"]
        n = sum(ag.values())
        same = ag.get((True, True), 0) + ag.get((False, False), 0)
        exits = ", ".join(f"{k} {v}" for k, v in sorted(r["exits"].items(), key=lambda kv: -kv[1]))
        line = (f"| {r['scene']} | {ag.get((True, True), 0)} | {ag.get((False, False), 0)} "
                f"| {ag.get((True, False), 0)} | {ag.get((False, True), 0)} "
                f"| {100 * same / n:.1f} % | {exits} |")
        if args.jitter:
            d = r["draws"]
            line += (f" {d.min():.2f} / {np.median(d):.2f} / {d.max():.2f} "
                     f"| {d.min() / r['cpu_one']:.0f}x |")
        print(line)
    print()
    print("adjconf, one thread, last plan (report wall times, s): | scenario | graph "
          "(planning_seconds) | attempts' sum | connections + setup (graph - attempts) | "
          "smoothing | converged attempt median (ms) | connections tried |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        print(f"| {r['scene']} | {r['planning_seconds']:.4f} | {r['attempt_seconds']:.4f} "
              f"| {r['planning_seconds'] - r['attempt_seconds']:.4f} "
              f"| {r['smoothing_seconds']:.4f} | {1e3 * r['median_converged']:.3f} "
              f"| {r['connections_tried']} |")
    if args.json:
        args.json.write_text(json.dumps(records, indent=1))


if __name__ == "__main__":
    main()
