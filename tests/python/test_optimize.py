"""adjconf.optimize.minimize against published Hock–Schittkowski optima and scipy's SLSQP."""

import math

import numpy as np
import pytest

from adjconf.errors import InvalidInputError, NonFiniteError, SizeMismatchError
from adjconf.optimize import minimize

try:
    import scipy.optimize as so
except ImportError:  # scipy is an optional test dependency
    so = None


def rel_err(f, f_star):
    return abs(f - f_star) / max(1.0, abs(f_star))


# ── problems (W. Hock, K. Schittkowski, Test Examples for NLP Codes, 1981) ──


def hs071():
    fun = lambda x: x[0] * x[3] * (x[0] + x[1] + x[2]) + x[2]
    jac = lambda x: np.array(
        [
            x[3] * (2 * x[0] + x[1] + x[2]),
            x[0] * x[3],
            x[0] * x[3] + 1.0,
            x[0] * (x[0] + x[1] + x[2]),
        ]
    )
    cons = [
        {"type": "ineq", "fun": lambda x: np.prod(x) - 25.0,
         "jac": lambda x: np.array([x[1] * x[2] * x[3], x[0] * x[2] * x[3], x[0] * x[1] * x[3], x[0] * x[1] * x[2]])},
        {"type": "eq", "fun": lambda x: np.dot(x, x) - 40.0, "jac": lambda x: 2.0 * x},
    ]
    return dict(fun=fun, jac=jac, x0=[1.0, 5.0, 5.0, 1.0], bounds=[(1, 5)] * 4, constraints=cons,
                f_star=17.0140173, x_star=[1.0, 4.7429994, 3.8211503, 1.3794082])


def hs035():
    fun = lambda x: (9 - 8 * x[0] - 6 * x[1] - 4 * x[2] + 2 * x[0] ** 2 + 2 * x[1] ** 2 + x[2] ** 2
                     + 2 * x[0] * x[1] + 2 * x[0] * x[2])
    jac = lambda x: np.array([-8 + 4 * x[0] + 2 * x[1] + 2 * x[2], -6 + 4 * x[1] + 2 * x[0], -4 + 2 * x[2] + 2 * x[0]])
    cons = {"type": "ineq", "fun": lambda x: 3 - x[0] - x[1] - 2 * x[2], "jac": lambda x: np.array([-1.0, -1.0, -2.0])}
    return dict(fun=fun, jac=jac, x0=[0.5, 0.5, 0.5], bounds=[(0, None)] * 3, constraints=[cons],
                f_star=1 / 9, x_star=[4 / 3, 7 / 9, 4 / 9])


def hs006():
    return dict(fun=lambda x: (1 - x[0]) ** 2, jac=lambda x: np.array([-2 * (1 - x[0]), 0.0]), x0=[-1.2, 1.0],
                bounds=None,
                constraints=[{"type": "eq", "fun": lambda x: 10 * (x[1] - x[0] ** 2),
                              "jac": lambda x: np.array([[-20 * x[0], 10.0]])}],
                f_star=0.0, x_star=[1.0, 1.0])


def hs014():
    s7 = math.sqrt(7)
    return dict(
        fun=lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2,
        jac=lambda x: np.array([2 * (x[0] - 2), 2 * (x[1] - 1)]),
        x0=[2.0, 2.0], bounds=None,
        constraints=[
            {"type": "eq", "fun": lambda x: x[0] - 2 * x[1] + 1, "jac": lambda x: np.array([1.0, -2.0])},
            {"type": "ineq", "fun": lambda x: -x[0] ** 2 / 4 - x[1] ** 2 + 1, "jac": lambda x: np.array([-x[0] / 2, -2 * x[1]])},
        ],
        f_star=9 - 2.875 * s7, x_star=[0.5 * (s7 - 1), 0.25 * (s7 + 1)])


def hs038():
    def fun(x):
        return (100 * (x[1] - x[0] ** 2) ** 2 + (1 - x[0]) ** 2 + 90 * (x[3] - x[2] ** 2) ** 2 + (1 - x[2]) ** 2
                + 10.1 * ((x[1] - 1) ** 2 + (x[3] - 1) ** 2) + 19.8 * (x[1] - 1) * (x[3] - 1))

    def jac(x):
        return np.array([
            -400 * x[0] * (x[1] - x[0] ** 2) - 2 * (1 - x[0]),
            200 * (x[1] - x[0] ** 2) + 20.2 * (x[1] - 1) + 19.8 * (x[3] - 1),
            -360 * x[2] * (x[3] - x[2] ** 2) - 2 * (1 - x[2]),
            180 * (x[3] - x[2] ** 2) + 20.2 * (x[3] - 1) + 19.8 * (x[1] - 1),
        ])

    return dict(fun=fun, jac=jac, x0=[-3.0, -1.0, -3.0, -1.0], bounds=[(-10, 10)] * 4, constraints=[],
                f_star=0.0, x_star=[1.0] * 4)


def hs043():
    fun = lambda x: x[0] ** 2 + x[1] ** 2 + 2 * x[2] ** 2 + x[3] ** 2 - 5 * x[0] - 5 * x[1] - 21 * x[2] + 7 * x[3]
    jac = lambda x: np.array([2 * x[0] - 5, 2 * x[1] - 5, 4 * x[2] - 21, 2 * x[3] + 7])

    def c(x):  # all three as one array-valued constraint
        return np.array([
            8 - x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - x[3] ** 2 - x[0] + x[1] - x[2] + x[3],
            10 - x[0] ** 2 - 2 * x[1] ** 2 - x[2] ** 2 - 2 * x[3] ** 2 + x[0] + x[3],
            5 - 2 * x[0] ** 2 - x[1] ** 2 - x[2] ** 2 - 2 * x[0] + x[1] + x[3],
        ])

    def dc(x):
        return np.array([
            [-2 * x[0] - 1, -2 * x[1] + 1, -2 * x[2] - 1, -2 * x[3] + 1],
            [-2 * x[0] + 1, -4 * x[1], -2 * x[2], -4 * x[3] + 1],
            [-4 * x[0] - 2, -2 * x[1] + 1, -2 * x[2], 1.0],
        ])

    return dict(fun=fun, jac=jac, x0=[0.0] * 4, bounds=None, constraints=[{"type": "ineq", "fun": c, "jac": dc}],
                f_star=-44.0, x_star=[0.0, 1.0, 2.0, -1.0])


def hs100():
    def fun(x):
        return ((x[0] - 10) ** 2 + 5 * (x[1] - 12) ** 2 + x[2] ** 4 + 3 * (x[3] - 11) ** 2 + 10 * x[4] ** 6
                + 7 * x[5] ** 2 + x[6] ** 4 - 4 * x[5] * x[6] - 10 * x[5] - 8 * x[6])

    def jac(x):
        return np.array([2 * (x[0] - 10), 10 * (x[1] - 12), 4 * x[2] ** 3, 6 * (x[3] - 11), 60 * x[4] ** 5,
                         14 * x[5] - 4 * x[6] - 10, 4 * x[6] ** 3 - 4 * x[5] - 8])

    def c(x):
        return np.array([
            127 - 2 * x[0] ** 2 - 3 * x[1] ** 4 - x[2] - 4 * x[3] ** 2 - 5 * x[4],
            282 - 7 * x[0] - 3 * x[1] - 10 * x[2] ** 2 - x[3] + x[4],
            196 - 23 * x[0] - x[1] ** 2 - 6 * x[5] ** 2 + 8 * x[6],
            -4 * x[0] ** 2 - x[1] ** 2 + 3 * x[0] * x[1] - 2 * x[2] ** 2 - 5 * x[5] + 11 * x[6],
        ])

    def dc(x):
        return np.array([
            [-4 * x[0], -12 * x[1] ** 3, -1, -8 * x[3], -5, 0, 0],
            [-7, -3, -20 * x[2], -1, 1, 0, 0],
            [-23, -2 * x[1], 0, 0, 0, -12 * x[5], 8],
            [-8 * x[0] + 3 * x[1], -2 * x[1] + 3 * x[0], -4 * x[2], 0, 0, -5, 11],
        ], dtype=float)

    return dict(fun=fun, jac=jac, x0=[1.0, 2.0, 0.0, 4.0, 0.0, 1.0, 1.0], bounds=None,
                constraints=[{"type": "ineq", "fun": c, "jac": dc}], f_star=680.6300573,
                x_star=[2.330499, 1.951372, -0.4775414, 4.365726, -0.6244870, 1.038131, 1.594227])


PROBLEMS = {"hs006": hs006, "hs014": hs014, "hs035": hs035, "hs038": hs038, "hs043": hs043, "hs071": hs071,
            "hs100": hs100}


@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_published_optimum(name):
    p = PROBLEMS[name]()
    res = minimize(p["fun"], p["x0"], jac=p["jac"], bounds=p["bounds"], constraints=p["constraints"])
    assert res.success, res.message
    assert res.status == 0
    assert rel_err(res.fun, p["f_star"]) <= 1e-6
    np.testing.assert_allclose(res.x, p["x_star"], atol=1e-4 * max(1.0, np.max(np.abs(p["x_star"]))))
    assert res.nit >= 1 and res.maxcv <= 1e-7


@pytest.mark.skipif(so is None, reason="scipy not installed")
@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_agrees_with_scipy_slsqp(name):
    p = PROBLEMS[name]()
    ours = minimize(p["fun"], p["x0"], jac=p["jac"], bounds=p["bounds"], constraints=p["constraints"])
    ref = so.minimize(p["fun"], p["x0"], jac=p["jac"], bounds=p["bounds"], constraints=p["constraints"],
                      method="SLSQP", options={"ftol": 1e-10, "maxiter": 500})
    # At a tight ftol SLSQP often stops with status 8 ("positive directional
    # derivative") once it cannot improve any further; its point is still the answer.
    assert ref.success or ref.status == 8, ref.message
    assert abs(ours.fun - ref.fun) <= 1e-6 * max(1.0, abs(ref.fun))


def test_multipliers_follow_scipy_sign_conventions():
    p = hs071()
    res = minimize(p["fun"], p["x0"], jac=p["jac"], bounds=p["bounds"], constraints=p["constraints"])
    m = res.multipliers
    assert set(m) == {"eq", "ineq", "bounds"}
    assert m["ineq"].shape == (1,) and m["eq"].shape == (1,) and m["bounds"].shape == (4,)
    assert m["ineq"][0] > 0  # the product constraint is active
    assert m["bounds"][0] > 0  # x1 sits on its lower bound
    # stationarity rebuilt from the user's own derivatives
    x = res.x
    jc = [c["jac"](x) for c in p["constraints"]]
    grad_l = p["jac"](x) - m["ineq"][0] * jc[0] - m["eq"][0] * jc[1] - m["bounds"]
    assert np.max(np.abs(grad_l)) < 1e-6


def test_scalar_and_array_constraints_and_bounds_object():
    # minimise (x-2)² + (y-1)² with x + y <= 2 (scalar) and x >= 0.5 via Bounds
    fun = lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2
    jac = lambda x: np.array([2 * (x[0] - 2), 2 * (x[1] - 1)])
    con = {"type": "ineq", "fun": lambda x: 2 - x[0] - x[1], "jac": lambda x: [-1.0, -1.0]}
    res = minimize(fun, [0.0, 0.0], jac=jac, bounds=[(0.5, None), (None, None)], constraints=con)
    assert res.success
    np.testing.assert_allclose(res.x, [1.5, 0.5], atol=1e-7)
    if so is not None:
        res2 = minimize(fun, [0.0, 0.0], jac=jac, bounds=so.Bounds([0.5, -np.inf], [np.inf, np.inf]), constraints=[con])
        np.testing.assert_allclose(res2.x, res.x, atol=1e-9)


def test_quadratic_with_hessian_converges_in_two_iterations():
    P = np.array([[4.0, 1.0], [1.0, 2.0]])
    q = np.array([1.0, 1.0])
    fun = lambda x: 0.5 * x @ P @ x + q @ x
    jac = lambda x: P @ x + q
    cons = [{"type": "eq", "fun": lambda x: x[0] + x[1] - 1, "jac": lambda x: np.array([1.0, 1.0])}]
    res = minimize(fun, [5.0, -3.0], jac=jac, constraints=cons, hess=lambda x: P, bounds=[(0.5, 0.7), (None, None)])
    assert res.success and res.nit <= 2
    # By hand: on x0 + x1 = 1 the objective falls as x0 decreases (slope
    # 3.5 - 2.5 at x0 = 0.5), so the lower bound x0 = 0.5 is active.
    np.testing.assert_allclose(res.x, [0.5, 0.5], atol=1e-8)
    assert res.multipliers["bounds"][0] > 0


def test_locally_infeasible_is_not_success():
    cons = [{"type": "ineq", "fun": lambda x: -(x[0] ** 2) - 1.0, "jac": lambda x: np.array([-2 * x[0]])}]
    res = minimize(lambda x: x[0], [3.0], jac=lambda x: np.array([1.0]), constraints=cons)
    assert not res.success
    assert res.status == 4 and res.status_name == "locally_infeasible"
    assert res.violated and res.violated[0][0] == "ineq"


class MyError(Exception):
    pass


def test_callback_exceptions_propagate():
    def bad_fun(x):
        raise MyError("from fun")

    with pytest.raises(MyError, match="from fun"):
        minimize(bad_fun, [1.0], jac=lambda x: np.array([1.0]))

    calls = {"n": 0}

    def bad_jac(x):
        calls["n"] += 1
        if calls["n"] > 1:
            raise MyError("from jac")
        return 2 * x

    with pytest.raises(MyError, match="from jac"):
        minimize(lambda x: float(x @ x), [1.0, 2.0], jac=bad_jac, options={"maxiter": 50})

    def bad_con(x):
        raise KeyError("con")

    # the constraint is evaluated once in Python to size it: still the user's exception
    with pytest.raises(KeyError):
        minimize(lambda x: x[0] ** 2, [1.0], jac=lambda x: 2 * x,
                 constraints={"type": "eq", "fun": bad_con, "jac": lambda x: [1.0]})


def test_bad_arguments_name_the_argument():
    f = lambda x: float(x @ x)
    g = lambda x: 2 * x
    with pytest.raises(TypeError, match="fun"):
        minimize(None, [1.0], jac=g)
    with pytest.raises(TypeError, match="args"):
        minimize(f, [1.0], g)  # the third positional argument is scipy's args
    with pytest.raises(TypeError, match="jac"):
        minimize(f, [1.0], jac="4-point")
    with pytest.raises(SizeMismatchError, match="x0"):
        minimize(f, [[1.0, 2.0]], jac=g)
    with pytest.raises(NonFiniteError, match="x0"):
        minimize(f, [1.0, np.nan], jac=g)
    with pytest.raises(SizeMismatchError, match="bounds"):
        minimize(f, [1.0, 2.0], jac=g, bounds=[(0, 1)])
    with pytest.raises(InvalidInputError, match=r"bounds\[0\]"):
        minimize(f, [1.0], jac=g, bounds=[(2, 1)])
    with pytest.raises(InvalidInputError, match=r"constraints\[0\].type"):
        minimize(f, [1.0], jac=g, constraints=[{"type": "le", "fun": f, "jac": g}])
    with pytest.raises(TypeError, match=r"constraints\[0\].jac"):
        minimize(f, [1.0], jac=g, constraints=[{"type": "eq", "fun": f, "jac": 3}])
    with pytest.raises(InvalidInputError, match="options"):
        minimize(f, [1.0], jac=g, options={"maxiterations": 3})
    with pytest.raises(TypeError, match="options"):
        minimize(f, [1.0], jac=g, options=[1])
    for bad in (0, -1, 2.5, float("inf")):
        with pytest.raises(InvalidInputError, match="options.maxiter"):
            minimize(f, [1.0], jac=g, options={"maxiter": bad})
    with pytest.raises(InvalidInputError, match="options.ftol"):
        minimize(f, [1.0], jac=g, tol=-1.0)
    with pytest.raises(InvalidInputError, match="method"):
        minimize(f, [1.0], jac=g, method="Nelder-Mead")
    with pytest.raises(SizeMismatchError, match=r"jac: expected an array of shape \(2,\)"):
        minimize(f, [1.0, 2.0], jac=lambda x: np.ones(3))
    with pytest.raises(NonFiniteError, match=r"problem.objective"):
        minimize(lambda x: float("nan"), [1.0], jac=g)
    with pytest.raises(NonFiniteError, match=r"problem.equalities"):
        minimize(f, [1.0], jac=g, constraints={"type": "eq", "fun": lambda x: np.nan})
    with pytest.raises(SizeMismatchError, match="hess"):
        minimize(f, [1.0, 2.0], jac=g, hess=lambda x: np.eye(3))


# ── scipy's argument forms (each first reproduced as rejected or misread) ──


def test_scipy_signature_args_method_and_derivative_forms():
    fun = lambda x, a: (x[0] - a) ** 2 + 2 * (x[1] + a) ** 2
    grad = lambda x, a: np.array([2 * (x[0] - a), 4 * (x[1] + a)])
    for jac in (None, False, "2-point", "3-point", "cs", grad):
        res = minimize(fun, [0.0, 0.0], (1.5,), "SLSQP", jac=jac)
        assert res.success, (jac, res.message)
        np.testing.assert_allclose(res.x, [1.5, -1.5], atol=1e-5)
        np.testing.assert_allclose(res.jac, grad(res.x, 1.5), atol=1e-5)
    res = minimize(lambda x, a: (fun(x, a), grad(x, a)), [0.0, 0.0], args=(1.5,), method="slsqp", jac=True)
    assert res.success and np.allclose(res.x, [1.5, -1.5], atol=1e-7)
    res = minimize(fun, [0.0, 0.0], args=(1.5,), method="trust-constr", jac=grad, constraints=None, bounds=[])
    assert res.success


def test_constraint_objects_and_upper_case_type():
    so = pytest.importorskip("scipy.optimize")
    fun = lambda x: (x[0] - 2) ** 2 + (x[1] - 1) ** 2
    # x0 + x1 <= 2 three ways, and x0 >= 0.5 as a Bounds object with 1-element arrays
    forms = [
        {"type": "INEQ", "fun": lambda x: 2 - x[0] - x[1]},
        so.LinearConstraint([[1.0, 1.0]], -np.inf, 2.0),
        so.NonlinearConstraint(lambda x: x[0] + x[1], -np.inf, 2.0),
    ]
    for con in forms:
        res = minimize(fun, [0.0, 0.0], method="SLSQP", constraints=con,
                       bounds=[(np.array([0.5]), None), (None, np.array([10.0]))])
        assert res.success, res.message
        np.testing.assert_allclose(res.x, [1.5, 0.5], atol=1e-6)
    eq = minimize(fun, [0.0, 0.0], constraints={"type": "EQ", "fun": lambda x: x[0] - x[1]})
    np.testing.assert_allclose(eq.x, [1.5, 1.5], atol=1e-6)
    two_sided = minimize(fun, [0.0, 0.0], constraints=so.NonlinearConstraint(lambda x: x[0] + x[1], 0.5, 2.0))
    np.testing.assert_allclose(two_sided.x, [1.5, 0.5], atol=1e-6)
    assert two_sided.multipliers["ineq"].shape == (2,)


def test_sparse_jacobians_and_hessian():
    sp = pytest.importorskip("scipy.sparse")
    fun = lambda x: x @ x
    con = {"type": "eq", "fun": lambda x: x[0] + x[1] - 1, "jac": lambda x: sp.csr_matrix([[1.0, 1.0]])}
    res = minimize(fun, [3.0, 0.0], jac=lambda x: 2 * x, hess=lambda x: sp.identity(2) * 2, constraints=con)
    assert res.success
    np.testing.assert_allclose(res.x, [0.5, 0.5], atol=1e-8)


def test_hess_is_the_objectives_and_scalar_for_one_variable():
    # Nocedal & Wright, Example 15.4 (the Maratos effect): min 2(x² + y² − 1) − x
    # s.t. x² + y² = 1, solution (1, 0). hess= is ∇²f only (scipy's meaning);
    # the constraint's curvature must still enter the Lagrangian.
    fun = lambda x: 2 * (x[0] ** 2 + x[1] ** 2 - 1) - x[0]
    jac = lambda x: np.array([4 * x[0] - 1, 4 * x[1]])
    con = {"type": "eq", "fun": lambda x: x[0] ** 2 + x[1] ** 2 - 1, "jac": lambda x: 2 * x}
    x0 = [math.cos(0.8), math.sin(0.8)]
    exact = minimize(fun, x0, jac=jac, hess=lambda x: 4 * np.eye(2), constraints=con)
    assert exact.success and np.allclose(exact.x, [1, 0], atol=1e-7)
    assert exact.nit <= 8, exact.nit
    one = minimize(lambda x: (x[0] - 3) ** 2, [0.0], jac=lambda x: 2 * (x - 3), hess=lambda x: 2)
    assert one.success and abs(one.x[0] - 3) < 1e-9 and one.nit <= 2
    hp = minimize(fun, x0, jac=jac, hessp=lambda x, p: 4 * p, constraints=con)
    assert hp.success and np.allclose(hp.x, [1, 0], atol=1e-7)


def test_hessian_update_strategies_are_accepted():
    so = pytest.importorskip("scipy.optimize")
    fun = lambda x: (x[0] - 1) ** 2 + (x[1] - 2) ** 4
    for strategy in (so.BFGS(), so.SR1()):
        res = minimize(fun, [0.0, 0.0], method="trust-constr", hess=strategy,
                       constraints=so.NonlinearConstraint(lambda x: x[0] ** 2 + x[1], -np.inf, 3.0, hess=so.BFGS()))
        assert res.success, res.message


def test_callback_forms_and_stop_iteration():
    fun = lambda x: (x[0] - 1) ** 2 + (x[1] + 2) ** 2 + x[0] ** 4
    seen = []
    res = minimize(fun, [3.0, 3.0], callback=lambda x: seen.append(x.copy()))
    assert res.success and len(seen) == res.nit and np.allclose(seen[-1], res.x)
    results = []

    def with_result(intermediate_result):
        results.append(intermediate_result)

    minimize(fun, [3.0, 3.0], callback=with_result)
    assert results and {"x", "fun"} <= set(results[-1])

    def stop(intermediate_result):
        raise StopIteration

    res = minimize(fun, [3.0, 3.0], callback=stop)
    assert not res.success and res.status == 99 and res.nit == 1
    assert res.message.startswith("`callback` raised `StopIteration`")


def test_scipy_options_and_tol():
    fun = lambda x: (x[0] - 1) ** 2 + 10 * (x[1] - x[0] ** 2) ** 2
    res = minimize(fun, [-1.0, 2.0], tol=1e-10, options={"disp": False, "ftol": 1e-10, "maxiter": 500,
                                                         "eps": 1e-8, "iprint": 0})
    assert res.success and np.allclose(res.x, [1, 1], atol=1e-5)
    limited = minimize(fun, [-1.0, 2.0], options={"maxiter": 2})
    assert not limited.success and limited.status == 9 and limited.nit == 2


def test_nit_is_one_at_an_optimal_start():
    res = minimize(lambda x: (x[0] - 1) ** 2, [1.0], jac=lambda x: 2 * (x - 1))
    assert res.success and res.nit == 1 and res.x[0] == 1.0


def test_infinite_gradient_at_an_accepted_point_is_a_failed_result():
    # sqrt(|x|) is minimised at 0, where its gradient is infinite
    fun = lambda x: math.sqrt(abs(x[0]))
    jac = lambda x: np.array([np.sign(x[0]) * 0.5 / math.sqrt(abs(x[0]))]) if x[0] != 0 else np.array([np.inf])
    res = minimize(fun, [0.0], jac=jac, bounds=[(0, 1)])
    assert not res.success and res.status == 11 and "non-finite" in res.message
    assert res.x[0] == 0.0


def test_flat_start_is_left_with_exact_hessians():
    # HS025 starts on a plateau: gradient 2.5e-8, f = 32.8 (f* = 0); the
    # relative gradient there is 2e-8. With its exact Hessian the model sees
    # how flat it is and the solve leaves (IPOPT: 36 iterations).
    ca = pytest.importorskip("casadi")
    from hs_problems import PROBLEMS
    from test_minimize_hs import casadi_call

    p = PROBLEMS["hs025"]
    assert ca is not None
    res = minimize(**casadi_call(p, with_hessian=True), options={"maxiter": 300})
    assert res.success and res.fun < 1e-10 and res.nit > 2


def test_hs100_meets_its_termination_test():
    p = hs100()
    for jac in (p["jac"], None):
        res = minimize(p["fun"], p["x0"], jac=jac, constraints=p["constraints"] if jac else
                       [{"type": "ineq", "fun": p["constraints"][0]["fun"]}])
        assert res.success, res.message
        assert rel_err(res.fun, p["f_star"]) <= 1e-6 and res.nit < 100
