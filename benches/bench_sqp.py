"""Time adjconf.optimize.minimize against scipy.optimize.minimize(method="SLSQP").

Same two problems as benches/sqp.rs (HS071 and the 7-variable, 59-constraint
planar-arm step problem), same analytic gradients, comparable accuracy
(SLSQP ftol 1e-10; adjconf's KKT tolerances at their defaults). Prints the
median wall time and the mean CPU time per solve, and the objective values.

Run: python benches/bench_sqp.py   (after `maturin develop --release`)
"""

import math
import statistics
import time

import numpy as np
import scipy.optimize as so

from adjconf.optimize import minimize


def hs071():
    fun = lambda x: x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]
    jac = lambda x: np.array([x[3] * (2 * x[0] + x[1] + x[2]), x[0] * x[3], x[0] * x[3] + 1.0,
                              x[0] * (x[0] + x[1] + x[2])])
    cons = [
        {"type": "eq", "fun": lambda x: np.dot(x, x) - 40.0, "jac": lambda x: 2.0 * x},
        {"type": "ineq", "fun": lambda x: x[0] * x[1] * x[2] * x[3] - 25.0,
         "jac": lambda x: np.array([x[1] * x[2] * x[3], x[0] * x[2] * x[3], x[0] * x[1] * x[3], x[0] * x[1] * x[2]])},
    ]
    return fun, jac, np.array([1.0, 5.0, 5.0, 1.0]), [(1.0, 5.0)] * 4, cons


L = np.array([1.0, 0.9, 0.8, 0.7, 0.6, 0.5])
W = np.array([0.8, 0.6, 0.5, 0.4, 0.3, 0.2])
M = np.array([3.0, 2.5, 2.0, 1.5, 1.0, 0.5])
TAU_MAX = np.array([40.0, 30.0, 22.0, 15.0, 10.0, 6.0])
G0 = 9.81
QK = np.array([0.3, 0.4, 0.3, 0.2, 0.1, 0.1])
DQ_TARGET = np.array([0.2, -0.1, 0.15, 0.1, -0.2, 0.1])
DQ_GOAL = np.array([0.5, -0.4, 0.3, -0.3, 0.4, 0.2])
SAMPLES = np.array([0.0, 1.0 / 3.0, 2.0 / 3.0, 1.0])
OBSTACLE = np.array([2.2, 2.0])
RADIUS = 0.45
POINTS = [(0, 1.0), (1, 1.0), (2, 1.0), (3, 1.0), (4, 1.0), (5, 1.0), (4, 0.5), (5, 0.5)]
UPPER = np.triu(np.ones((6, 6)))  # UPPER[k, m] = 1 when theta_m depends on q_k (k <= m)


def kinematics(q):
    theta = np.cumsum(q)
    p = np.zeros((7, 2))
    p[1:, 0] = np.cumsum(L * np.cos(theta))
    p[1:, 1] = np.cumsum(L * np.sin(theta))
    return theta, p


def arm():
    qt = QK + DQ_TARGET
    th, p = kinematics(qt)
    target = np.array([p[6, 0], p[6, 1], th[5]])
    goal = qt + DQ_GOAL

    def fun(x):
        return 1.0 / x[6] + 0.5 * np.sum((x[:6] - goal) ** 2) + 0.2 * np.sum(1.0 - np.cos(x[:6] - QK))

    def jac(x):
        g = np.empty(7)
        g[:6] = (x[:6] - goal) + 0.2 * np.sin(x[:6] - QK)
        g[6] = -1.0 / x[6] ** 2
        return g

    def ceq(x):
        th, p = kinematics(x[:6])
        return np.array([p[6, 0], p[6, 1], th[5]]) - target

    def ceq_jac(x):
        _, p = kinematics(x[:6])
        j = np.zeros((3, 7))
        j[0, :6] = -(p[6, 1] - p[:6, 1])
        j[1, :6] = p[6, 0] - p[:6, 0]
        j[2, :6] = 1.0
        return j

    def cin(x):
        q, u = x[:6], x[6]
        out = []
        for s in SAMPLES:
            blend = 3 * s * s - 2 * s ** 3
            th, _ = kinematics(QK + (q - QK) * blend)
            gravity = np.cumsum((G0 * W * np.cos(th))[::-1])[::-1]  # sum over m >= i
            tau = u * M * (q - QK) * (6 - 12 * s) + gravity
            out.append(np.column_stack([TAU_MAX - tau, TAU_MAX + tau]).ravel())
        th, p = kinematics(q)
        for link, frac in POINTS:
            pt = p[link] + frac * L[link] * np.array([np.cos(th[link]), np.sin(th[link])])
            out.append([np.sum((pt - OBSTACLE) ** 2) - RADIUS ** 2])
        return np.concatenate(out)

    def cin_jac(x):
        q, u = x[:6], x[6]
        rows = []
        for s in SAMPLES:
            blend = 3 * s * s - 2 * s ** 3
            th, _ = kinematics(QK + (q - QK) * blend)
            gs = G0 * W * np.sin(th) * blend  # per link m
            for i in range(6):
                d = np.zeros(7)
                # d tau_i / d q_k = -sum_{m >= max(i, k)} gs[m]  (+ inertial term for k = i)
                for k in range(6):
                    d[k] = -np.sum(gs[max(i, k):])
                d[i] += u * M[i] * (6 - 12 * s)
                d[6] = M[i] * (q[i] - QK[i]) * (6 - 12 * s)
                rows.append(-d)
                rows.append(d)
        th, p = kinematics(q)
        for link, frac in POINTS:
            pt = p[link] + frac * L[link] * np.array([np.cos(th[link]), np.sin(th[link])])
            e = 2 * (pt - OBSTACLE)
            d = np.zeros(7)
            for k in range(link + 1):
                d[k] = e[0] * (-(pt[1] - p[k, 1])) + e[1] * (pt[0] - p[k, 0])
            rows.append(d)
        return np.array(rows)

    cons = [{"type": "eq", "fun": ceq, "jac": ceq_jac}, {"type": "ineq", "fun": cin, "jac": cin_jac}]
    bounds = [(-2.5, 2.5)] * 6 + [(0.01, 1000.0)]
    return fun, jac, np.append(QK, 1.0), bounds, cons


def timeit(call, repeat):
    """Median wall time, mean CPU time (time.process_time: less disturbed by
    other processes on a shared machine) and the last result."""
    times = []
    c0 = time.process_time()
    for _ in range(repeat):
        t0 = time.perf_counter()
        res = call()
        times.append(time.perf_counter() - t0)
    cpu = (time.process_time() - c0) / repeat
    return statistics.median(times), cpu, res


def main():
    print(f"{'problem':<10} {'solver':<24} {'wall ms':>9} {'CPU ms':>9} {'objective':>16} {'nit':>4}  success")
    for name, make, repeat in [("hs071", hs071, 1000), ("arm7x59", arm, 50)]:
        fun, jac, x0, bounds, cons = make()
        ours = lambda: minimize(fun, x0, jac=jac, bounds=bounds, constraints=cons)
        slsqp = lambda start=x0: so.minimize(fun, start, jac=jac, bounds=bounds, constraints=cons, method="SLSQP",
                                             options={"ftol": 1e-10, "maxiter": 500})
        t_ours, c_ours, r_ours = timeit(ours, repeat)
        t_sl, c_sl, r_sl = timeit(slsqp, repeat)
        inner = statistics.median(ours().solve_time for _ in range(repeat))
        print(f"{name:<10} {'adjconf (Python API)':<24} {t_ours * 1e3:>9.3f} {c_ours * 1e3:>9.3f} {r_ours.fun:>16.10f} "
              f"{r_ours.nit:>4}  {r_ours.success}")
        print(f"{name:<10} {'adjconf (inside solve)':<24} {inner * 1e3:>9.3f}")
        print(f"{name:<10} {'scipy SLSQP':<24} {t_sl * 1e3:>9.3f} {c_sl * 1e3:>9.3f} {r_sl.fun:>16.10f} {r_sl.nit:>4}  "
              f"{r_sl.success} ({r_sl.message})")
        print(f"{name:<10} SLSQP / adjconf: wall {t_sl / t_ours:.2f}x, CPU {c_sl / c_ours:.2f}x")
        if not r_sl.success:
            check = slsqp(r_ours.x)
            print(f"{name:<10} SLSQP restarted from adjconf's x: f = {check.fun:.10f}, success {check.success}")


if __name__ == "__main__":
    main()
