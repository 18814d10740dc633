"""adjconf.optimize.minimize against published Hock–Schittkowski optima and scipy's SLSQP."""

import math

import numpy as np
import pytest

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
    res = minimize(p["fun"], p["x0"], p["jac"], bounds=p["bounds"], constraints=p["constraints"])
    assert res.success, res.message
    assert res.status == 0
    assert rel_err(res.fun, p["f_star"]) <= 1e-6
    np.testing.assert_allclose(res.x, p["x_star"], atol=1e-4 * max(1.0, np.max(np.abs(p["x_star"]))))
    assert res.nit >= 1 and res.maxcv <= 1e-7


@pytest.mark.skipif(so is None, reason="scipy not installed")
@pytest.mark.parametrize("name", sorted(PROBLEMS))
def test_agrees_with_scipy_slsqp(name):
    p = PROBLEMS[name]()
    ours = minimize(p["fun"], p["x0"], p["jac"], bounds=p["bounds"], constraints=p["constraints"])
    ref = so.minimize(p["fun"], p["x0"], jac=p["jac"], bounds=p["bounds"], constraints=p["constraints"],
                      method="SLSQP", options={"ftol": 1e-10, "maxiter": 500})
    # At a tight ftol SLSQP often stops with status 8 ("positive directional
    # derivative") once it cannot improve any further; its point is still the answer.
    assert ref.success or ref.status == 8, ref.message
    assert abs(ours.fun - ref.fun) <= 1e-6 * max(1.0, abs(ref.fun))


def test_multipliers_follow_scipy_sign_conventions():
    p = hs071()
    res = minimize(p["fun"], p["x0"], p["jac"], bounds=p["bounds"], constraints=p["constraints"])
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
    res = minimize(fun, [0.0, 0.0], jac, bounds=[(0.5, None), (None, None)], constraints=con)
    assert res.success
    np.testing.assert_allclose(res.x, [1.5, 0.5], atol=1e-7)
    if so is not None:
        res2 = minimize(fun, [0.0, 0.0], jac, bounds=so.Bounds([0.5, -np.inf], [np.inf, np.inf]), constraints=[con])
        np.testing.assert_allclose(res2.x, res.x, atol=1e-9)


def test_quadratic_with_hessian_converges_in_two_iterations():
    P = np.array([[4.0, 1.0], [1.0, 2.0]])
    q = np.array([1.0, 1.0])
    fun = lambda x: 0.5 * x @ P @ x + q @ x
    jac = lambda x: P @ x + q
    cons = [{"type": "eq", "fun": lambda x: x[0] + x[1] - 1, "jac": lambda x: np.array([1.0, 1.0])}]
    res = minimize(fun, [5.0, -3.0], jac, constraints=cons, hess=lambda x: P, bounds=[(0.5, 0.7), (None, None)])
    assert res.success and res.nit <= 2
    # By hand: on x0 + x1 = 1 the objective falls as x0 decreases (slope
    # 3.5 - 2.5 at x0 = 0.5), so the lower bound x0 = 0.5 is active.
    np.testing.assert_allclose(res.x, [0.5, 0.5], atol=1e-8)
    assert res.multipliers["bounds"][0] > 0


def test_locally_infeasible_is_not_success():
    cons = [{"type": "ineq", "fun": lambda x: -(x[0] ** 2) - 1.0, "jac": lambda x: np.array([-2 * x[0]])}]
    res = minimize(lambda x: x[0], [3.0], lambda x: np.array([1.0]), constraints=cons)
    assert not res.success
    assert res.status == 2 and res.status_name == "locally_infeasible"
    assert res.violated and res.violated[0][0] == "ineq"


class MyError(Exception):
    pass


def test_callback_exceptions_propagate():
    def bad_fun(x):
        raise MyError("from fun")

    with pytest.raises(MyError, match="from fun"):
        minimize(bad_fun, [1.0], lambda x: np.array([1.0]))

    calls = {"n": 0}

    def bad_jac(x):
        calls["n"] += 1
        if calls["n"] > 1:
            raise MyError("from jac")
        return 2 * x

    with pytest.raises(MyError, match="from jac"):
        minimize(lambda x: float(x @ x), [1.0, 2.0], bad_jac, options={"maxiter": 50})

    def bad_con(x):
        raise KeyError("con")

    # the constraint is evaluated once in Python to size it: still the user's exception
    with pytest.raises(KeyError):
        minimize(lambda x: x[0] ** 2, [1.0], lambda x: 2 * x,
                 constraints={"type": "eq", "fun": bad_con, "jac": lambda x: [1.0]})


def test_bad_arguments_name_the_argument():
    f = lambda x: float(x @ x)
    g = lambda x: 2 * x
    with pytest.raises(TypeError, match="fun"):
        minimize(None, [1.0], g)
    with pytest.raises(TypeError, match="jac"):
        minimize(f, [1.0], None)
    with pytest.raises(ValueError, match="x0"):
        minimize(f, [[1.0, 2.0]], g)
    with pytest.raises(ValueError, match="x0"):
        minimize(f, [1.0, np.nan], g)
    with pytest.raises(ValueError, match="bounds"):
        minimize(f, [1.0, 2.0], g, bounds=[(0, 1)])
    with pytest.raises(ValueError, match=r"bounds\[0\]"):
        minimize(f, [1.0], g, bounds=[(2, 1)])
    with pytest.raises(ValueError, match=r"constraints\[0\].type"):
        minimize(f, [1.0], g, constraints=[{"type": "le", "fun": f, "jac": g}])
    with pytest.raises(TypeError, match=r"constraints\[0\].jac"):
        minimize(f, [1.0], g, constraints=[{"type": "eq", "fun": f}])
    with pytest.raises(ValueError, match="options"):
        minimize(f, [1.0], g, options={"maxiterations": 3})
    with pytest.raises(ValueError, match="settings.max_iterations"):
        minimize(f, [1.0], g, options={"maxiter": 0})
    with pytest.raises(ValueError, match=r"jac: expected an array of shape \(2,\)"):
        minimize(f, [1.0, 2.0], lambda x: np.ones(3))
    with pytest.raises(ValueError, match=r"problem.objective"):
        minimize(lambda x: float("nan"), [1.0], g)
