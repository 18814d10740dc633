"""Nonlinear optimisation with adjconf's SQP solver, scipy-style.

``minimize`` takes the arguments of ``scipy.optimize.minimize`` (method
SLSQP): scipy users switch by changing one import::

    from adjconf.optimize import minimize      # was: from scipy.optimize import minimize

    res = minimize(fun, x0, jac, bounds=[(0, None), (None, 2)],
                   constraints=[{"type": "ineq", "fun": c, "jac": dc}])
    res.x, res.fun, res.success, res.multipliers["ineq"]

Conventions (scipy's): ``{"type": "eq"}`` means ``fun(x) == 0``,
``{"type": "ineq"}`` means ``fun(x) >= 0``; a constraint ``fun`` may return a
scalar or an array and its ``jac`` the matching ``(m, n)`` (or ``(n,)``)
array; bounds are ``(lo, hi)`` pairs with ``None`` for unbounded, or an
object with ``lb`` / ``ub`` (``scipy.optimize.Bounds``).

Derivatives are required (``jac`` for the objective and for every
constraint). ``hess(x)`` may give the objective's Hessian, used as the
Hessian of the Lagrangian (exact when the constraints are linear); with
``options={"hess_lagrangian": True}`` it is called as
``hess(x, lambda_eq, lambda_ineq)`` and must return
``∇²f − Σ λ_eq,i ∇²c_eq,i − Σ λ_ineq,j ∇²c_ineq,j``. Without ``hess`` a
damped BFGS approximation is used.

Options: ``maxiter`` (200), ``tol`` (1e-7, scaled stationarity and
complementarity), ``feasibility_tol`` (1e-8, absolute), ``time_limit``
(seconds, none), ``history`` (False), ``hess_lagrangian`` (False).
"""

from __future__ import annotations

import math
from typing import Any, Callable, Sequence

import numpy as np

from adjconf import _core

__all__ = ["minimize", "OptimizeResult"]

_OPTIONS = {
    "maxiter": 200,
    "tol": 1e-7,
    "feasibility_tol": 1e-8,
    "time_limit": math.inf,
    "history": False,
    "hess_lagrangian": False,
}


class OptimizeResult(dict):
    """The result of :func:`minimize`: a dict with attribute access, like scipy's.

    Keys: ``x``, ``fun``, ``status`` (0 converged, 1 iteration limit, 2 locally
    infeasible, 3 time limit, 4 QP failure, 5 line-search failure),
    ``status_name``, ``success``, ``message``, ``nit``, ``nfev``, ``njev``,
    ``nqp``, ``maxcv`` (largest violation), ``solve_time`` (s),
    ``multipliers`` (``{"eq", "ineq", "bounds"}``; ``ineq >= 0``; bounds
    ``>= 0`` at a lower and ``<= 0`` at an upper bound), ``violated``
    (``(kind, index, violation)`` when locally infeasible) and ``history``.
    """

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError as exc:
            raise AttributeError(name) from exc

    def __repr__(self) -> str:
        keys = ("message", "success", "status", "fun", "x", "nit")
        return "\n".join(f"{k:>8}: {self[k]!r}" for k in keys if k in self)


def _bounds(bounds: Any, n: int) -> tuple[list[float], list[float]]:
    lo = [-math.inf] * n
    hi = [math.inf] * n
    if bounds is None:
        return lo, hi
    if hasattr(bounds, "lb") and hasattr(bounds, "ub"):
        lb = np.broadcast_to(np.asarray(bounds.lb, dtype=float), (n,))
        ub = np.broadcast_to(np.asarray(bounds.ub, dtype=float), (n,))
        return [float(v) for v in lb], [float(v) for v in ub]
    try:
        pairs = list(bounds)
    except TypeError:
        raise TypeError("bounds: must be a sequence of (lo, hi) pairs or a Bounds object") from None
    if len(pairs) != n:
        raise ValueError(f"bounds: expected {n} (lo, hi) pairs, got {len(pairs)}")
    for i, pair in enumerate(pairs):
        try:
            a, b = pair
        except (TypeError, ValueError):
            raise ValueError(f"bounds[{i}]: expected a (lo, hi) pair, got {pair!r}") from None
        try:
            lo[i] = -math.inf if a is None else float(a)
            hi[i] = math.inf if b is None else float(b)
        except (TypeError, ValueError):
            raise TypeError(f"bounds[{i}]: bounds must be numbers or None, got {pair!r}") from None
        if math.isnan(lo[i]) or math.isnan(hi[i]):
            raise ValueError(f"bounds[{i}]: bounds must not be NaN")
        if lo[i] > hi[i]:
            raise ValueError(f"bounds[{i}]: lower bound {lo[i]} exceeds upper bound {hi[i]}")
    return lo, hi


def _stack(kind: str, items: list[tuple[int, dict, int]], n: int):
    """One callable for the values and one for the Jacobian of all constraints of a kind."""
    if not items:
        return 0, None, None
    m = sum(size for _, _, size in items)

    def values(x: np.ndarray) -> np.ndarray:
        out = np.empty(m)
        row = 0
        for k, con, size in items:
            v = np.asarray(con["fun"](x, *con.get("args", ())), dtype=float).reshape(-1)
            if v.size != size:
                raise ValueError(f"constraints[{k}].fun: returned {v.size} values, expected {size}")
            out[row : row + size] = v
            row += size
        return out

    def jacobian(x: np.ndarray) -> np.ndarray:
        out = np.empty((m, n))
        row = 0
        for k, con, size in items:
            j = np.asarray(con["jac"](x, *con.get("args", ())), dtype=float)
            if j.size != size * n:
                raise ValueError(
                    f"constraints[{k}].jac: returned shape {j.shape}, expected ({size}, {n})"
                )
            out[row : row + size] = j.reshape(size, n)
            row += size
        return out

    return m, values, jacobian


def minimize(
    fun: Callable[..., float],
    x0: Any,
    jac: Callable[..., Any],
    bounds: Any = None,
    constraints: Any = (),
    hess: Callable[..., Any] | None = None,
    options: dict | None = None,
    args: Sequence[Any] = (),
) -> OptimizeResult:
    """Minimise ``fun`` subject to bounds and constraints by SQP (see the module docs)."""
    if not callable(fun):
        raise TypeError("fun: must be callable")
    if not callable(jac):
        raise TypeError("jac: must be a callable returning the gradient (derivatives are required)")
    if hess is not None and not callable(hess):
        raise TypeError("hess: must be callable or None")
    try:
        x0 = np.asarray(x0, dtype=float)
    except (TypeError, ValueError):
        raise TypeError("x0: must be an array of numbers") from None
    if x0.ndim == 0:
        x0 = x0.reshape(1)
    if x0.ndim != 1:
        raise ValueError(f"x0: must be one-dimensional, got shape {x0.shape}")
    if x0.size == 0:
        raise ValueError("x0: must not be empty")
    if not np.all(np.isfinite(x0)):
        raise ValueError("x0: values must be finite")
    n = x0.size
    x0 = np.ascontiguousarray(x0)
    args = tuple(args)

    opts = dict(_OPTIONS)
    for key, value in (options or {}).items():
        if key not in _OPTIONS:
            raise ValueError(f"options: unknown option {key!r} (known: {', '.join(sorted(_OPTIONS))})")
        opts[key] = value

    lo, hi = _bounds(bounds, n)

    if isinstance(constraints, dict):
        constraints = [constraints]
    try:
        constraints = list(constraints)
    except TypeError:
        raise TypeError("constraints: must be a dict or a sequence of dicts") from None
    groups: dict[str, list[tuple[int, dict, int]]] = {"eq": [], "ineq": []}
    for k, con in enumerate(constraints):
        if not isinstance(con, dict):
            raise TypeError(f"constraints[{k}]: must be a dict with 'type', 'fun' and 'jac'")
        kind = con.get("type")
        if kind not in ("eq", "ineq"):
            raise ValueError(f"constraints[{k}].type: must be 'eq' or 'ineq', got {kind!r}")
        if not callable(con.get("fun")):
            raise TypeError(f"constraints[{k}].fun: must be callable")
        if not callable(con.get("jac")):
            raise TypeError(f"constraints[{k}].jac: must be callable (derivatives are required)")
        size = np.asarray(con["fun"](x0.copy(), *con.get("args", ())), dtype=float).size
        groups[kind].append((k, con, size))
    m_eq, eq_fun, eq_jac = _stack("eq", groups["eq"], n)
    m_ineq, ineq_fun, ineq_jac = _stack("ineq", groups["ineq"], n)

    def f(x: np.ndarray) -> float:
        v = np.asarray(fun(x, *args), dtype=float)
        if v.size != 1:
            raise ValueError(f"fun: must return a scalar, got shape {v.shape}")
        return float(v.reshape(()))

    def g(x: np.ndarray) -> np.ndarray:
        return np.asarray(jac(x, *args), dtype=float).reshape(-1)

    h = None
    if hess is not None:
        if opts["hess_lagrangian"]:

            def h(x, le, li):
                return np.asarray(hess(x, le, li), dtype=float)

        else:

            def h(x):
                return np.asarray(hess(x, *args), dtype=float)

    raw = _core._minimize(
        f,
        g,
        x0,
        lo,
        hi,
        m_eq,
        eq_fun,
        eq_jac,
        m_ineq,
        ineq_fun,
        ineq_jac,
        h,
        bool(opts["hess_lagrangian"]),
        int(opts["maxiter"]),
        float(opts["tol"]),
        float(opts["feasibility_tol"]),
        float(opts["time_limit"]),
        bool(opts["history"]),
    )
    return OptimizeResult(raw)
