"""Fuzz adjconf with bad and unusual inputs: 0 panics, 0 aborts, 0 tracebacks.

Usage: python benches/fuzz_inputs.py [--seed 1] [--budget 2000] [--minimize 300] [--cli 20] [--json out.json]

Three generators, all driven by one seeded ``random.Random`` so that a run
is reproducible from its seed:

* scenario files: a shipped scenario with one to three mutations (a number
  replaced by an extreme value, a line dropped or duplicated, a key's
  value replaced by a string, list or table); each file is loaded and, when
  it loads, queried (``in_collision`` at the start) and planned with a
  0.2 s time limit;
* Python arguments: a ``Robot``/``Scenario``/``cmspace`` method called
  with arguments drawn from a pool of bad values (NaN, ±inf, 1e300,
  negative and huge integers, complex, strings, bools, ragged lists, wrong
  shapes, empty arrays, None);
* ``adjconf.optimize.minimize`` calls (their own generator, seeded with
  ``seed + 2`` so that adding it changed none of the other draws): random
  small problems, some with indefinite exact Hessians, and every argument
  drawn from good and bad forms (objectives returning NaN, inf, arrays,
  strings or complex numbers, wrong-shaped or NaN derivatives, scipy's
  strategies and constraint objects, reversed or NaN bounds, bad options
  and methods, callbacks raising ``StopIteration``); a returned result that
  claims success with a non-finite ``x`` or ``fun`` is a finding too;
* CLI lines: ``adjconf`` subcommands with mutated options, run as
  subprocesses.

A call may succeed or raise ``adjconf.errors.AdjconfError``, ``TypeError``
or ``ValueError`` (a bad value). Anything else is a finding: a
``PanicException`` (or ``InternalError``, the caught panic), another
exception type, a CLI traceback or an exit status outside 0, 1, 2. The
in-process part runs in a child process so that an abort (SIGABRT, exit
134) is counted instead of ending the run.

The test suite runs it with a small budget (tests/python/test_robustness.py);
BENCHMARKS.md records what longer runs found.
"""

from __future__ import annotations

import argparse
import json
import os
import random
import re
import subprocess
import sys
import tempfile
import time

ACCEPTED = ("AdjconfError", "TypeError", "ValueError")

BAD_NUMBERS = [
    "nan", "inf", "-inf", "1e300", "-1e300", "0", "-1", "1e-300", "-0.0", "4294967296",
    "9223372036854775807", "18446744073709551616", "1e9", "0.5", "2", "100000",
]
BAD_VALUES = ['"x"', '"1.0"', "[]", "[1, 2]", "{}", "true", "[[1]]", '""']


def _mutate_scenario(rng: random.Random, text: str) -> str:
    lines = text.splitlines()
    for _ in range(rng.randint(1, 3)):
        body = [i for i, l in enumerate(lines) if l.strip() and not l.lstrip().startswith("#")]
        if not body:
            break
        i = rng.choice(body)
        kind = rng.random()
        if kind < 0.55:
            numbers = list(re.finditer(r"-?\d+(\.\d+)?(e-?\d+)?", lines[i]))
            if numbers:
                m = rng.choice(numbers)
                lines[i] = lines[i][: m.start()] + rng.choice(BAD_NUMBERS) + lines[i][m.end():]
                continue
        if kind < 0.7 and "=" in lines[i]:
            key = lines[i].split("=", 1)[0]
            lines[i] = f"{key}= {rng.choice(BAD_VALUES + BAD_NUMBERS)}"
        elif kind < 0.85:
            del lines[i]
        else:
            lines.insert(i, lines[i])
    return "\n".join(lines) + "\n"


def _bad_argument(rng: random.Random, n: int):
    import numpy as np

    pool = [
        lambda: np.full(n, np.nan), lambda: np.full(n, np.inf), lambda: np.full(n, 1e300),
        lambda: np.full(n, 1e200), lambda: np.zeros(n) + 1j, lambda: ["0"] * n, lambda: [True] * n,
        lambda: np.zeros(n + 1), lambda: np.zeros((2, n + 1)), lambda: np.zeros((0, n)), lambda: np.zeros((2, 2, n)),
        lambda: [[0.0] * n, [0.0]], lambda: None, lambda: "abc", lambda: np.zeros(n, dtype=object),
        lambda: np.zeros((3, n)), lambda: np.zeros(n), lambda: rng.uniform(-10, 10) * np.ones(n), lambda: -1,
        lambda: 10**12, lambda: 2**70, lambda: 1e-300, lambda: float("nan"), lambda: 0, lambda: {},
    ]
    return rng.choice(pool)()


def _bad_scalar(rng: random.Random):
    return rng.choice([-1, 0, 1, 2, 10**12, 2**70, 1e-300, 1e-12, float("nan"), float("inf"), -0.5, "3", None, 2.5,
                       True, [1], 1j])


def _classify(exc: BaseException) -> str | None:
    """``None`` for an accepted outcome, else the finding's name."""
    import adjconf

    if isinstance(exc, adjconf.errors.InternalError):
        return "InternalError"
    if type(exc).__name__ == "PanicException":
        return "PanicException"
    if isinstance(exc, (adjconf.errors.AdjconfError, TypeError, ValueError)):
        return None
    return type(exc).__name__


def _minimize_cases(rng: random.Random, budget: int, call) -> None:
    """``budget`` calls of ``adjconf.optimize.minimize`` with arguments drawn by ``rng``."""
    import warnings

    import numpy as np
    import scipy.optimize as so

    from adjconf.optimize import minimize

    warnings.simplefilter("ignore")
    for _ in range(budget):
        n = rng.choice([1, 2, 3, 5])
        a = np.array([[rng.uniform(-3, 3) for _ in range(n)] for _ in range(n)])
        a = a + a.T  # symmetric, usually indefinite
        b = np.array([rng.uniform(-1, 1) for _ in range(n)])

        def quadratic(x, a=a, b=b):
            x = np.asarray(x, dtype=float)
            return 0.5 * x @ a @ x + b @ x

        funs = {
            "quadratic": quadratic,
            "rosenbrock": lambda x: float(so.rosen(np.asarray(x, dtype=float))) if len(x) > 1 else float(x[0] ** 4),
            "nan": lambda x: float("nan"),
            "inf-beyond": lambda x: float("inf") if x[0] > 0.5 else float(np.sum(np.asarray(x) ** 2)),
            "array": lambda x: np.asarray(x),
            "string": lambda x: "1.0",
            "complex": lambda x: 1.0 + 1j,
            "raises": lambda x: (_ for _ in ()).throw(ValueError("user function failed")),
        }
        fname = rng.choice(list(funs))
        jacs = [None, False, True, "2-point", "3-point", "cs", "nope", lambda x, a=a, b=b: a @ np.asarray(x) + b,
                lambda x: np.zeros(n + 1), lambda x: np.full(n, np.nan), lambda x: np.full(n, np.inf)]
        hesses = [None, lambda x, a=a: a, lambda x: np.zeros((n + 1, n + 1)), lambda x: np.full((n, n), np.nan),
                  so.BFGS(), so.SR1(), "2-point", 5, lambda x: 2.0, lambda x, a=a: -a]
        bounds_pool = [None, [(-1, 1)] * n, [(1, -1)] * n, [(float("nan"), 1)] * n, so.Bounds(-2, 2),
                       [(-1, 1)] * (n + 1), [(None, None)] * n, "x", [(0, 0)] * n, so.Bounds(np.ones(n), np.zeros(n))]
        eye = np.eye(n)
        cons_pool = [
            (), None, {"type": "eq", "fun": lambda x: np.sum(x) - 1}, {"type": "INEQ", "fun": lambda x: 1 - x @ x},
            {"type": "bad", "fun": lambda x: x}, {"fun": lambda x: x}, {"type": "eq", "fun": lambda x: [1.0]},
            {"type": "eq", "fun": lambda x: np.full(3, np.nan)}, {"type": "ineq", "fun": lambda x: x, "jac": "x"},
            so.NonlinearConstraint(lambda x: x @ x, -np.inf, 1.0, jac=lambda x: 2 * np.asarray(x)[None, :],
                                   hess=lambda x, v, eye=eye: 2 * v[0] * eye),
            so.LinearConstraint(np.ones(n), -1, 1), so.LinearConstraint(np.ones(n + 1), 0, 0),
            [{"type": "eq", "fun": lambda x: x[0]}, {"type": "ineq", "fun": lambda x: x[-1] + 5}], "eq",
        ]
        options_pool = [None, {"maxiter": 20}, {"maxiter": -1}, {"maxiter": 0}, {"maxiter": "5"}, {"maxiter": 2.5},
                        {"ftol": -1.0}, {"ftol": float("nan")}, {"ftol": 1e-300}, {"unknown": 1}, [1], {"disp": True},
                        {"eps": 0.0}, {"eps": float("inf")}, {"maxiter": 10**4}]
        options = rng.choice(options_pool)
        if isinstance(options, dict):
            options = dict(options, time_limit=2.0)
        kwargs = dict(
            method=rng.choice(["SLSQP", "slsqp", "trust-constr", None, "BFGS", 5]),
            jac=rng.choice(jacs), hess=rng.choice(hesses), bounds=rng.choice(bounds_pool),
            constraints=rng.choice(cons_pool), options=options,
        )
        if rng.random() < 0.2:
            kwargs["callback"] = rng.choice([lambda xk: None, lambda xk: (_ for _ in ()).throw(StopIteration())])
        if rng.random() < 0.2:
            kwargs["tol"] = rng.choice([1e-8, -1.0, float("nan"), "x"])
        x0 = _bad_argument(rng, n) if rng.random() < 0.3 else np.array([rng.uniform(-2, 2) for _ in range(n)])

        def run(x0=x0, kwargs=kwargs, fun=funs[fname]):
            res = minimize(fun, x0, **kwargs)
            if res.success and not (np.all(np.isfinite(res.x)) and np.isfinite(res.fun)):
                raise RuntimeError(f"success with a non-finite result: x={res.x}, fun={res.fun}")

        call(f"minimize({fname})", run)


def _in_process(seed: int, budget: int, minimize_budget: int = 0) -> dict:
    """The scenario-file and argument generators (run in a child process)."""
    import numpy as np

    import adjconf
    from adjconf import cmspace

    rng = random.Random(seed)
    builtin = adjconf.Scenario.builtin()
    names = sorted(builtin)
    robot = adjconf.Robot.preset("puma560")
    scenario = adjconf.Scenario.from_toml(builtin["puma560_sphere"])
    zero_dof = adjconf.Robot.from_urdf_string('<robot name="point"><link name="base"/></robot>')
    findings: list[dict] = []
    counts = {"scenario_files": 0, "loaded": 0, "planned": 0, "calls": 0, "errors": 0}

    def call(label, f, *args, **kwargs):
        counts["calls"] += 1
        try:
            f(*args, **kwargs)
        except BaseException as e:  # noqa: BLE001 - classifying every outcome is the point
            if isinstance(e, KeyboardInterrupt):
                raise
            counts["errors"] += 1
            finding = _classify(e)
            if finding:
                findings.append({"kind": finding, "call": label, "message": str(e)[:300]})

    for k in range(budget):
        if k % 3 == 0:
            text = _mutate_scenario(rng, builtin[rng.choice(names)])
            counts["scenario_files"] += 1
            try:
                sc = adjconf.Scenario.from_toml(text)
            except BaseException as e:  # noqa: BLE001
                if _classify(e):
                    findings.append({"kind": _classify(e), "call": "Scenario.from_toml", "message": str(e)[:300],
                                     "file": text})
                continue
            counts["loaded"] += 1
            n = sc.robot.dof
            call("Scenario.in_collision", sc.in_collision, np.zeros(n))
            if sc.cm_task is not None:
                call("cmspace.plan(scenario)", cmspace.plan, sc, options={"grid": 16, "budget": 3, "starts": 1,
                                                                           "scan": [4, 16, 4]})
            elif "[task]" in text and rng.random() < 0.3:
                counts["planned"] += 1
                call("Scenario.plan", sc.plan, time_limit=0.2, fastest=False)
            continue
        target = rng.random()
        n = 6
        if target < 0.35:
            method = rng.choice(["frames", "rnea", "rnea_derivatives", "gravity", "mass_matrix", "com",
                                 "com_jacobian", "point", "point_jacobian"])
            r = zero_dof if rng.random() < 0.15 else robot
            n = r.dof
            f = getattr(r, method)
            if method in ("rnea", "rnea_derivatives"):
                args = [_bad_argument(rng, n) if rng.random() < 0.5 else np.zeros(n) for _ in range(3)]
            elif method in ("point", "point_jacobian"):
                args = [rng.choice([0, r.dof, -1, 99, "tool", "nope", 1.5]), _bad_argument(rng, 3),
                        _bad_argument(rng, n)]
            else:
                args = [_bad_argument(rng, n)]
            call(f"Robot.{method}", f, *args)
        elif target < 0.5:
            kwargs = {key: _bad_scalar(rng) for key in ("grid_points", "check_per_interval", "dt")
                      if rng.random() < 0.5}
            call("Robot.time_optimal_line", robot.time_optimal_line, _bad_argument(rng, n) if rng.random() < 0.3
                 else np.zeros(n), _bad_argument(rng, n) if rng.random() < 0.5 else np.full(n, 0.3), **kwargs)
        elif target < 0.65:
            method = rng.choice(["in_collision", "clearances", "clearance_gradient"])
            call(f"Scenario.{method}", getattr(scenario, method), _bad_argument(rng, n))
        elif target < 0.72:
            call("Scenario.motion_clearance", scenario.motion_clearance, _bad_argument(rng, n),
                 np.full(n, 0.2), tolerance=rng.choice([1e-4, 1e-12, 0.0, -1.0, float("nan"), 1.0]))
        elif target < 0.85:
            options = {key: _bad_scalar(rng) for key in ("cells", "torque_samples", "threads", "max_iterations",
                                                        "margin", "r_min", "tolerance", "time_limit")
                       if rng.random() < 0.3}
            if "cells" in options and rng.random() < 0.7:
                options["cells"] = [rng.choice([-1, 0, 1, 10**4, 2**63, 3]) for _ in range(3)]
            options.setdefault("time_limit", 0.2)
            options["fastest"] = False
            call("Scenario.plan", scenario.plan, **options)
        elif target < 0.93:
            key = rng.choice(["grid", "samples", "check_samples", "opt_samples", "starts", "budget", "scan",
                              "contact_tolerance", "torque_limits", "unknown"])
            value = _bad_scalar(rng)
            if key == "scan":
                value = [rng.choice([-1, 0, 2, 10**4, 10**9]) for _ in range(3)]
            options = {key: value, "budget": 3, "starts": 1} if key not in ("budget", "starts") else {key: value}
            call("cmspace.plan", cmspace.plan, obstacles=[[[5, -1], [8, -1], [8, -0.2], [5, -0.2]]],
                 start=(-1.04, 1.43), goal_point=(6.0, 0.6), goal_parity="elbow-up",
                 duration=rng.choice([1.0, 1e-9, 1e-3, -1.0, float("nan"), 1e9]), options=options)
        else:
            choice = rng.random()
            if choice < 0.3:
                call("Robot.preset", adjconf.Robot.preset, "planar2r",
                     lengths=_bad_argument(rng, rng.choice([1, 2, 3])), masses=_bad_argument(rng, 2))
            elif choice < 0.6:
                call("Robot.from_dh", adjconf.Robot.from_dh,
                     rng.choice([[], [{}], [{"kind": "revolute", "a": _bad_scalar(rng)}], [{"limits": [1]}],
                                 [{"inertia": [[1, 0], [0, 1]]}], [{"tau_max": float("inf")}], "x", None]))
            else:
                sc = rng.choice([scenario])
                call("Plan.trajectory", _plan_trajectory(sc), rng.choice([1e-9, 1e-300, 0.0, -1.0, float("nan"),
                                                                           1e-3]), kind=rng.choice(
                    [None, "chain", "smoothed", "fastest", "nope"]))
    before = counts["calls"]
    _minimize_cases(random.Random(seed + 2), minimize_budget, call)
    counts["minimize_calls"] = counts["calls"] - before
    return {"counts": counts, "findings": findings}


_PLANS: dict = {}


def _plan_trajectory(scenario):
    if id(scenario) not in _PLANS:
        _PLANS[id(scenario)] = scenario.plan(fastest=False)
    return _PLANS[id(scenario)].trajectory


def _cli_lines(rng: random.Random, count: int, scenario_dir: str) -> list[list[str]]:
    lines = []
    for _ in range(count):
        sub = rng.choice(["plan", "cm", "demo", "nope", ""])
        args = [sub] if sub else []
        if sub in ("plan", "cm"):
            args.append(rng.choice([os.path.join(scenario_dir, "bad.toml"), "/nonexistent.toml", "", "-",
                                    os.path.join(scenario_dir, "not_toml.toml")]))
        if rng.random() < 0.6:
            args += ["--threads", rng.choice(["-1", "0", "1", "1000000", "x", "1.5", ""])]
        if rng.random() < 0.5:
            args += ["--out", rng.choice(["/proc/forbidden", os.path.join(scenario_dir, "bad.toml", "sub"), ""])]
        if rng.random() < 0.2:
            args.append(rng.choice(["--continuous-crossing", "--bogus", "--version"]))
        if sub == "demo" and "--out" not in args:
            # A valid demo line plans every benchmark (minutes): keep it to the checks.
            args += ["--out", os.path.join(scenario_dir, "bad.toml", "sub")]
        lines.append(args)
    return lines


def _run_cli(seed: int, count: int) -> dict:
    rng = random.Random(seed + 1)
    findings = []
    with tempfile.TemporaryDirectory() as folder:
        with open(os.path.join(folder, "bad.toml"), "w") as f:
            f.write('name = "bad"\n[robot]\npreset = "puma560"\n[task]\ncells = [100000, 1, 1]\n')
        with open(os.path.join(folder, "not_toml.toml"), "w") as f:
            f.write("\x00\xff not toml [[[\n")
        for args in _cli_lines(rng, count, folder):
            try:
                done = subprocess.run([sys.executable, "-m", "adjconf", *args], capture_output=True, text=True,
                                      timeout=300, cwd=folder)
            except subprocess.TimeoutExpired:
                findings.append({"kind": "cli-timeout", "args": args})
                continue
            bad_status = done.returncode not in (0, 1, 2)
            if bad_status or "Traceback" in done.stderr or "panicked" in done.stderr:
                findings.append({"kind": "cli", "args": args, "status": done.returncode,
                                 "stderr": done.stderr[-400:]})
    return {"lines": count, "findings": findings}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seed", type=int, default=1)
    parser.add_argument("--budget", type=int, default=2000, help="in-process cases (scenario files and calls)")
    parser.add_argument("--minimize", type=int, default=300, help="adjconf.optimize.minimize calls")
    parser.add_argument("--cli", type=int, default=20, help="CLI lines (each a subprocess)")
    parser.add_argument("--json", default=None, help="write the summary here")
    parser.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.child:
        print(json.dumps(_in_process(args.seed, args.budget, args.minimize)))
        return 0
    started = time.perf_counter()
    child = subprocess.run([sys.executable, __file__, "--child", "--seed", str(args.seed), "--budget",
                            str(args.budget), "--minimize", str(args.minimize)], capture_output=True, text=True,
                           timeout=3600)
    if child.returncode != 0:
        summary = {"aborted": child.returncode, "stderr": child.stderr[-2000:], "findings": []}
    else:
        summary = json.loads(child.stdout.strip().splitlines()[-1])
        summary["aborted"] = None
    summary["cli"] = _run_cli(args.seed, args.cli)
    summary["seed"] = args.seed
    summary["seconds"] = round(time.perf_counter() - started, 1)
    text = json.dumps(summary, indent=2)
    if args.json:
        with open(args.json, "w") as f:
            f.write(text)
    print(text)
    clean = summary["aborted"] is None and not summary["findings"] and not summary["cli"]["findings"]
    return 0 if clean else 1


if __name__ == "__main__":
    sys.exit(main())
