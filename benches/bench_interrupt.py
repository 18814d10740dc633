"""How long after Ctrl-C each long call returns (the target: under 1 s).

Usage: python benches/bench_interrupt.py [--repeat 3] [--after 2.0] [--fastest-only]

Each case runs in a child process that starts a call taking minutes, gets
SIGINT after ``--after`` seconds, and reports the time from the signal to
the ``KeyboardInterrupt`` caught in the child (both read the same wall
clock; process start-up is not counted). The CLI case measures the whole process: signal to exit.

The fastest-stage case aims the signal at the plan's last stage: the child
plans puma560_sphere once to learn how long the graph and smoothing stages
take (``planning_seconds + smoothing_seconds``) and how long the fastest
stage takes, then plans again; the parent sends SIGINT at that offset plus
a fraction (0.2, 0.5, 0.8) of the fastest stage, so the signal lands in its
SQP (early) or its candidates' timing and verification (late).
"""

from __future__ import annotations

import argparse
import json
import signal
import statistics
import subprocess
import sys
import tempfile
import textwrap
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
FREE = ROOT / "crates" / "adjconf-core" / "data" / "scenarios" / "puma560_free.toml"
CM_TASK = dict(obstacles=[[[5, -1], [8, -1], [8, -0.2], [5, -0.2]]], start=(-1.04, 1.43), goal_point=(6.0, 0.6),
               goal_parity="elbow-up")

def _default_sigint():
    """A benchmark started in the background inherits SIGINT ignored, and
    Python keeps it so: give each child the default back."""
    signal.signal(signal.SIGINT, signal.SIG_DFL)


CASES = {
    # Repeated: one plan of this grid takes about a second on a quiet machine.
    "Scenario.plan (13x10x10 cells)": (f"sc = adjconf.Scenario.load({str(FREE)!r})\nfor _ in range(1000):\n"
                                       "    sc.plan(cells=[12, 9, 9], fastest=False)"),
    "cmspace.plan (budget 2000, 50 starts)": f"cmspace.plan(**{CM_TASK!r}, duration=1.0, options={{'budget': 2000, 'starts': 50}})",
    "time_optimal_line (100000 grid points, loop)": (
        "r = adjconf.Robot.preset('puma560')\nfor _ in range(10**6):\n"
        "    r.time_optimal_line(np.zeros(6), np.full(6, 0.3), grid_points=100000, check_per_interval=2)"),
    "Robot.rnea_derivatives (1e6 states)": (
        "r = adjconf.Robot.preset('puma560')\nq = np.zeros((1_000_000, 6))\n"
        "for _ in range(100):\n    r.rnea_derivatives(q, q, q)"),
}

CHILD = """
import time, numpy as np, adjconf
from adjconf import cmspace
print("ready", flush=True)
try:
{body}
    print("finished")
except KeyboardInterrupt:
    print("caught", time.time())
"""


def run_case(body: str, after: float) -> float:
    """Seconds from the parent's SIGINT to the child's ``except`` (one wall clock)."""
    code = CHILD.format(body=textwrap.indent(body, "    "))
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=_default_sigint)
    child.stdout.readline()
    time.sleep(after)
    sent = time.time()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=120)
    for line in out.splitlines():
        if line.startswith("caught"):
            return float(line.split()[1]) - sent
    raise RuntimeError(f"no interrupt reported: {out} {err[-500:]}")


SPHERE = ROOT / "crates" / "adjconf-core" / "data" / "scenarios" / "puma560_sphere.toml"
FASTEST_CHILD = """
import time, adjconf
sc = adjconf.Scenario.load({scenario!r})
r = sc.plan().report
print("calibrated", r["planning_seconds"] + r["smoothing_seconds"], r["fastest_seconds"], flush=True)
try:
    for _ in range(100):
        print("start", time.time(), flush=True)
        sc.plan()
    print("finished")
except KeyboardInterrupt:
    print("caught", time.time())
"""


def run_fastest(fraction: float) -> tuple[float, float]:
    """(seconds from SIGINT to the child's ``except``, seconds into the fastest stage when sent)."""
    code = FASTEST_CHILD.format(scenario=str(SPHERE))
    child = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                             preexec_fn=_default_sigint)
    _, before, stage = child.stdout.readline().split()
    started = float(child.stdout.readline().split()[1])
    into = fraction * float(stage)
    time.sleep(max(0.0, started + float(before) + into - time.time()))
    sent = time.time()
    child.send_signal(signal.SIGINT)
    out, err = child.communicate(timeout=120)
    for line in out.splitlines():
        if line.startswith("caught"):
            return float(line.split()[1]) - sent, sent - started - float(before)
    raise RuntimeError(f"no interrupt reported: {out} {err[-500:]}")


def run_cli(after: float) -> float:
    with tempfile.TemporaryDirectory() as folder:
        scenario = Path(folder) / "long.toml"
        scenario.write_text(FREE.read_text().replace("cells = [4, 3, 3]", "cells = [24, 18, 18]"))
        child = subprocess.Popen([sys.executable, "-m", "adjconf", "plan", str(scenario), "--out", folder],
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                                 preexec_fn=_default_sigint)
        time.sleep(after + 1.0)  # the import takes about a second
        sent = time.perf_counter()
        child.send_signal(signal.SIGINT)
        child.communicate(timeout=120)
        assert child.returncode == 130, child.returncode
        return time.perf_counter() - sent


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--after", type=float, default=2.0)
    parser.add_argument("--fastest-only", action="store_true", help="only the fastest-stage case")
    args = parser.parse_args()
    results = {}
    if not args.fastest_only:
        for name, body in CASES.items():
            results[name] = [run_case(body, args.after) for _ in range(args.repeat)]
        results["adjconf plan (CLI, signal to exit 130)"] = [run_cli(args.after) for _ in range(args.repeat)]
    for fraction in (0.2, 0.5, 0.8):
        runs = [run_fastest(fraction) for _ in range(args.repeat)]
        name = f"Scenario.plan, fastest stage at {fraction:.0%}"
        results[name] = [latency for latency, _ in runs]
        print(f"{name}: signal sent {', '.join(f'{into:.2f}' for _, into in runs)} s into the stage")
    for name, values in results.items():
        print(f"{name:48} median {statistics.median(values) * 1e3:7.1f} ms  max {max(values) * 1e3:7.1f} ms")
    print(json.dumps(results))
    return 0


if __name__ == "__main__":
    sys.exit(main())
