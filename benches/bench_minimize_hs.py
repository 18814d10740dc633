"""adjconf.optimize.minimize against IPOPT (casadi) and scipy's SLSQP on Hock–Schittkowski problems.

Usage: python benches/bench_minimize_hs.py [--repeat N] [--markdown]

The problems are every Hock–Schittkowski problem of the project,
tests/python/hs_problems.py's ``ALL``: its own 23 and the Rust suite's 46
(tests/rust/hock_schittkowski.rs, the same statements), one table. Every
solver gets the same exact derivatives (casadi's algorithmic
differentiation) and the published starting point:

* adjconf-hess: ``minimize(jac, hess=∇²f, NonlinearConstraint(hess=...))``
* adjconf-bfgs: ``minimize(jac)`` with exact constraint Jacobians (damped BFGS)
* adjconf-fd:   ``minimize`` with no derivatives at all (finite differences)
* ipopt:        casadi's nlpsol('ipopt') with exact Hessians, default options
* slsqp:        ``scipy.optimize.minimize(method='SLSQP', jac=...)``, ftol 1e-10

"Solved" means the solver reports success, ``|f − f*| ≤ 1e-6·max(1, |f*|)``
and the largest violation is ≤ 1e-6. Printed: per problem, iterations and
the solved mark per solver; then the totals and the CPU time of all
problems (the median of ``--repeat`` runs, process CPU time).
"""

import argparse
import math
import os
import sys
import time

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, os.path.join(HERE, "..", "tests", "python"))

import casadi as ca  # noqa: E402
import scipy.optimize as so  # noqa: E402

from adjconf.optimize import minimize  # noqa: E402
from hs_problems import ALL as PROBLEMS, RUST_SUITE  # noqa: E402


def rel_err(f, f_star):
    return abs(f - f_star) / max(1.0, abs(f_star))


def build(p):
    x = ca.SX.sym("x", p.n)
    xs = [x[i] for i in range(p.n)]
    f = p.f(xs, ca)
    eq, ineq = p.eq(xs, ca), p.ineq(xs, ca)
    g = ca.vertcat(*(eq + ineq)) if eq + ineq else ca.SX(0, 1)
    return x, f, g, len(eq), len(ineq)


def violation(p, xv):
    v = [0.0]
    v += [abs(c) for c in p.eq(xv, np)]
    v += [max(0.0, -c) for c in p.ineq(xv, np)]
    v += list(np.maximum(0, np.array(p.lo) - xv)) + list(np.maximum(0, xv - np.array(p.hi)))
    return max(v)


def adjconf_call(p, mode):
    x, f, g, m_eq, m_ineq = build(p)
    fun = ca.Function("f", [x], [f])
    grad = ca.Function("g", [x], [ca.gradient(f, x)])
    hess = ca.Function("h", [x], [ca.hessian(f, x)[0]])
    bounds = so.Bounds(p.lo, p.hi)
    if mode == "fd":
        cons = []
        if m_eq:
            cons.append({"type": "eq", "fun": lambda z: np.array(p.eq(z, np), dtype=float)})
        if m_ineq:
            cons.append({"type": "ineq", "fun": lambda z: np.array(p.ineq(z, np), dtype=float)})
        return dict(fun=lambda z: p.f(z, np), x0=p.x0, bounds=bounds, constraints=cons)
    cons = []
    if m_eq + m_ineq:
        v = ca.SX.sym("v", m_eq + m_ineq)
        cf = ca.Function("c", [x], [g])
        cj = ca.Function("j", [x], [ca.jacobian(g, x)])
        ch = ca.Function("hc", [x, v], [ca.hessian(ca.dot(v, g), x)[0]])
        lb = np.zeros(m_eq + m_ineq)
        ub = np.concatenate([np.zeros(m_eq), np.full(m_ineq, np.inf)])
        cons.append(so.NonlinearConstraint(
            lambda z: np.array(cf(z)).reshape(-1), lb, ub, jac=lambda z: np.array(cj(z)),
            hess=(lambda z, w: np.array(ch(z, w))) if mode == "hess" else None))
    call = dict(fun=lambda z: float(fun(z)), x0=p.x0, jac=lambda z: np.array(grad(z)).reshape(-1),
                bounds=bounds, constraints=cons)
    if mode == "hess":
        call["hess"] = lambda z: np.array(hess(z))
    return call


def run_adjconf(p, mode):
    res = minimize(method="SLSQP", options={"maxiter": 500}, **adjconf_call(p, mode))
    solved = res.success and rel_err(res.fun, p.f_star) <= 1e-6 and violation(p, res.x) <= 1e-6
    return solved, res.nit, res.fun


def run_ipopt(p):
    x, f, g, m_eq, m_ineq = build(p)
    solver = ca.nlpsol("s", "ipopt", {"x": x, "f": f, "g": g},
                       {"ipopt.print_level": 0, "print_time": 0, "ipopt.sb": "yes"})
    lbg = [0.0] * (m_eq + m_ineq)
    ubg = [0.0] * m_eq + [math.inf] * m_ineq
    sol = solver(x0=p.x0, lbx=p.lo, ubx=p.hi, lbg=lbg, ubg=ubg)
    st = solver.stats()
    xv = np.array(sol["x"]).reshape(-1)
    fv = float(sol["f"])
    solved = st["success"] and rel_err(fv, p.f_star) <= 1e-6 and violation(p, xv) <= 1e-6
    return solved, st["iter_count"], fv


def run_slsqp(p):
    call = adjconf_call(p, "bfgs")
    cons = []
    for c in call["constraints"]:
        cons.append(c)
    res = so.minimize(call["fun"], call["x0"], jac=call["jac"], bounds=call["bounds"], constraints=cons,
                      method="SLSQP", options={"ftol": 1e-10, "maxiter": 500})
    solved = (res.success or res.status == 8) and rel_err(res.fun, p.f_star) <= 1e-6 and violation(p, res.x) <= 1e-6
    return solved, res.nit, res.fun


SOLVERS = {
    "adjconf-hess": lambda p: run_adjconf(p, "hess"),
    "adjconf-bfgs": lambda p: run_adjconf(p, "bfgs"),
    "adjconf-fd": lambda p: run_adjconf(p, "fd"),
    "ipopt": run_ipopt,
    "slsqp": run_slsqp,
}


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--repeat", type=int, default=1)
    ap.add_argument("--markdown", action="store_true", help="also print the table as markdown")
    args = ap.parse_args()
    names = sorted(PROBLEMS)
    print(f"load average: {os.getloadavg()}")
    print(f"{'problem':<8}" + "".join(f"{s:>15}" for s in SOLVERS))
    totals = {s: 0 for s in SOLVERS}
    cpu = {s: [] for s in SOLVERS}
    rows = {}
    for r in range(args.repeat):
        for s, run in SOLVERS.items():
            t0 = time.process_time()
            for name in names:
                out = run(PROBLEMS[name])
                if r == 0:
                    rows.setdefault(name, {})[s] = out
            cpu[s].append(time.process_time() - t0)
    for name in names:
        cells = []
        for s in SOLVERS:
            solved, nit, _ = rows[name][s]
            totals[s] += solved
            cells.append(f"{nit:>5} {'ok' if solved else '--':>3}")
        print(f"{name:<8}" + "".join(f"{c:>15}" for c in cells))
    print(f"{'solved':<8}" + "".join(f"{f'{totals[s]}/{len(names)}':>15}" for s in SOLVERS))
    print(f"{'cpu s':<8}" + "".join(f"{np.median(cpu[s]):>15.3f}" for s in SOLVERS))
    if args.markdown:
        print("\n| problem | suite | " + " | ".join(SOLVERS) + " |")
        print("|---|---|" + "---|" * len(SOLVERS))
        for name in names:
            cells = [f"{rows[name][s][1]}{'' if rows[name][s][0] else ' --'}" for s in SOLVERS]
            suite = "Rust" if name in RUST_SUITE else "Python"
            print(f"| {name.upper()} | {suite} | " + " | ".join(cells) + " |")
        print(f"| **solved** | | " + " | ".join(f"**{totals[s]}/{len(names)}**" for s in SOLVERS) + " |")
        print("| CPU s, all | | " + " | ".join(f"{np.median(cpu[s]):.3f}" for s in SOLVERS) + " |")


if __name__ == "__main__":
    main()
