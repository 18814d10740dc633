"""Centre-of-mass-space planning: wall and CPU time of one `cmspace.plan`.

Usage: python benches/bench_cmspace.py [--repeat 3] [--threads N]

The scenes of tests/python/test_cmspace.py (the doggett table and box, a
tall wall, a start and goal where the outer boundary wins), default
options and `singular_margin = 0`. Prints per configuration the median
wall time, the CPU time per plan (all threads) and the inner and outer
peak forces, so two builds can be compared in one run by running this
script with each build's interpreter alternately.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

TABLE = [[5.0, -1.0], [8.0, -1.0], [8.0, -0.2], [5.0, -0.2]]
BOX = [[5.5, -0.2], [6.5, -0.2], [6.5, 0.6], [5.5, 0.6]]
TALL = [[3.6, -3.2], [4.2, -3.2], [4.2, 2.6], [3.6, 2.6]]
SCENES = {
    "doggett": dict(lengths=(4.0, 4.0), masses=(0.5, 0.5), com=(2.0, 2.0), obstacles=[TABLE, BOX],
                    start=(-1.04, 1.43), goal_point=(6.0, 0.6), goal_parity="elbow-up", duration=1.0),
    "tall_wall": dict(lengths=(3.0, 2.5), masses=(1.2, 0.6), com=(1.4, 1.1), obstacles=[TALL],
                      start=(-2.2, 1.2), goal_point=(-1.0, 4.2), goal_parity="elbow-up", duration=1.2),
    "outer_wins": dict(lengths=(4.0, 4.0), masses=(0.5, 0.5), com=(2.0, 2.0),
                       obstacles=[[[2.0, -7.5], [3.0, -7.5], [3.0, -6.6], [2.0, -6.6]]],
                       start=(-0.3, 0.4), goal_point=(5.5, 4.5), goal_parity="elbow-up", duration=1.0),
}


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--scenes", default="doggett,tall_wall,outer_wins")
    args = parser.parse_args()
    from adjconf import cmspace

    print(f"adjconf from {cmspace.__file__}; load average {os.getloadavg()[0]:.1f}")
    for name in args.scenes.split(","):
        for label, options in (("default", {}), ("margin 0", {"singular_margin": 0.0})):
            walls = []
            c0 = time.process_time()
            for _ in range(args.repeat):
                t0 = time.perf_counter()
                res = cmspace.plan(options=options, **SCENES[name])
                walls.append(time.perf_counter() - t0)
            cpu = (time.process_time() - c0) / args.repeat
            peaks = {s: res.strategy(s).peak_force for s in ("inner", "outer")}
            print(f"{name:10} {label:9} wall {statistics.median(walls):6.3f} s  cpu {cpu:6.3f} s  "
                  f"inner {peaks['inner']:7.3f} N  outer {peaks['outer']:7.3f} N  best {res.best.name}")


if __name__ == "__main__":
    main()
