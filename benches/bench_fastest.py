"""Fastest motion: adjconf against the standard pipeline and the physical limit.

Usage:
    python benches/bench_fastest.py                       # the seven PUMA 560 scenes, 4x3x3 grid
    python benches/bench_fastest.py --fine-grid           # also the cells=[8,6,6], neighbourhood=26 variant
    python benches/bench_fastest.py --cached              # collocation limit from the cache (re-checked)
    python benches/bench_fastest.py --no-collocation      # skip the (slow) collocation limit
    python benches/bench_fastest.py --scenes free,plate --seeds 3

For every PUMA 560 benchmark scene (crates/adjconf-core/data/scenarios/
puma560_*.toml), between the scene's own start and goal configurations:

  adjconf     the plan's chain of rest-to-rest cubics, its smoothed spline
              and, when the installed adjconf has it, its "fastest"
              trajectory (plan.trajectory(dt, kind="fastest")); planning wall
              and CPU time of Scenario.plan.
  line        peer A: the straight joint line start -> goal, timed by toppra
              (TOPP-RA, Interpolation discretisation, joint torque limits
              +-tau_max via Pinocchio's RNEA); "collides" when adjconf's
              dense motion check finds it is not collision-free.
  RRT         peer B: RRT-Connect in joint space (adjconf's collision
              checks for configurations and edges), shortcutting, a cubic
              spline through the shortcut path, toppra; best of --seeds
              seeds (all are recorded in the JSON).
  limit       the minimum-time optimal control problem (torques within
              +-tau_max, joint limits, clearance >= margin, free final time)
              by direct collocation in casadi/IPOPT, the PUMA's RNEA and
              the capsule clearances written symbolically (RNEA checked
              against Pinocchio to 1e-9 N m first), started from adjconf's
              smoothed trajectory, the RRT trajectory and the straight line
              (N/2 intervals), the fastest refined on N intervals and
              re-checked.

Every trajectory is re-checked by one independent checker
(benches/peers/check.py): Pinocchio torques on a 0.1 ms grid, coal
clearances on poses at most 1e-4 rad apart, joint limits, start/goal, rest
at both ends. A time that fails the check is marked with "!" and the
reason is listed under the table. The finer grid changes only adjconf's
plan: the peers and the limit solve the same start/goal/scene problem, so
they are computed once per scene and shown in both tables.

Writes benches/results/fastest.md and benches/results/fastest.json;
the collocation solutions (and, for reference, the peer results) are cached
in benches/results/fastest_cache.json: --cached reuses the collocation
solutions and re-checks them; --no-collocation shows them unchecked, marked
"(cached)". A full run takes about 25 minutes on 2 loaded cores, a --cached
one about 10 (the fine grid's plans and the dense checks).
"""

from __future__ import annotations

import argparse
import datetime
import json
import os
import platform
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))

import adjconf  # noqa: E402
from peers import collocation, pipeline  # noqa: E402
from peers.check import check_trajectory  # noqa: E402
from peers.puma import Task  # noqa: E402

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "crates" / "adjconf-core" / "data" / "scenarios"
RESULTS = ROOT / "benches" / "results"
CACHE = RESULTS / "fastest_cache.json"
SCENES = ["free", "sphere", "cylinder", "plate", "two_spheres", "three_spheres", "sphere_cylinder"]
LABELS = {
    "free": "free",
    "sphere": "sphere",
    "cylinder": "cylinder",
    "plate": "plate",
    "two_spheres": "two spheres",
    "three_spheres": "three spheres",
    "sphere_cylinder": "sphere + cylinder",
}
FINE = {"cells": [8, 6, 6], "neighbourhood": 26}


def log(*args):
    print(*args, file=sys.stderr, flush=True)


def check_dict(result) -> dict:
    d = result.as_dict()
    d["summary"] = result.summary()
    return d


# ---------------------------------------------------------------- adjconf


def fastest_sampler(plan):
    """(sampler, kind) of the plan's best trajectory the installed adjconf offers."""
    try:
        plan.trajectory(0.01, kind="fastest")
        return (lambda dt: plan.trajectory(dt, kind="fastest")), "fastest"
    except TypeError:
        return None, "smoothed (this adjconf has no kind='fastest')"


def run_adjconf(task: Task, options: dict) -> dict:
    scenario = task.scenario
    c0, t0 = time.process_time(), time.perf_counter()
    plan = scenario.plan(**options)
    wall, cpu = time.perf_counter() - t0, time.process_time() - c0
    report = plan.report
    out = {
        "options": options,
        "planning_wall_s": wall,
        "planning_cpu_s": cpu,
        "report_planning_seconds": report.get("planning_seconds"),
        "goal_reached": report.get("goal_reached"),
        "chain_time": report.get("path_time"),
        "smoothed_time": report.get("smoothed_path_time"),
        "smoothing_used": report.get("smoothing_used"),
        "smoothing_status": report.get("smoothing_status"),
        "fastest_time": report.get("fastest_time"),
        "fastest_status": report.get("fastest_status"),
    }
    if not report.get("goal_reached"):
        out["fastest_kind"] = "none (goal not reached)"
        return out
    out["check_chain"] = check_dict(check_trajectory(task, lambda dt: plan.trajectory(dt)))
    out["check_smoothed"] = check_dict(check_trajectory(task, lambda dt: plan.trajectory(dt, smoothed=True)))
    sampler, kind = fastest_sampler(plan)
    out["fastest_kind"] = kind
    if sampler is not None:
        out["check_fastest"] = check_dict(check_trajectory(task, sampler))
    return out


# ---------------------------------------------------------------- peers


def run_line(task: Task) -> dict:
    timed, why = pipeline.straight_line(task)
    if timed is None:
        return {"collides": True, "why": why}
    return {"collides": False, "time": timed.duration, "toppra_seconds": timed.seconds, "toppra_gridpoints": timed.gridpoints,
            "check": check_dict(check_trajectory(task, timed.sample)), "_timed": timed}


def run_rrt(task: Task, seeds: int) -> dict:
    runs = []
    best = None
    for seed in range(seeds):
        r = pipeline.rrt_pipeline(task, seed)
        chk = check_trajectory(task, r.timed.sample)
        row = {
            "seed": seed, "time": r.duration, "waypoints": r.waypoints, "raw_waypoints": r.raw_waypoints,
            "configuration_checks": r.configuration_checks, "edge_checks": r.edge_checks,
            "planning_s": r.planning_seconds, "toppra_s": r.timing_seconds, "toppra_gridpoints": r.gridpoints, "path": r.path,
            "check": check_dict(chk),
        }
        runs.append(row)
        log(f"    RRT seed {seed}: {r.duration:.4f} s, {r.waypoints} waypoints, toppra grid {r.gridpoints}, {chk.summary()}")
        if chk.ok and (best is None or r.duration < best[0]["time"]):
            best = (row, r)
    out = {"runs": runs}
    if best is not None:
        out["best_seed"] = best[0]["seed"]
        out["best_time"] = best[0]["time"]
        out["_best"] = best[1]
    return out


def run_collocation(task: Task, line: dict, rrt: dict, intervals: int) -> dict:
    guesses = []
    # adjconf's own smoothed trajectory follows the graph's way round the obstacles,
    # which may be another (faster) homotopy class than the RRT's or the line's.
    plan = task.scenario.plan()
    if plan.report.get("goal_reached"):
        guesses.append(("adjconf smoothed", lambda dt: plan.trajectory(dt, smoothed=True)))
    if "_best" in rrt and rrt["_best"].waypoints > 2:
        guesses.append(("RRT pipeline", rrt["_best"].timed.sample))
    straight = line["_timed"] if "_timed" in line else pipeline.toppra_time(task, pipeline.line_path(task.q_start, task.q_goal))
    guesses.append(("straight line", straight.sample))
    coarse = max(intervals // 2, 40)
    tried = []
    for name, sampler in guesses:
        guess = collocation.initial_guess_from(sampler, coarse)
        s = collocation.solve(task, guess, N=coarse, name=name)
        log(f"    collocation from {name}, N={coarse}: {s.duration:.4f} s, {s.status}, {s.iterations} it, {s.seconds:.1f} s")
        tried.append({"solution": {k: v for k, v in s.as_dict().items() if k not in ("q", "qd", "a")}, "_s": s})
    converged = [e["_s"] for e in tried if e["_s"].status == "Solve_Succeeded"] or [e["_s"] for e in tried]
    start = min(converged, key=lambda s: s.duration)
    s = collocation.refine(task, start, intervals)
    chk = check_trajectory(task, s.sample)
    log(f"    refined N={intervals}: {s.duration:.4f} s, {s.status}, {s.iterations} it, {s.seconds:.1f} s; {chk.summary()}")
    best = {"solution": s.as_dict(), "check": check_dict(chk)} if chk.ok else None
    if best is None:
        tried.append({"solution": s.as_dict(), "check": check_dict(chk)})
    return {"tried": tried, "best": best, "verification": collocation.verification_report()}


def compact(d):
    """`d` without the collocation trajectories' arrays (they live in the cache)."""
    if isinstance(d, dict):
        return {k: compact(v) for k, v in d.items() if not ("intervals" in d and k in ("q", "qd", "a"))}
    if isinstance(d, list):
        return [compact(v) for v in d]
    return d


def strip_private(d):
    if isinstance(d, dict):
        return {k: strip_private(v) for k, v in d.items() if not k.startswith("_")}
    if isinstance(d, list):
        return [strip_private(v) for v in d]
    return d


# ---------------------------------------------------------------- table


def fmt(x, digits=3):
    return "—" if x is None else f"{x:.{digits}f}"


def marked(time_, check):
    if time_ is None:
        return "—"
    return fmt(time_) + ("" if check is None or check["ok"] else " !")


def adjconf_best(a: dict):
    """(time, label, check) of adjconf's best trajectory: fastest when present, else smoothed."""
    if a.get("check_fastest") is not None:
        return a["check_fastest"]["duration"], "fastest", a["check_fastest"]
    return a.get("smoothed_time"), "smoothed", a.get("check_smoothed")


def table(rows: list, grid_label: str) -> tuple[str, list]:
    head = (
        "| scene | chain (s) | smoothed (s) | fastest (s) | planning wall / CPU (s) | "
        "line + toppra (s) | RRT-Connect pipeline, best (s) | all seeds (s) | collocation limit (s) | "
        "adjconf / best pipeline | adjconf / limit |\n|---|---|---|---|---|---|---|---|---|---|---|\n"
    )
    lines, notes = [], []
    for r in rows:
        a, peers = r["adjconf"], r["peers"]
        line, rrt, col = peers["line"], peers["rrt"], peers.get("collocation")
        best_time, best_label, best_check = adjconf_best(a)
        fastest = marked(a["check_fastest"]["duration"], a["check_fastest"]) if a.get("check_fastest") else "n/a"
        line_cell = "collides" if line["collides"] else marked(line["time"], line["check"])
        rrt_best = rrt.get("best_time")
        seeds = ", ".join(marked(x["time"], x["check"]) for x in rrt["runs"])
        pipeline_best = min([x for x in [rrt_best, None if line["collides"] or not line["check"]["ok"] else line["time"]] if x is not None], default=None)
        limit = col["best"]["solution"]["duration"] if col and col.get("best") else None
        limit_cell = fmt(limit) + (" (cached)" if col and col.get("cached") else "") if limit else ("not run" if not col else "none verified")
        ratio_pipe = fmt(best_time / pipeline_best, 2) if best_time and pipeline_best else "—"
        ratio_limit = fmt(best_time / limit, 2) if best_time and limit else "—"
        if best_label != "fastest":
            ratio_pipe += " (smoothed)" if ratio_pipe != "—" else ""
            ratio_limit += " (smoothed)" if ratio_limit != "—" else ""
        lines.append(
            f"| {r['label']} | {marked(a.get('chain_time'), a.get('check_chain'))} | "
            f"{marked(a.get('smoothed_time'), a.get('check_smoothed'))} | {fastest} | "
            f"{a['planning_wall_s']:.2f} / {a['planning_cpu_s']:.2f} | {line_cell} | {fmt(rrt_best)} | {seeds} | "
            f"{limit_cell} | {ratio_pipe} | {ratio_limit} |"
        )
        for what, chk in (("chain", a.get("check_chain")), ("smoothed", a.get("check_smoothed")),
                          ("fastest", a.get("check_fastest")), ("line", line.get("check")),
                          *((f"RRT seed {x['seed']}", x["check"]) for x in rrt["runs"]),
                          ("collocation", col["best"]["check"] if col and col.get("best") else None)):
            if chk is not None and not chk["ok"]:
                notes.append(f"- {r['label']}, {what}: {'; '.join(chk['failures'])}")
        if not a.get("goal_reached"):
            notes.append(f"- {r['label']}: adjconf's plan did not reach the goal")
        if a.get("smoothing_used") is False:
            notes.append(f"- {r['label']}: adjconf's smoothed trajectory is the chain ({a.get('smoothing_status')})")
    text = f"**{grid_label}**\n\n" + head + "\n".join(lines) + "\n"
    if notes:
        text += "\n" + "\n".join(notes) + "\n"
    return text, notes


def checker_table(rows: list) -> str:
    """max |tau|/tau_max and min clearance of every checked trajectory (first grid)."""
    out = ["| scene | trajectory | T (s) | max abs(tau)/tau_max | min clearance (m) | pair | poses checked | verdict |",
           "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        a, peers = r["adjconf"], r["peers"]
        items = [("adjconf chain", a.get("check_chain")), ("adjconf smoothed", a.get("check_smoothed")),
                 ("adjconf fastest", a.get("check_fastest")), ("line + toppra", peers["line"].get("check"))]
        if peers["rrt"].get("best_seed") is not None:
            b = peers["rrt"]["best_seed"]
            items.append((f"RRT pipeline (seed {b})", peers["rrt"]["runs"][b]["check"]))
        col = peers.get("collocation")
        if col and col.get("best"):
            items.append(("collocation limit", col["best"]["check"]))
        for name, c in items:
            if c is None:
                continue
            clear = "—" if not np.isfinite(c["min_clearance"]) else f"{c['min_clearance']:.4f}"
            out.append(f"| {r['label']} | {name} | {c['duration']:.4f} | {c['torque_ratio']:.4f} | {clear} | "
                       f"{c['clearance_pair']} | {c['poses']} | {'ok' if c['ok'] else 'FAILS'} |")
    return "\n".join(out) + "\n"


# ---------------------------------------------------------------- main


def machine() -> str:
    cpu = platform.processor() or platform.machine()
    try:
        for line in Path("/proc/cpuinfo").read_text().splitlines():
            if line.startswith("model name"):
                cpu = line.split(":", 1)[1].strip()
                break
    except OSError:
        pass
    load = os.getloadavg()[0] if hasattr(os, "getloadavg") else float("nan")
    return (f"{cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, adjconf {adjconf.__version__}, "
            f"load average at start {load:.2f}, {datetime.datetime.now(datetime.timezone.utc):%Y-%m-%d %H:%M} UTC")


def main():
    parser = argparse.ArgumentParser(
        prog="python benches/bench_fastest.py",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    parser.add_argument("--scenes", default=",".join(SCENES),
                        help=f"comma-separated scene keys (default: all: {','.join(SCENES)})")
    parser.add_argument("--seeds", type=int, default=5, help="RRT-Connect seeds per scene, best reported (default 5)")
    parser.add_argument("--fine-grid", action="store_true",
                        help="also plan with cells=[8,6,6], neighbourhood=26 (a second table; the peers are shared)")
    parser.add_argument("--no-collocation", action="store_true",
                        help="do not solve the collocation problem (cached results are still shown, marked)")
    parser.add_argument("--cached", action="store_true",
                        help="take the collocation limit from the cache where present (its trajectories are "
                        "re-checked); adjconf and the two pipelines (a few minutes in all) are always run afresh")
    parser.add_argument("--intervals", type=int, default=160, help="collocation intervals N (default 160)")
    parser.add_argument("--out", default=str(RESULTS / "fastest"), help="output path without extension")
    parser.add_argument("--cache", default=str(CACHE), help=f"cache file (default {CACHE.relative_to(ROOT)})")
    args = parser.parse_args()

    scenes = [s.strip() for s in args.scenes.split(",") if s.strip()]
    unknown = [s for s in scenes if s not in SCENES]
    if unknown:
        parser.error(f"unknown scene(s) {unknown}; choose from {SCENES}")
    if args.seeds < 1:
        parser.error("--seeds must be >= 1")
    if not 20 <= args.intervals <= 1000:
        parser.error("--intervals must be in 20..1000")

    RESULTS.mkdir(parents=True, exist_ok=True)
    cache_path = Path(args.cache)
    header = machine()
    log(header)
    grids = [("4 × 3 × 3 cells, 6-neighbourhood (the scenario files)", {})]
    if args.fine_grid:
        grids.append(("8 × 6 × 6 cells, 26-neighbourhood", FINE))
    results = {"machine": header, "command": " ".join(sys.argv), "grids": {}}
    peers_by_scene = {}
    for scene in scenes:
        path = SCENARIOS / f"puma560_{scene}.toml"
        task = Task.from_scenario(path)
        log(f"[{scene}] peers")
        line = run_line(task)
        rrt = run_rrt(task, args.seeds)
        # Re-read per scene: another run may have cached other scenes meanwhile.
        cache = json.loads(cache_path.read_text()) if cache_path.exists() else {}
        cached = cache.get(scene, {})
        col = None
        if args.no_collocation or args.cached:
            if cached.get("collocation"):
                col = dict(cached["collocation"])
                col["cached"] = args.no_collocation  # shown without a new check
                col["from_cache"] = True
                if col.get("best") and args.cached and not args.no_collocation:
                    s = collocation.Solution.from_dict(col["best"]["solution"])
                    col["best"] = {"solution": col["best"]["solution"], "check": check_dict(check_trajectory(task, s.sample))}
        if col is None and not args.no_collocation:
            log(f"[{scene}] collocation")
            col = run_collocation(task, line, rrt, args.intervals)
        peers_by_scene[scene] = {"line": line, "rrt": rrt, "collocation": col}
        entry = strip_private({"line": line, "rrt": rrt, "collocation": col if col and not col.get("from_cache") else cached.get("collocation")})
        cache = json.loads(cache_path.read_text()) if cache_path.exists() else {}
        cache[scene] = entry
        cache_path.write_text(json.dumps(cache))
    for label, options in grids:
        rows = []
        for scene in scenes:
            task = Task.from_scenario(SCENARIOS / f"puma560_{scene}.toml")
            log(f"[{scene}] adjconf {options or 'scenario grid'}")
            a = run_adjconf(task, options)
            log(f"    chain {a.get('chain_time')}, smoothed {a.get('smoothed_time')}, fastest {a.get('fastest_time')} ({a.get('fastest_kind')})")
            rows.append({"scene": scene, "label": LABELS[scene], "adjconf": a, "peers": peers_by_scene[scene]})
        results["grids"][label] = rows
    md = [f"Machine: {header}\n", f"Command: `python benches/bench_fastest.py {' '.join(sys.argv[1:])}`\n"]
    kinds = {r["adjconf"].get("fastest_kind") for rows in results["grids"].values() for r in rows}
    md.append(f"adjconf trajectory in the ratio columns: {', '.join(sorted(k for k in kinds if k))}\n")
    for label, rows in results["grids"].items():
        text, _ = table(rows, label)
        md.append(text)
    first = next(iter(results["grids"].values()))
    md.append("**Independent check of every trajectory (first table's plans)**\n\n" + checker_table(first))
    text = "\n".join(md)
    print(text)
    out = Path(args.out)
    out.with_suffix(".md").write_text(text)
    out.with_suffix(".json").write_text(json.dumps(compact(strip_private(results)), indent=1, default=float))
    log(f"wrote {out.with_suffix('.md')} and {out.with_suffix('.json')}")


if __name__ == "__main__":
    main()
