"""The ``adjconf`` command line.

* ``adjconf demo`` — plans the built-in benchmarks (the PUMA 560 ones,
  then the UR5 and Panda ones with mesh hulls and self-collision) and
  prints the seed's Table 2 for each family, every returned trajectory
  re-checked densely, and the families' planning times against the
  PUMA's; then plans the centre-of-mass scene; writes reports and plots
  under ``--out`` (default ``adjconf-demo``).
* ``adjconf plan SCENARIO.toml [--out DIR]`` — adjacent-configuration
  planning of one scenario: report, trajectory CSVs (the chain of
  rest-to-rest cubics and the smoothed spline) and plots.
* ``adjconf cm SCENARIO.toml [--out DIR] [--continuous-crossing]`` —
  centre-of-mass-space planning of a planar scene: the strategies table,
  report and plots.
* ``adjconf sweep SWEEP.toml [--out DIR] [--workers N] [--ray [--address A]]``
  — plans every variation of a sweep file (docs/SWEEP.md) into
  ``DIR/results.csv`` (and ``results.parquet``), reports and summary plots;
  a rerun on the same ``--out`` skips the finished variations.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import sys
import tempfile

import numpy as np

import adjconf
from adjconf._json import json_safe

_TABLE_COLUMNS = [
    ("scenario", "{:<24}"),
    ("attempts", "{:>8}"),
    ("converged", "{:>9}"),
    ("conv. %", "{:>8.1f}"),
    ("motion t (s)", "{:>12.4f}"),
    ("solve (ms)", "{:>10.2f}"),
    ("nodes", "{:>7}"),
    ("goal", "{:>5}"),
    ("connections", "{:>11}"),
    ("plan (s)", "{:>9.2f}"),
    ("solves/s", "{:>9.0f}"),
    ("path t (s)", "{:>10.4f}"),
    ("smooth t (s)", "{:>12.4f}"),
    ("fastest t (s)", "{:>13.4f}"),
]


def table2(rows):
    """The seed's Table 2 (and more) for a list of ``(name, report)``."""
    header = " ".join(fmt.replace(".1f", "").replace(".4f", "").replace(".2f", "").replace(".0f", "").format(name)
                      for name, fmt in _TABLE_COLUMNS)
    lines = [header, "-" * len(header)]
    for name, r in rows:
        values = [name, r["attempts"], r["converged"], r["convergence_percent"], r["mean_motion_time"],
                  1e3 * r["mean_solve_seconds"], f"{r['nodes_configured']}/{r['nodes']}",
                  "yes" if r["goal_reached"] else "no", r["connections"], r["planning_seconds"],
                  r["solves_per_second"], r["path_time"] if r["goal_reached"] else float("nan"),
                  r["smoothed_path_time"] if r["goal_reached"] else float("nan"),
                  r["fastest_time"] if r["goal_reached"] else float("nan")]
        lines.append(" ".join(fmt.format(v) for (_, fmt), v in zip(_TABLE_COLUMNS, values)))
    return "\n".join(lines)



def _write_trajectory(path, traj):
    n = traj["q"].shape[1]
    header = ["t"] + [f"{k}{j + 1}" for k in ("q", "qd", "qdd", "tau") for j in range(n)]
    data = np.column_stack([traj["t"], traj["q"], traj["qd"], traj["qdd"], traj["tau"]])
    np.savetxt(path, data, delimiter=",", header=",".join(header), comments="")


def write_plan_outputs(scenario, plan, out_dir, plots=True):
    """Writes ``report.json``, ``trajectory.csv`` (the chain of rest-to-rest
    cubics: t, q, qd, qdd, τ), ``trajectory_smoothed.csv`` (the smoothed
    trajectory, same columns), ``trajectory_fastest.csv`` (the fastest
    trajectory) and the plots ``joints.png``, ``joints_smoothed.png``,
    ``joints_fastest.png`` and ``grid.png`` into ``out_dir``."""
    os.makedirs(out_dir, exist_ok=True)
    report = dict(plan.report)
    report["scenario"] = scenario.name
    report["path"] = plan.path
    report["path_edge_times"] = plan.path_edge_times.tolist()
    report["smoothed_knot_times"] = plan.smoothed_knot_times.tolist()
    report["smoothing"] = plan.smoothing
    report["fastest"] = plan.fastest
    report["failed_attempts"] = [
        {k: a[k] for k in ("from", "to", "level", "status", "iterations")} for a in plan.attempts if not a["converged"]
    ]
    with open(os.path.join(out_dir, "report.json"), "w") as f:
        json.dump(json_safe(report), f, indent=2)
    if plan.path:
        _write_trajectory(os.path.join(out_dir, "trajectory.csv"), plan.trajectory(0.002))
        _write_trajectory(os.path.join(out_dir, "trajectory_smoothed.csv"), plan.trajectory(0.002, kind="smoothed"))
        _write_trajectory(os.path.join(out_dir, "trajectory_fastest.csv"), plan.trajectory(0.001, kind="fastest"))
        if plots:
            import matplotlib

            matplotlib.use("Agg")
            from adjconf import plot

            figures = plot.plan_figures(plan, obstacles=scenario.obstacles, robot=scenario.robot, out_dir=out_dir)
            import matplotlib.pyplot as plt

            for fig in figures.values():
                plt.close(fig)


def _plan_one(scenario, out_dir, threads, plots=True, progress=True):
    options = {"progress": progress}
    if threads is not None:
        options["threads"] = threads
    plan = scenario.plan(**options)
    if out_dir:
        write_plan_outputs(scenario, plan, out_dir, plots=plots)
    return plan


# Most worker threads (as adjconf.planning's limit): more than the cores is
# no faster and each thread reserves a stack.
MAX_THREADS = 1024


def _threads(text):
    """``--threads``: an integer in ``[0, MAX_THREADS]`` (0 = all cores)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
    if not 0 <= value <= MAX_THREADS:
        raise argparse.ArgumentTypeError(f"must be between 0 (all cores) and {MAX_THREADS}, got {value}")
    return value


class OutputFolderError(adjconf.errors.InvalidInputError):
    """The output folder cannot be created or written."""


def check_output_folder(path):
    """Creates ``path`` if needed and checks that a file can be written in
    it, before any planning: a plan that cannot be saved is time lost."""
    try:
        os.makedirs(path, exist_ok=True)
        with tempfile.NamedTemporaryFile(dir=path, prefix=".adjconf-write-test-"):
            pass
    except OSError as e:
        raise OutputFolderError(f"--out {path}: cannot write there ({e.strerror or e})") from None


def cmd_plan(args) -> int:
    scenario = adjconf.Scenario.load(args.scenario)
    out = args.out or "adjconf-out"
    check_output_folder(out)
    plan = _plan_one(scenario, out, args.threads)
    print(table2([(scenario.name, plan.report)]))
    for warning in plan.report.get("warnings", []):
        print(f"warning: {warning}")
    failures = plan.report["failures"]
    if failures:
        print("\nattempts that did not converge, by reason:")
        for reason, count in failures:
            print(f"  {count:4d}  {reason}")
    if plan.path:
        print(f"\nsmoothed trajectory: {plan.report['smoothing_status']}")
        print(f"fastest trajectory: {plan.report['fastest_status']}")
    print(f"\nwrote {out}/report.json" + (", trajectory.csv, trajectory_smoothed.csv, trajectory_fastest.csv, "
                                          "joints.png, joints_smoothed.png, joints_fastest.png, grid.png"
                                          if plan.path else ""))
    return 0 if plan.report["goal_reached"] else 1


def _cm_table(result):
    lines = [f"{'strategy':<12}{'feasible':>9}{'peak force (N)':>16}{'segment times (s)':>22}{'C (m)':>18}{'tangent (m/s)':>15}"]
    for s in result.strategies:
        times = ", ".join(f"{t:.3f}" for t in (s.segment_times or []))
        c = s.switch_point
        c_text = f"({c[0]:.2f}, {c[1]:.2f})" if c is not None else "-"
        v = s.tangent_speed
        lines.append(f"{s.name:<12}{'yes' if s.feasible else 'no':>9}{s.peak_force:>16.3f}{times:>22}{c_text:>18}"
                     f"{(f'{v:.2f}' if v is not None else '-'):>15}")
    best = result.best
    lines.append(f"best: {best.name} ({best.peak_force:.3f} N)" if best is not None else "best: none (no feasible strategy)")
    return "\n".join(lines)


def cmd_cm(args) -> int:
    from adjconf import cmspace

    scenario = adjconf.Scenario.load(args.scenario)
    out = args.out or "adjconf-out"
    check_output_folder(out)
    options = {"continuous_crossing": True} if args.continuous_crossing else None
    result = cmspace.plan(scenario, options=options)
    print(f"{scenario.name}: centre-of-mass-space strategies")
    print(_cm_table(result))
    import matplotlib

    matplotlib.use("Agg")
    cmspace.write_report(result, out)
    print(f"\nwrote {out}/report.json and the CM-space figures")
    return 0 if result.best is not None else 1


# The adjacent-configuration benchmark families of ``adjconf demo``: the
# built-in scenarios whose name starts with the prefix, and a title.
DEMO_FAMILIES = [
    ("puma560", "Adjacent configurations on the PUMA 560 (the seed's Table 2, and more)"),
    ("ur5", "UR5: mesh hulls, self-collision (SRDF), URDF limits"),
    ("panda", "Panda (7 joints): mesh hulls, self-collision (SRDF), URDF limits"),
]

# Largest joint step (rad, any joint) between two poses of the dense re-check.
DENSE_STEP = 1e-3


def dense_recheck(scenario, plan, step=DENSE_STEP):
    """The smallest clearance (m) of each returned trajectory (``chain``,
    ``smoothed``, ``fastest``) over poses no more than ``step`` rad apart in
    any joint, each pose checked by the full clearance query (every part
    against every obstacle and every self-collision pair); ``{}`` without a
    path. A trajectory the plan does not use is left out."""
    out = {}
    if not plan.path:
        return out
    kinds = ["chain", "smoothed"] + (["fastest"] if plan.report.get("fastest_time") is not None else [])
    for kind in kinds:
        if kind == "smoothed" and plan.report.get("smoothing_status") != "used":
            continue
        traj = plan.trajectory(0.002, kind=kind)
        duration = float(traj["t"][-1])
        speed = float(np.max(np.abs(traj["qd"]))) if len(traj["t"]) else 0.0
        count = max(2, int(math.ceil(duration * speed / (0.5 * step))) + 1)
        dense = plan.trajectory(duration / (count - 1), kind=kind)["q"]
        if len(dense) > 1 and float(np.max(np.abs(np.diff(dense, axis=0)))) > step:
            raise RuntimeError(f"dense re-check of {kind}: poses more than {step} rad apart")
        # A scene without pairs (no obstacles, no self pairs) clears by +inf.
        out[kind] = min((float(np.min(d, initial=math.inf)) for d in
                         (scenario.clearances(q)["distance"] for q in dense)), default=math.inf)
    return out


def cmd_demo(args) -> int:
    """Plans every built-in benchmark family and prints Table 2 for each,
    the dense re-checks and the planning times; then the CM scene."""
    out = args.out
    check_output_folder(out)
    builtin = adjconf.Scenario.builtin()
    family_seconds = {}
    ok = True
    for prefix, title in DEMO_FAMILIES:
        rows, checks = [], []
        for name in sorted(n for n in builtin if n.startswith(prefix)):
            scenario = adjconf.Scenario.from_toml(builtin[name])
            print(f"planning {scenario.name} ...", file=sys.stderr)
            plan = _plan_one(scenario, os.path.join(out, name), args.threads, plots=True, progress=True)
            rows.append((scenario.name, plan.report))
            checks.append((scenario.name, dense_recheck(scenario, plan)))
        if not rows:
            continue
        family_seconds[prefix] = [r["planning_seconds"] for _, r in rows]
        print(f"\n{title}:\n")
        print(table2(rows))
        print(f"\ndense re-check (poses <= {DENSE_STEP:g} rad apart, every pair): smallest clearance (m)")
        for name, c in checks:
            text = ", ".join(f"{k} {v:+.4f}" for k, v in c.items()) or "no path"
            print(f"  {name:<24} {text}")
            ok &= all(v >= -1e-6 for v in c.values())
    if "puma560" in family_seconds:
        puma = family_seconds["puma560"]
        puma_mean = sum(puma) / len(puma)
        print(f"\nplanning time per scenario (mean): puma560 {puma_mean:.2f} s", end="")
        for prefix, seconds in family_seconds.items():
            if prefix != "puma560":
                mean = sum(seconds) / len(seconds)
                print(f", {prefix} {mean:.2f} s ({mean / puma_mean:.1f}x)", end="")
        print()
    if "doggett_table" in builtin:
        from adjconf import cmspace
        import matplotlib

        matplotlib.use("Agg")
        scenario = adjconf.Scenario.from_toml(builtin["doggett_table"])
        result = cmspace.plan(scenario)
        print(f"\nCentre-of-mass space, {scenario.name} (seed: inner 26.8 N, outer 23.2 N on its own scene):\n")
        print(_cm_table(result))
        cmspace.write_report(result, os.path.join(out, "doggett_table"))
    print(f"\nreports, trajectories and plots written under {out}/")
    if not ok:
        print("adjconf: error: a dense re-check found a collision", file=sys.stderr)
        return 1
    return 0


def cmd_sweep(args) -> int:
    """Plans a sweep file's variations; exit 0 when none is an error row."""
    out = args.out or "adjconf-sweep"
    result = adjconf.sweep(args.sweep, out, backend="ray" if args.ray else "local", workers=args.workers,
                           address=args.address, chunk=args.chunk, plots=not args.no_plots, metric=args.metric)
    errors = sum(r["status"] == "error" for r in result.rows)
    print(f"{len(result.rows)} variations ({result.skipped} already in the table, {result.planned} planned now): "
          f"{len(result.rows) - result.failed} ok, {result.failed - errors} without a solution, {errors} errors")
    for note in result.notes:
        print(note)
    files = [result.csv] + ([result.parquet] if result.parquet else []) + result.plots
    print("wrote " + ", ".join(files) + f" and the reports under {os.path.join(out, 'reports')}")
    return 0 if errors == 0 else 1


def main(argv=None) -> int:
    """Entry point of the ``adjconf`` command."""
    parser = argparse.ArgumentParser(prog="adjconf", description=adjconf.__doc__.splitlines()[0])
    parser.add_argument("--version", action="version", version=adjconf.__version__)
    sub = parser.add_subparsers(dest="command", required=True)
    p = sub.add_parser("demo", help="plan the built-in benchmarks and print the seed's Table 2")
    p.add_argument("--out", default="adjconf-demo", help="output folder (default: adjconf-demo)")
    p.add_argument("--threads", type=_threads, default=None, help="worker threads (default: all cores)")
    p.set_defaults(run=cmd_demo)
    p = sub.add_parser("plan", help="adjacent-configuration planning of a scenario file")
    p.add_argument("scenario", help="scenario file (TOML)")
    p.add_argument("--out", default=None, help="output folder (default: adjconf-out)")
    p.add_argument("--threads", type=_threads, default=None, help="worker threads (default: all cores)")
    p.set_defaults(run=cmd_plan)
    p = sub.add_parser("cm", help="centre-of-mass-space planning of a planar scenario file")
    p.add_argument("scenario", help="scenario file (TOML) with a [cm_task]")
    p.add_argument("--out", default=None, help="output folder (default: adjconf-out)")
    p.add_argument("--continuous-crossing", action="store_true",
                   help="joint velocities continuous through the boundary point (costs peak force)")
    p.set_defaults(run=cmd_cm)
    p = sub.add_parser("sweep", help="plan every variation of a sweep file into one results table")
    p.add_argument("sweep", help="sweep file (TOML, docs/SWEEP.md)")
    p.add_argument("--out", default=None, help="output folder, resumed if it holds this sweep (default: adjconf-sweep)")
    p.add_argument("--workers", type=int, default=None, help="worker processes / Ray CPUs (default: all cores)")
    p.add_argument("--ray", action="store_true", help="run on Ray (pip install 'adjconf[ray]')")
    p.add_argument("--address", default=None, help="Ray cluster address (default: a local Ray instance)")
    p.add_argument("--chunk", type=int, default=None, help="variations per task (default: 1 locally, automatic on Ray)")
    p.add_argument("--metric", default=None, help="column the summary plots show (default: fastest_time)")
    p.add_argument("--no-plots", action="store_true", help="write no summary plots")
    p.set_defaults(run=cmd_sweep)
    args = parser.parse_args(argv)
    try:
        return args.run(args)
    except KeyboardInterrupt:
        # Ctrl-C: the planner stopped; the conventional exit status of SIGINT.
        print("\nadjconf: interrupted", file=sys.stderr)
        return 130
    except adjconf.errors.AdjconfError as e:
        print(f"adjconf: error: {e}", file=sys.stderr)
        return 2
    except OSError as e:
        print(f"adjconf: error: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
