"""The adjacent-configuration step (SPEC §3): adjconf against the same
problem written for scipy's SLSQP.

Usage: python benches/bench_step.py [--scenario NAME] [--repeat 20]

The steps: from the start of a built-in PUMA 560 scenario (default the
three spheres), one grid increment of ±0.06 m of the wrist along each axis.
The SciPy implementation poses exactly the NLP adjconf solves: variables
(q, u = 1/t²), objective A/u + B‖q_goal − q‖² + C Σ‖p_i(q) − p_i(q_from)‖²,
the wrist on the target (3 equalities), condition 2 on the significant
points, the torque limits at the N_s samples of the rest-to-rest cubic and
the clearance of every part–obstacle pair at the sample poses s > 0, all
with exact gradients (adjconf's own point Jacobians, RNEA derivatives,
mass matrix and clearance gradients, so both solvers see the same
derivatives), from the same damped-least-squares start. adjconf's solve
additionally leaves far-away rows out of its NLP and verifies the result
along the whole motion; its reported time includes that verification.
"""

from __future__ import annotations

import argparse
import statistics
import time
import tomllib
from pathlib import Path

import numpy as np
import scipy.optimize as so

import adjconf

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = ROOT / "crates" / "adjconf-core" / "data" / "scenarios"


def blend(s):
    """h, h', h'' of the rest-to-rest cubic 3s² − 2s³."""
    return 3 * s * s - 2 * s ** 3, 6 * s - 6 * s * s, 6 - 12 * s


class StepProblem:
    """The step NLP from q_from towards target, for scipy."""

    def __init__(self, scenario, task, q_from, target):
        self.scenario = scenario
        self.robot = robot = scenario.robot
        self.n = robot.dof
        self.q_from = np.asarray(q_from, float)
        self.q_goal = np.asarray(task["goal"], float)
        self.target = np.asarray(target, float)
        w = task.get("weights", {})
        self.weights = (w.get("a", 1.0), w.get("b", 1.0), w.get("c", 1.0))
        self.margin = task.get("margin", 0.0)
        self.half_r = 0.5 * task["r_min"]
        ns = task.get("torque_samples", 21)
        self.s = np.linspace(0.0, 1.0, ns)
        self.h, self.h1, self.h2 = blend(self.s)
        self.tau_max = robot.torque_limits[:, 1]
        self.tracked = robot.points[robot.tracked_point]
        self.significant = [robot.points[name] for name in robot.significant_points]
        self.p_from = [robot.point(link, at, self.q_from) for link, at in self.significant]

    # -- the pieces ------------------------------------------------------
    def poses(self, q, u):
        d = q - self.q_from
        qs = self.q_from + np.outer(self.h, d)
        qd = np.outer(self.h1, d) * np.sqrt(u)
        qdd = np.outer(self.h2, d) * u
        return qs, qd, qdd

    def objective(self, x):
        q, u = x[:-1], x[-1]
        a, b, c = self.weights
        moved = sum(np.sum((self.robot.point(link, at, q) - p0) ** 2)
                    for (link, at), p0 in zip(self.significant, self.p_from))
        return a / u + b * np.sum((self.q_goal - q) ** 2) + c * moved

    def gradient(self, x):
        q, u = x[:-1], x[-1]
        a, b, c = self.weights
        g = np.zeros_like(x)
        g[:-1] = -2 * b * (self.q_goal - q)
        for (link, at), p0 in zip(self.significant, self.p_from):
            g[:-1] += 2 * c * self.robot.point_jacobian(link, at, q).T @ (self.robot.point(link, at, q) - p0)
        g[-1] = -a / u ** 2
        return g

    def equality(self, x):
        return self.robot.point(*self.tracked, x[:-1]) - self.target

    def equality_jacobian(self, x):
        return np.hstack([self.robot.point_jacobian(*self.tracked, x[:-1]), np.zeros((3, 1))])

    def inequality(self, x):
        q, u = x[:-1], x[-1]
        rows = [1 - np.array([np.sum((self.robot.point(link, at, q) - p0) ** 2)
                              for (link, at), p0 in zip(self.significant, self.p_from)]) / self.half_r ** 2]
        qs, qd, qdd = self.poses(q, u)
        tau = self.robot.rnea(qs, qd, qdd) / self.tau_max
        rows += [(1 - tau).ravel(), (1 + tau).ravel()]
        if self.scenario.obstacles:
            rows.append(np.concatenate([self.scenario.clearances(p)["distance"] for p in qs[1:]]) - self.margin)
        return np.concatenate(rows)

    def inequality_jacobian(self, x):
        q, u = x[:-1], x[-1]
        n = self.n
        blocks = []
        cond = np.zeros((len(self.significant), n + 1))
        for i, ((link, at), p0) in enumerate(zip(self.significant, self.p_from)):
            cond[i, :n] = -2 / self.half_r ** 2 * self.robot.point_jacobian(link, at, q).T @ (
                self.robot.point(link, at, q) - p0)
        blocks.append(cond)
        qs, qd, qdd = self.poses(q, u)
        by_q, by_qd = self.robot.rnea_derivatives(qs, qd, qdd)
        mass = self.robot.mass_matrix(qs)
        d = q - self.q_from
        root = np.sqrt(u)
        # τ(q_s(q), q̇_s(q, u), q̈_s(q, u)) by the chain rule.
        dq = (by_q * self.h[:, None, None] + by_qd * (self.h1 * root)[:, None, None]
              + mass * (self.h2 * u)[:, None, None])
        du = (by_qd @ d) * (self.h1 / (2 * root))[:, None] + (mass @ d) * self.h2[:, None]
        jac_tau = np.concatenate([dq, du[:, :, None]], axis=2) / self.tau_max[None, :, None]
        jac_tau = jac_tau.reshape(-1, n + 1)
        blocks += [-jac_tau, jac_tau]
        if self.scenario.obstacles:
            rows = []
            for h, p in zip(self.h[1:], qs[1:]):
                grad = self.scenario.clearance_gradient(p) * h
                rows.append(np.hstack([grad, np.zeros((len(grad), 1))]))
            blocks.append(np.vstack(rows))
        return np.vstack(blocks)

    # -- the start, as adjconf makes it ------------------------------------
    def start(self):
        q = self.q_from.copy()
        lo, hi = self.robot.joint_limits.T
        for _ in range(20):
            err = self.target - self.robot.point(*self.tracked, q)
            if np.linalg.norm(err) < 1e-12:
                break
            jac = self.robot.point_jacobian(*self.tracked, q)
            q = np.clip(q + jac.T @ np.linalg.solve(jac @ jac.T + 1e-4 * np.eye(3), err), lo, hi)
        # The closed-form u of the cubic q_from → q: τ = a u + g per sample.
        qs, qd1, qdd1 = self.poses(q, 1.0)
        grav = self.robot.gravity(qs)
        a = self.robot.rnea(qs, qd1, qdd1) - grav
        with np.errstate(divide="ignore", invalid="ignore"):
            room = np.where(a > 0, (self.tau_max - grav) / a, (-self.tau_max - grav) / a)
        u = float(np.clip(np.min(room[np.abs(a) > 1e-12]), 1e-4, 1e6))
        return np.append(q, u)

    def solve_scipy(self, x0):
        lo, hi = self.robot.joint_limits.T
        bounds = list(zip(lo, hi)) + [(1e-4, 1e6)]
        cons = [{"type": "eq", "fun": self.equality, "jac": self.equality_jacobian},
                {"type": "ineq", "fun": self.inequality, "jac": self.inequality_jacobian}]
        return so.minimize(self.objective, x0, jac=self.gradient, bounds=bounds, constraints=cons,
                           method="SLSQP", options={"ftol": 1e-10, "maxiter": 300})


def timeit(call, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = call()
        times.append(time.perf_counter() - t0)
    return statistics.median(times), res


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--scenario", default="puma560_three_spheres")
    parser.add_argument("--repeat", type=int, default=20)
    args = parser.parse_args()
    path = SCENARIOS / f"{args.scenario}.toml"
    scenario = adjconf.Scenario.load(str(path))
    task = tomllib.loads(path.read_text())["task"]
    robot = scenario.robot
    start = np.asarray(task["start"], float)
    wrist = robot.point(*robot.points[robot.tracked_point], start)
    print(f"scenario {args.scenario}: {len(scenario.obstacles)} obstacles, {robot.dof} joints")
    print(f"{'step':<5} {'adjconf ms':>11} {'SLSQP ms':>10} {'speed-up':>9} {'adjconf f':>12} {'SLSQP f':>12} "
          f"{'SLSQP ok':>9}  adjconf status")
    ratios = []
    ours_times, theirs_times = [], []
    for axis in range(3):
        for sign, label in ((1, "+"), (-1, "-")):
            target = wrist.copy()
            target[axis] += sign * 0.06
            name = label + "xyz"[axis]
            t_ours, ours = timeit(lambda: scenario.adjacent(start, target), args.repeat)
            problem = StepProblem(scenario, task, start, target)
            x0 = problem.start()
            t_sp, res = timeit(lambda: problem.solve_scipy(x0), max(1, args.repeat // 10))
            # SLSQP's answer counts only if it is feasible: on the target and
            # inside every constraint row.
            feasible = (res.success and np.linalg.norm(problem.equality(res.x)) < 1e-6
                        and problem.inequality(res.x).min() > -1e-6)
            ours_times.append(t_ours)
            theirs_times.append(t_sp)
            ratios.append(t_sp / t_ours)
            print(f"{name:<5} {t_ours * 1e3:>11.3f} {t_sp * 1e3:>10.1f} {t_sp / t_ours:>8.0f}x "
                  f"{ours['objective']:>12.8f} {res.fun:>12.8f} {str(feasible):>9}  {ours['status']}")
    print(f"median: adjconf {statistics.median(ours_times) * 1e3:.3f} ms, SLSQP "
          f"{statistics.median(theirs_times) * 1e3:.1f} ms, median speed-up {statistics.median(ratios):.0f}x")


if __name__ == "__main__":
    main()
