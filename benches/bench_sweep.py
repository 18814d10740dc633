"""Scenario sweeps: engine overhead, Ray scaling, and a node dying mid-sweep.

Usage:
    python benches/bench_sweep.py                 # overhead, ray, cluster
    python benches/bench_sweep.py --parts fixed --repeats 5 [--before DIR]
    python benches/bench_sweep.py --parts overhead,ray --variations 12
    python benches/bench_sweep.py --parts cluster --cluster-variations 200

Needs pyarrow and ray (pip install 'adjconf[ray]'). The variations move the
sphere of the PUMA 560 sphere benchmark (built-in ``puma560_sphere``) over
a grid of centres (x from 0.36 to 0.72 m, y from -0.50 to -0.38 m, where
every variation plans; -0.50 to -0.26 m for the 200 of ``cluster``).

overhead  a script calling ``adjconf.sweep`` with 1 local worker against a
          script with a plain loop (``Scenario.from_toml`` +
          ``plan(threads=1)``) over the same variations, the full pipeline
          (fastest stage on); each a fresh interpreter, as a user starts
          them. Wall and CPU time (the script's plus its children's,
          ``resource.getrusage``), and the sweep rows' own ``cpu_seconds``
          (the part spent per variation; the loop script times its plans
          the same way), and from them the sweep's CPU outside its plans
          less the loop's (``overhead_cpu``: the fixed cost the sweep adds
          at equal plan cost); the runs alternate loop/sweep
          ``--repeats`` times so that a change of the machine's load hits
          both (``--no-plots-too``: and the sweep with ``plots=False``).
fixed     the CPU a sweep spends beyond its plans and adjconf's import
          (worker start, table, Parquet, plots), from sweeps of 4 variations
          that are rows at once (goal in collision): no plan noise.
ray       throughput (variations / s of wall time) of the Ray backend on a
          local instance with 1 CPU and with 2 CPUs, same variations, after
          a warm-up task per CPU (worker processes started and adjconf
          imported); the summed per-variation CPU time (``cpu_seconds``
          column) against the wall time shows how much of the second core
          the machine's other load left, the summed per-variation wall
          time (``seconds``) against it how many plans ran at once.
cluster   ``ray.cluster_utils.Cluster`` with a head of 0 CPUs and two worker
          nodes of 1 CPU; one worker node is killed (not gracefully) when
          half the rows are in; every row must be present and equal
          (every column but the measured times) to the local sweep's.
          Fastest stage off here, to keep 200 plans short.

Writes benches/results/sweep.json and prints the numbers.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import resource
import shutil
import sys
import tempfile
import time

import adjconf
from adjconf.sweep_run import TIMING_COLUMNS, read_table

SPHERE_LINE = "center = [0.54, -0.32, 0.57]"


def spec(xs, ys, fastest):
    return {
        "name": "sphere-position",
        "base": "builtin:puma560_sphere",
        "options": {} if fastest else {"fastest": False},
        "axis": [
            {"key": "obstacle[0].center[0]", "name": "x", "values": xs},
            {"key": "obstacle[0].center[1]", "name": "y", "values": ys},
        ],
    }


def grid(n):
    """About n obstacle centres: columns x 3 rows where every start and goal
    is free (each variation plans), or 20 x 10 over a larger area where some
    goals collide (those rows are "infeasible" at once) for 200."""
    if n == 200:
        nx, ny, y0, y1 = 20, 10, -0.50, -0.26
    else:
        nx, ny, y0, y1 = max(1, -(-n // 3)), 3, -0.50, -0.38
    xs = [round(0.36 + 0.36 * i / max(1, nx - 1), 4) for i in range(nx)]
    ys = [round(y0 + (y1 - y0) * j / max(1, ny - 1), 4) for j in range(ny)]
    return xs, ys


def cpu_now():
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def timed_sweep(sp, out, **kw):
    shutil.rmtree(out, ignore_errors=True)
    t0, c0 = time.perf_counter(), cpu_now()
    result = adjconf.sweep(sp, out, progress=False, plots=False, **kw)
    return time.perf_counter() - t0, cpu_now() - c0, result


LOOP_SCRIPT = """
import json, sys, time, adjconf
xs, ys = json.loads(sys.argv[1]), json.loads(sys.argv[2])
text = adjconf.Scenario.builtin()["puma560_sphere"]
plans_cpu = 0.0
for x in xs:
    for y in ys:
        c0 = time.process_time()
        s = adjconf.Scenario.from_toml(text.replace({line!r}, f"center = [{{x!r}}, {{y!r}}, 0.57]"))
        s.plan(threads=1, progress=False)
        plans_cpu += time.process_time() - c0
print(json.dumps({{"plans_cpu": plans_cpu}}))
""".format(line=SPHERE_LINE)

SWEEP_SCRIPT = """
import json, sys, adjconf
from multiprocessing import forkserver
if __name__ == "__main__":
    workers = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    adjconf.sweep(json.loads(sys.argv[1]), sys.argv[2], workers=workers, progress=False, plots=sys.argv[3] == "plots")
    # A fork server is not waited for at exit, and then neither its CPU nor
    # its workers' would count as this process's children's: stop it.
    forkserver._forkserver._stop()
"""


def run_script(script, *args, path=None):
    """Wall and CPU time (its own and its waited-for children's) of a fresh
    interpreter (``path``: a folder put first on its PYTHONPATH)."""
    import subprocess

    env = dict(os.environ, PYTHONPATH=path) if path else None
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    t0 = time.perf_counter()
    done = subprocess.run([sys.executable, "-c", script, *args], check=True, stdout=subprocess.PIPE, text=True,
                          env=env)
    wall = time.perf_counter() - t0
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    run_script.stdout = done.stdout
    return wall, (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)


def part_overhead(n, repeats, tmp, no_plots=False, before=None):
    """End to end, each run a fresh interpreter as a user would start it: a
    script with the plain loop against a script calling adjconf.sweep
    (1 worker, plots and Parquet on; with ``no_plots`` also the same sweep
    with ``plots=False``)."""
    xs, ys = grid(n)
    sp = spec(xs, ys, True)
    runs = []
    def sweep_run(k, plots, path=None):
        out = os.path.join(tmp, f"overhead{k}-{plots}{'-before' if path else ''}")
        shutil.rmtree(out, ignore_errors=True)
        wall, cpu = run_script(SWEEP_SCRIPT, json.dumps(sp), out, plots, path=path)
        rows = read_table(out)
        return wall, cpu, sum(float(r["cpu_seconds"]) for r in rows), rows

    for k in range(repeats):
        lw, lc = run_script(LOOP_SCRIPT, json.dumps(xs), json.dumps(ys))
        plans_cpu = json.loads(run_script.stdout)["plans_cpu"]
        sw, sc, rows_cpu, rows = sweep_run(k, "plots")
        # What each process spends outside its plans: the loop's interpreter
        # start and adjconf import; the sweep's the same plus its own fixed
        # cost. Their difference is the sweep's overhead at equal plan cost
        # (the plans' own CPU varies by several % between runs on a loaded
        # machine, more than the overhead being measured).
        loop_fixed, sweep_fixed = lc - plans_cpu, sc - rows_cpu
        run = {"loop_wall": lw, "loop_cpu": lc, "loop_plans_cpu": plans_cpu, "sweep_wall": sw, "sweep_cpu": sc,
               "sweep_rows_cpu": rows_cpu, "wall_ratio": sw / lw, "cpu_ratio": sc / lc,
               "loop_fixed_cpu": loop_fixed, "sweep_fixed_cpu": sweep_fixed,
               "overhead_cpu": sweep_fixed - loop_fixed, "overhead_ratio": 1 + (sweep_fixed - loop_fixed) / lc}
        print(f"  overhead run {k}: loop {lw:.2f} s wall / {lc:.2f} s CPU (plans {plans_cpu:.2f} s), "
              f"sweep(1 worker) {sw:.2f} s / {sc:.2f} s (rows {rows_cpu:.2f} s CPU) -> wall x{sw / lw:.3f}, "
              f"CPU x{sc / lc:.3f}; outside the plans: loop {loop_fixed:.2f} s, sweep {sweep_fixed:.2f} s -> "
              f"overhead {sweep_fixed - loop_fixed:.2f} s = x{run['overhead_ratio']:.3f}", flush=True)
        # The same sweep without plots, and main's sweep (--before), each
        # as `<prefix>_*` keys of the run.
        variants = [("no_plots", "no-plots", None, "the same sweep with plots=False")] if no_plots else []
        if before:
            variants.append(("before", "plots", before, f"the sweep of --before {before}"))
        for prefix, plots, path, label in variants:
            w, c, r_cpu, _ = sweep_run(k, plots, path)
            overhead = (c - r_cpu) - loop_fixed
            run.update({f"{prefix}_wall": w, f"{prefix}_cpu": c, f"{prefix}_rows_cpu": r_cpu,
                        f"{prefix}_cpu_ratio": c / lc, f"{prefix}_overhead_cpu": overhead,
                        f"{prefix}_overhead_ratio": 1 + overhead / lc})
            print(f"    {label}: {w:.2f} s wall / {c:.2f} s CPU (rows {r_cpu:.2f} s) "
                  f"-> CPU x{c / lc:.3f}; overhead {overhead:.2f} s = x{1 + overhead / lc:.3f}", flush=True)
        runs.append(run)
    statuses = [r["status"] for r in rows]

    def median(key):
        return sorted(r[key] for r in runs)[len(runs) // 2]

    record = {"variations": len(xs) * len(ys), "ok": statuses.count("ok"), "infeasible": statuses.count("infeasible"),
              "runs": runs, "median_wall_ratio": median("wall_ratio"), "median_cpu_ratio": median("cpu_ratio"),
              "median_loop_cpu_per_variation": median("loop_cpu") / (len(xs) * len(ys))}
    record["median_overhead_cpu"] = median("overhead_cpu")
    record["median_overhead_ratio"] = median("overhead_ratio")
    if before:
        record["before"] = before
        record["median_before_overhead_ratio"] = median("before_overhead_ratio")
        record["median_before_overhead_cpu"] = median("before_overhead_cpu")
    if no_plots:
        record["median_no_plots_cpu_ratio"] = median("no_plots_cpu_ratio")
        record["median_no_plots_overhead_ratio"] = median("no_plots_overhead_ratio")
    return record


BASE_SCRIPT = "import adjconf"


def part_fixed(repeats, tmp, before=None):
    """The fixed cost of a sweep apart from its plans: fresh interpreters
    running a sweep of 4 variations whose goal is in collision (each row is
    "infeasible" at load, a few ms), with 1 worker (plots on and off) and
    with 2 (plots off), against one that only imports adjconf. CPU of the sweep script less its rows' CPU less
    the import's = what a sweep adds per run (worker start, table, Parquet,
    plots), without the plans' run-to-run noise."""
    sp = {"name": "sphere-position", "base": "builtin:puma560_sphere", "options": {}, "axis": [
        {"key": "obstacle[0].center[0]", "name": "x", "values": [0.62, 0.66]},
        {"key": "obstacle[0].center[1]", "name": "y", "values": [-0.27, -0.26]}]}
    variants = [("sweep", None, "plots", 1), ("sweep, plots=False", None, "no-plots", 1),
                ("sweep, plots=False, 2 workers", None, "no-plots", 2)]
    if before:
        variants += [("before: sweep", before, "plots", 1), ("before: sweep, plots=False", before, "no-plots", 1),
                     ("before: sweep, plots=False, 2 workers", before, "no-plots", 2)]
    runs = []
    for k in range(repeats):
        _, base = run_script(BASE_SCRIPT)
        run = {"import_adjconf_cpu": base}
        for name, path, plots, workers in variants:
            out = os.path.join(tmp, f"fixed{k}-{len(run)}")
            shutil.rmtree(out, ignore_errors=True)
            _, cpu = run_script(SWEEP_SCRIPT, json.dumps(sp), out, plots, str(workers), path=path)
            rows = read_table(out)
            assert [r["status"] for r in rows] == ["infeasible"] * 4, [r["status"] for r in rows]
            run[name] = cpu - sum(float(r["cpu_seconds"]) for r in rows) - base
        print(f"  fixed run {k}: import adjconf {base:.2f} s CPU; beyond it: "
              + ", ".join(f"{name} {run[name]:.2f} s" for name, _, _, _ in variants), flush=True)
        runs.append(run)
    medians = {name: sorted(r[name] for r in runs)[len(runs) // 2] for name, _, _, _ in variants}
    return {"runs": runs, "median_fixed_cpu": medians, "before": before}


def part_ray(n, tmp):
    import ray

    xs, ys = grid(n)
    sp = spec(xs, ys, True)
    out = {}
    for cpus in (1, 2):
        ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False)
        try:
            @ray.remote(num_cpus=1)
            def warm():
                import adjconf  # noqa: F401

                return os.getpid()

            ray.get([warm.remote() for _ in range(cpus)])
            wall, _, result = timed_sweep(sp, os.path.join(tmp, f"ray{cpus}"), backend="ray", chunk=1)
        finally:
            ray.shutdown()
        cpu = sum(r["cpu_seconds"] for r in result.rows)
        busy = sum(r["seconds"] for r in result.rows)
        out[cpus] = {"wall": wall, "throughput": len(result.rows) / wall, "worker_cpu": cpu,
                     "cpu_per_wall": cpu / wall, "plans_in_flight": busy / wall}
        print(f"  ray {cpus} CPU(s): {wall:.2f} s wall, {len(result.rows) / wall:.3f} variations/s, "
              f"worker CPU {cpu:.2f} s ({cpu / wall:.2f} cores busy), {busy / wall:.2f} plans in flight on average",
              flush=True)
    return {"variations": len(xs) * len(ys), "one": out[1], "two": out[2],
            "speedup": out[2]["throughput"] / out[1]["throughput"]}


def part_cluster(n, tmp):
    import ray
    from ray.cluster_utils import Cluster

    xs, ys = grid(n)
    sp = spec(xs, ys, False)
    lw, lc, local = timed_sweep(sp, os.path.join(tmp, "cluster-local"), workers=2)
    print(f"  local reference: {len(local.rows)} rows in {lw:.1f} s", flush=True)
    cluster = Cluster(initialize_head=True, head_node_args={"num_cpus": 0})
    victim = cluster.add_node(num_cpus=1)
    cluster.add_node(num_cpus=1)
    killed = {}
    try:
        ray.init(address=cluster.address, log_to_driver=False)
        cluster.wait_for_nodes()
        total = len(xs) * len(ys)

        def kill_halfway(state):
            if state["done"] >= total // 2 and not killed:
                cluster.remove_node(victim, allow_graceful=False)
                killed.update(done=state["done"], elapsed=state["elapsed"])

        t0 = time.perf_counter()
        result = adjconf.sweep(sp, os.path.join(tmp, "cluster-ray"), backend="ray", chunk=1,
                               progress=kill_halfway, plots=False)
        wall = time.perf_counter() - t0
    finally:
        ray.shutdown()
        cluster.shutdown()

    def strip(rows):
        return [{k: v for k, v in r.items() if k not in TIMING_COLUMNS} for r in rows]

    a, b = strip(read_table(local.out)), strip(read_table(result.out))
    equal = a == b
    statuses = [r["status"] for r in result.rows]
    print(f"  cluster: {len(result.rows)} rows in {wall:.1f} s, node killed at {killed.get('done')} rows "
          f"({killed.get('elapsed', 0):.1f} s); every row equal to the local table: {equal}", flush=True)
    return {"variations": total, "rows": len(result.rows), "ok": statuses.count("ok"),
            "infeasible": statuses.count("infeasible"), "killed_at_rows": killed.get("done"),
            "killed_at_seconds": killed.get("elapsed"), "wall": wall, "local_wall": lw, "equal_to_local": equal}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--parts", default="overhead,ray,cluster")
    ap.add_argument("--variations", type=int, default=12, help="variations of the overhead and Ray parts")
    ap.add_argument("--cluster-variations", type=int, default=200)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--no-plots-too", action="store_true",
                    help="overhead: also time the sweep with plots=False in each run")
    ap.add_argument("--before", default=None,
                    help="overhead: also time the sweep of the adjconf package in this folder (put first on "
                         "PYTHONPATH), e.g. a copy of an earlier version, in each run")
    ap.add_argument("--json", default=os.path.join(os.path.dirname(__file__), "results", "sweep.json"))
    args = ap.parse_args()
    parts = args.parts.split(",")
    record = {"date": time.strftime("%Y-%m-%d %H:%M UTC", time.gmtime()), "machine": platform.processor() or
              platform.machine(), "cores": os.cpu_count(), "load_before": os.getloadavg(),
              "python": sys.version.split()[0], "adjconf": adjconf.__version__}
    tmp = tempfile.mkdtemp(prefix="adjconf-bench-sweep-")
    try:
        if "overhead" in parts:
            print("overhead: sweep with 1 worker vs a plain loop", flush=True)
            record["overhead"] = part_overhead(args.variations, args.repeats, tmp, args.no_plots_too, args.before)
        if "fixed" in parts:
            print("fixed: a sweep's CPU beyond its plans and adjconf's import", flush=True)
            record["fixed"] = part_fixed(args.repeats, tmp, args.before)
        if "ray" in parts:
            print("ray: 1 vs 2 CPUs", flush=True)
            record["ray"] = part_ray(args.variations, tmp)
        if "cluster" in parts:
            print(f"cluster: {args.cluster_variations} variations, a node killed halfway", flush=True)
            record["cluster"] = part_cluster(args.cluster_variations, tmp)
    finally:
        shutil.rmtree(tmp, ignore_errors=True)
    record["load_after"] = os.getloadavg()
    os.makedirs(os.path.dirname(args.json), exist_ok=True)
    with open(args.json, "w") as f:
        json.dump(record, f, indent=2)
    print(json.dumps(record, indent=2))


if __name__ == "__main__":
    main()
