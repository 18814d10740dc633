"""minimize on Hock–Schittkowski problems (tests/python/hs_problems.py) against their published f*.

Three ways of calling it, as a scipy user would: finite differences only
(``jac=None`` and constraint dicts without ``jac``); exact gradients and
Jacobians with the solver's BFGS; and exact gradients plus exact Hessians
(``hess=`` the objective's, the constraints' through
``NonlinearConstraint(hess=...)``), which exercises the treatment of
indefinite Hessians. Exact derivatives come from casadi's algorithmic
differentiation, an independent source.
"""

import math

import numpy as np
import pytest

from adjconf.optimize import minimize
from hs_problems import PROBLEMS, RUST_SUITE

NAMES = sorted(PROBLEMS)


def rel_err(f, f_star):
    return abs(f - f_star) / max(1.0, abs(f_star))


def numpy_call(p):
    cons = []
    if p.eq(np.array(p.x0), np):
        cons.append({"type": "eq", "fun": lambda x: np.array(p.eq(x, np), dtype=float)})
    if p.ineq(np.array(p.x0), np):
        cons.append({"type": "ineq", "fun": lambda x: np.array(p.ineq(x, np), dtype=float)})
    bounds = list(zip([None if math.isinf(v) else v for v in p.lo], [None if math.isinf(v) else v for v in p.hi]))
    return dict(fun=lambda x: p.f(x, np), x0=p.x0, bounds=bounds, constraints=cons)


def casadi_call(p, with_hessian):
    ca = pytest.importorskip("casadi")
    so = pytest.importorskip("scipy.optimize")
    x = ca.SX.sym("x", p.n)
    xs = [x[i] for i in range(p.n)]
    f = p.f(xs, ca)
    fun = ca.Function("f", [x], [f])
    grad = ca.Function("g", [x], [ca.gradient(f, x)])
    hess = ca.Function("h", [x], [ca.hessian(f, x)[0]])
    cons = []
    for kind, exprs in (("eq", p.eq(xs, ca)), ("ineq", p.ineq(xs, ca))):
        if not exprs:
            continue
        c = ca.vertcat(*exprs)
        v = ca.SX.sym("v", c.numel())
        cf = ca.Function("c", [x], [c])
        cj = ca.Function("j", [x], [ca.jacobian(c, x)])
        ch = ca.Function("hc", [x, v], [ca.hessian(ca.dot(v, c), x)[0]])
        lb = np.zeros(c.numel())
        ub = np.zeros(c.numel()) if kind == "eq" else np.full(c.numel(), np.inf)
        cons.append(so.NonlinearConstraint(
            lambda z, cf=cf: np.array(cf(z)).reshape(-1), lb, ub,
            jac=lambda z, cj=cj: np.array(cj(z)),
            hess=(lambda z, w, ch=ch: np.array(ch(z, w))) if with_hessian else None))
    bounds = so.Bounds(p.lo, p.hi)
    call = dict(fun=lambda z: float(fun(z)), x0=p.x0, jac=lambda z: np.array(grad(z)).reshape(-1),
                bounds=bounds, constraints=cons)
    if with_hessian:
        call["hess"] = lambda z: np.array(hess(z))
    return call


@pytest.mark.parametrize("name", NAMES + sorted(RUST_SUITE))
def test_statement_reproduces_published_optimum(name):
    p = PROBLEMS.get(name) or RUST_SUITE[name]
    if p.x_star is None:
        pytest.skip("no unique published x* (HS008, HS009)")
    x = np.array(p.x_star)
    # x* is printed to 7 digits: f(x*) and feasibility hold to that accuracy
    assert rel_err(p.f(x, np), p.f_star) <= 1e-5
    scale = max(1.0, float(np.max(np.abs(x))))
    for c in p.eq(x, np):
        assert abs(c) <= 1e-4 * scale
    for c in p.ineq(x, np):
        assert c >= -1e-4 * scale
    assert np.all(x >= np.array(p.lo) - 1e-9) and np.all(x <= np.array(p.hi) + 1e-9)


# Other KKT points these starts lead to (independently checked: the point
# satisfies the constraints and the objective value is the one printed).
# HS016 from (−2, 1) (projected to (−0.5, 1)) reaches its local minimum
# (−0.5, 1/√2), f = 23.1446609 (scipy's SLSQP too; IPOPT reaches f* = 0.25).
# HS033 from (0, 0, 3) keeps x₂ = 0 on its bound, where ∇f and both
# constraint gradients vanish along x₂: the KKT point (0, 0, 2), f = −4, a
# saddle. Without Hessians nothing shows it (scipy's SLSQP stops there too);
# with exact Hessians the second-order check steps off it along x₂ and the
# solve reaches √2 − 6 (as IPOPT does from its interior start).
OTHER_KKT_POINT = {"hs016": ([-0.5, 1 / math.sqrt(2)], 23.1446609), "hs033": ([0.0, 0.0, 2.0], -4.0)}
# With exact Hessians: HS016 as above; the Rust suite's HS002 (Rosenbrock
# with x₂ ≥ 1.5) from (−2, 1) reaches the other local minimum on the bound,
# x₁ = −1.2210262 (the root of ∂f/∂x₁ = 0 at x₂ = 1.5), f = 4.9412293
# (IPOPT too).
OTHER_KKT_POINT_HESSIAN = {"hs016": OTHER_KKT_POINT["hs016"], "hs002": ([-1.2210262421, 1.5], 4.9412293180)}


def check(p, res, f_tol, other=OTHER_KKT_POINT):
    if p.name in other:
        x_other, f_other = other[p.name]
        assert res.success, res.message
        np.testing.assert_allclose(res.x, x_other, atol=1e-6)
        assert rel_err(res.fun, f_other) <= 1e-6
        assert rel_err(p.f(np.array(x_other), np), f_other) <= 1e-8
        return
    assert res.success, f"{p.name}: {res.message} (nit {res.nit}, f {res.fun})"
    assert rel_err(res.fun, p.f_star) <= f_tol, (res.fun, p.f_star)
    assert res.maxcv <= 1e-7
    if p.x_star is None:
        return
    x_star = np.array(p.x_star)
    assert np.max(np.abs(res.x - x_star) / np.maximum(1.0, np.abs(x_star))) <= p.x_tol


# HS025 starts on a plateau (gradient 2.5e-8, f = 32.8, relative gradient
# 2e-8): forward differences return an exactly zero gradient and BFGS sees
# no curvature, so both stop there after one iteration, as scipy's SLSQP
# does; only the exact Hessian (test_exact_hessians) leaves it.
FLAT_START = {"hs025"}


@pytest.mark.parametrize("name", NAMES)
def test_finite_differences(name):
    p = PROBLEMS[name]
    if name in FLAT_START:
        pytest.xfail("flat start: see FLAT_START")
    res = minimize(method="SLSQP", **numpy_call(p), options={"maxiter": 300})
    check(p, res, 1e-5)


@pytest.mark.parametrize("name", NAMES)
def test_exact_gradients_bfgs(name):
    p = PROBLEMS[name]
    if name in FLAT_START:
        pytest.xfail("flat start: see FLAT_START")
    res = minimize(method="SLSQP", **casadi_call(p, with_hessian=False), options={"maxiter": 300})
    check(p, res, 1e-6)


@pytest.mark.parametrize("name", NAMES + sorted(RUST_SUITE))
def test_exact_hessians(name):
    # Every HS problem of the project (the Rust suite's too: there the Rust
    # tests use BFGS, so this is their only exact-Hessian run).
    p = PROBLEMS.get(name) or RUST_SUITE[name]
    if name == "hs013":
        pytest.xfail("HS013: no KKT point at the cusp (tests/rust/optim.rs hs013_no_kkt_point_at_the_cusp)")
    res = minimize(method="SLSQP", **casadi_call(p, with_hessian=True), options={"maxiter": 300})
    check(p, res, 1e-6, OTHER_KKT_POINT_HESSIAN)
