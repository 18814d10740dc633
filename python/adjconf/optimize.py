"""Nonlinear optimisation with adjconf's SQP solver, as a drop-in for scipy.

``minimize`` has the signature of ``scipy.optimize.minimize`` and accepts its
argument forms for the constrained methods; scipy users switch by changing
one import::

    from adjconf.optimize import minimize      # was: from scipy.optimize import minimize

    res = minimize(fun, x0, args, method="SLSQP", jac=grad, bounds=[(0, None), (None, 2)],
                   constraints=[{"type": "ineq", "fun": c, "jac": dc}])
    res.x, res.fun, res.success, res.jac, res.multipliers["ineq"]

What is accepted (scipy's conventions throughout):

* ``method``: ``None``, ``"SLSQP"`` or ``"trust-constr"`` (any case) — they
  all run the same SQP solver; any other name is an error.
* ``args``: extra positional arguments of ``fun``, ``jac``, ``hess`` and
  ``hessp`` (the third positional argument, as in scipy).
* ``jac``: a callable, ``True`` (``fun`` returns ``(f, g)``), or ``None`` /
  ``False`` / ``"2-point"`` / ``"3-point"`` / ``"cs"`` for finite
  differences. Steps are ``options["eps"] · max(1, |x|)`` (scipy's SLSQP
  steps by ``eps`` absolutely: the same for ``|x| <= 1``; default ``√ε``,
  ``ε^(1/3)`` for ``"3-point"``), or ``finite_diff_rel_step · max(1, |x|)``, and
  go backwards where a forward step would leave the bounds (so ``fun`` is
  never evaluated outside them).
* ``constraints``: ``None``, a dict or a sequence of dicts
  ``{"type": "eq" | "ineq", "fun", "jac" (optional), "args"}`` (type in any
  case), ``NonlinearConstraint`` and ``LinearConstraint`` objects. ``eq``
  means ``fun(x) == 0``, ``ineq`` means ``fun(x) >= 0``. A missing ``jac``
  is approximated by finite differences. Jacobians may be dense, sparse
  (anything with ``toarray()``) or ``(n,)`` for a scalar constraint.
* ``bounds``: a sequence of ``(lo, hi)`` pairs (``None`` for unbounded,
  1-element arrays allowed) or a ``Bounds`` object. ``x0`` is projected
  onto the bounds.
* ``hess``: the objective's Hessian (as in scipy): a callable returning an
  ``(n, n)`` array (a scalar for ``n = 1``, sparse allowed), or
  ``"2-point"`` / ``"3-point"`` (finite differences of the gradient). The
  solver needs the Hessian of the Lagrangian: the constraints' part is
  ``NonlinearConstraint.hess(x, v)`` where given, zero for linear
  constraints, and otherwise a finite difference of ``J(x)ᵀλ``. An indefinite
  result is corrected on the constraints' null space, and a point that
  passes the first-order test is checked for negative curvature there
  before it is returned: a saddle is left along that direction (HS033's
  start reaches one; docs/optim.md, ``escape_saddles``). A
  ``HessianUpdateStrategy`` (``BFGS()``, ``SR1()``) or ``None`` selects the
  solver's own damped BFGS of the Lagrangian.
* ``hessp``: Hessian-vector products, used to build the Hessian (``n``
  products per iteration).
* ``tol``: sets ``ftol``. ``callback``: called after every iteration with a
  copy of ``x``, or with ``intermediate_result=OptimizeResult(x, fun)`` when
  that is its only parameter; raising ``StopIteration`` ends the solve
  (``status`` 99, ``success`` False).
* ``options``: scipy's ``maxiter`` (default 100, as scipy), ``ftol``
  (1e-6), ``eps``, ``finite_diff_rel_step``, ``disp``, ``iprint``,
  ``workers`` (``None`` or 1 only), ``gtol``
  (a synonym of ``ftol``), and adjconf's ``feasibility_tol`` (1e-8,
  absolute), ``time_limit`` (seconds), ``history``, ``scale_variables``
  (True: the solver works on ``x / max(1, |x0|)``, so that variables of
  very different magnitudes get comparable curvatures) and ``hess_lagrangian``
  (then ``hess(x, lambda_eq, lambda_ineq)`` must return the Lagrangian's
  Hessian ``∇²f − Σ λ_eq,i ∇²c_eq,i − Σ λ_ineq,j ∇²c_ineq,j``). An unknown
  option is an error, never ignored.

Where it differs from scipy's SLSQP (by design):

* ``ftol`` is not SLSQP's "change of f" test: the solve ends when the KKT
  conditions hold — the relative gradient of the Lagrangian
  ``max_j |∇L_j|·max(1, |x_j|) / max(1, |f|) ≤ ftol`` (scaled by the mean
  multiplier size), complementarity ``≤ ftol``, the largest violation
  ``≤ feasibility_tol`` — and the next QP step is shorter than
  ``√ftol · max(1, |x_j|)``.
* ``status``: SLSQP's exit modes where one means the same — 0 success,
  4 constraints incompatible (locally infeasible), 6 QP subproblem failed,
  8 line search failed, 9 iteration limit; plus 10 time limit, 11 a
  non-finite gradient or Jacobian at an accepted point, 99 stopped by the
  callback. ``status_name`` names it.
* ``multipliers`` is a dict ``{"eq", "ineq", "bounds"}`` (scipy: one array);
  ``ineq >= 0``; bound multipliers ``>= 0`` at a lower, ``<= 0`` at an upper
  bound. The rows follow the order of the constraints after each
  ``NonlinearConstraint``/``LinearConstraint`` row is split into its
  equality or one-sided inequality parts.
* ``nit`` counts SQP iterations; at least one is taken, as in scipy, so an
  optimal ``x0`` gives ``nit = 1``.
* Bad arguments raise the classes of :mod:`adjconf.errors` (``TypeError``
  for wrong types); a NaN objective or constraint value at ``x0`` raises
  ``NonFiniteError``. Extra result keys: ``nqp``, ``maxcv``, ``solve_time``,
  ``violated``, ``history``, ``ignored``.
* Constraint-object options it cannot honour (``keep_feasible``,
  ``finite_diff_jac_sparsity``, ``finite_diff_rel_step`` of a constraint)
  raise an ``OptimizeWarning`` (scipy's class when scipy is loaded) and are
  listed in ``res.ignored``, as scipy's SLSQP warns about them.
"""

from __future__ import annotations

import inspect
import math
import sys
import warnings
from typing import Any, Callable, Sequence

import numpy as np

from adjconf import _core
from adjconf.errors import InvalidInputError, NonFiniteError, SizeMismatchError

__all__ = ["minimize", "OptimizeResult", "OptimizeWarning"]

_EPS = math.sqrt(np.finfo(float).eps)

_OPTIONS = {
    "maxiter": 100,
    "ftol": 1e-6,
    "eps": _EPS,
    "finite_diff_rel_step": None,
    "disp": False,
    "iprint": 1,
    "feasibility_tol": 1e-8,
    "time_limit": math.inf,
    "history": False,
    "hess_lagrangian": False,
    "scale_variables": True,
    "workers": None,
}
# accepted spellings of other constrained methods' options
_SYNONYMS = {"gtol": "ftol", "tol": "ftol"}
_METHODS = ("slsqp", "trust-constr")
_FD_METHODS = ("2-point", "3-point", "cs")

_STOPPED = 99
_NON_FINITE = 11


class OptimizeResult(dict):
    """The result of :func:`minimize`: a dict with attribute access, like scipy's.

    Keys: ``x``, ``fun``, ``jac`` (gradient of ``fun`` at ``x``), ``status``
    (see the module docs), ``status_name``, ``success``, ``message``,
    ``nit``, ``nfev``, ``njev`` (calls of the user's ``fun`` and ``jac``;
    finite differences count in ``nfev``), ``nqp``, ``maxcv`` (largest
    violation), ``solve_time`` (s), ``multipliers``
    (``{"eq", "ineq", "bounds"}``), ``violated`` (``(kind, index,
    violation)`` when locally infeasible) and ``history``.
    """

    def __getattr__(self, name: str) -> Any:
        try:
            return self[name]
        except KeyError as exc:
            raise AttributeError(name) from exc

    def __setattr__(self, name: str, value: Any) -> None:
        self[name] = value

    def __repr__(self) -> str:
        keys = ("message", "success", "status", "fun", "x", "nit", "jac")
        return "\n".join(f"{k:>8}: {self[k]!r}" for k in keys if k in self)


class OptimizeWarning(UserWarning):
    """A setting of the call that the solver cannot honour (see ``res.ignored``)."""


def _warn(message: str, ignored: list[str]) -> None:
    """Warn with scipy's OptimizeWarning when scipy is loaded (what its users catch)."""
    ignored.append(message)
    sp = sys.modules.get("scipy.optimize")
    category = getattr(sp, "OptimizeWarning", OptimizeWarning) if sp is not None else OptimizeWarning
    warnings.warn(message, category, stacklevel=3)


class _Stop(Exception):
    """Raised inside a callback wrapper to end the solve with a result."""

    def __init__(self, status: int, message: str, x: np.ndarray, iteration: int | None):
        super().__init__(message)
        self.status = status
        self.message = message
        self.x = x
        self.iteration = iteration


# ── argument conversion ─────────────────────────────────────────────────────


def _as_float(what: str, v: Any) -> float:
    """A number, a 0-d or 1-element array, or None (→ NaN, handled by the caller)."""
    arr = np.asarray(v)
    if arr.size != 1:
        raise SizeMismatchError(f"{what}: expected one number, got shape {arr.shape}")
    if np.iscomplexobj(arr) or arr.dtype.kind not in "biuf":
        raise TypeError(f"{what}: must be a real number, got {v!r}")
    return float(arr.reshape(()))


def _dense(what: str, value: Any, shape: tuple[int, ...]) -> np.ndarray:
    """An array of `shape` from a numpy array, a sparse matrix or a LinearOperator."""
    if hasattr(value, "toarray"):
        value = value.toarray()
    elif hasattr(value, "matvec") and hasattr(value, "shape") and len(shape) == 2:
        value = np.column_stack([value.matvec(e) for e in np.eye(shape[1])])
    arr = np.asarray(value)
    if np.iscomplexobj(arr) or arr.dtype.kind not in "biuf":
        raise TypeError(f"{what}: must return real numbers, got dtype {arr.dtype}")
    arr = arr.astype(float, copy=False)
    if arr.size != math.prod(shape):
        raise SizeMismatchError(f"{what}: expected an array of shape {shape}, got shape {arr.shape}")
    return np.ascontiguousarray(arr.reshape(shape))


def _bounds(bounds: Any, n: int) -> tuple[np.ndarray, np.ndarray]:
    lo = np.full(n, -math.inf)
    hi = np.full(n, math.inf)
    if bounds is None:
        return lo, hi
    if hasattr(bounds, "lb") and hasattr(bounds, "ub"):
        try:
            lb = np.broadcast_to(np.asarray(bounds.lb, dtype=float), (n,))
            ub = np.broadcast_to(np.asarray(bounds.ub, dtype=float), (n,))
        except ValueError:
            raise SizeMismatchError(f"bounds: Bounds.lb and Bounds.ub must have {n} entries") from None
        lo, hi = lb.copy(), ub.copy()
    else:
        try:
            pairs = list(bounds)
        except TypeError:
            raise TypeError("bounds: must be a sequence of (lo, hi) pairs or a Bounds object") from None
        if not pairs:
            return lo, hi
        if len(pairs) != n:
            raise SizeMismatchError(f"bounds: expected {n} (lo, hi) pairs, got {len(pairs)}")
        for i, pair in enumerate(pairs):
            try:
                a, b = pair
            except (TypeError, ValueError):
                raise InvalidInputError(f"bounds[{i}]: expected a (lo, hi) pair, got {pair!r}") from None
            lo[i] = -math.inf if a is None else _as_float(f"bounds[{i}][0]", a)
            hi[i] = math.inf if b is None else _as_float(f"bounds[{i}][1]", b)
    for i in range(n):
        if math.isnan(lo[i]) or math.isnan(hi[i]):
            raise InvalidInputError(f"bounds[{i}]: bounds must not be NaN")
        if lo[i] > hi[i] or lo[i] == math.inf or hi[i] == -math.inf:
            raise InvalidInputError(f"bounds[{i}]: lower bound {lo[i]} exceeds upper bound {hi[i]}")
    return lo, hi


def _options(options: Any, tol: Any) -> dict:
    if options is None:
        options = {}
    if not isinstance(options, dict):
        raise TypeError(f"options: must be a dict, got {type(options).__name__}")
    opts = dict(_OPTIONS)
    for key, value in options.items():
        name = _SYNONYMS.get(key, key)
        if name not in _OPTIONS:
            known = ", ".join(sorted(set(_OPTIONS) | set(_SYNONYMS)))
            raise InvalidInputError(f"options: unknown option {key!r} (known: {known})")
        opts[name] = value
    if tol is not None:
        opts["ftol"] = tol

    def integer(key: str, low: int) -> int:
        v = opts[key]
        if isinstance(v, bool) or not isinstance(v, (int, np.integer, float, np.floating)):
            raise TypeError(f"options.{key}: must be an integer, got {v!r}")
        if not (math.isfinite(v) and v == int(v)) or int(v) < low:
            raise InvalidInputError(f"options.{key}: must be an integer >= {low}, got {v!r}")
        return int(v)

    def positive(key: str, allow_inf: bool = False) -> float:
        v = opts[key]
        if isinstance(v, bool) or not isinstance(v, (int, float, np.integer, np.floating)):
            raise TypeError(f"options.{key}: must be a number, got {v!r}")
        v = float(v)
        if not v > 0 or (math.isinf(v) and not allow_inf):
            raise InvalidInputError(f"options.{key}: must be a positive{'' if allow_inf else ' finite'} number, got {v}")
        return v

    if opts["workers"] not in (None, 1):
        raise InvalidInputError(
            f"options.workers: only None or 1 (evaluations run in the calling thread), got {opts['workers']!r}"
        )
    opts["maxiter"] = integer("maxiter", 1)
    opts["iprint"] = integer("iprint", -(10**9))
    opts["ftol"] = positive("ftol")
    opts["eps"] = positive("eps")
    opts["feasibility_tol"] = positive("feasibility_tol")
    opts["time_limit"] = positive("time_limit", allow_inf=True)
    if opts["finite_diff_rel_step"] is not None:
        step = np.asarray(opts["finite_diff_rel_step"], dtype=float)
        if not np.all(np.isfinite(step)) or np.any(step <= 0):
            raise InvalidInputError("options.finite_diff_rel_step: must be positive and finite")
        opts["finite_diff_rel_step"] = step
    for key in ("disp", "history", "hess_lagrangian", "scale_variables"):
        opts[key] = bool(opts[key])
    return opts


# ── finite differences (scipy's approx_derivative, the parts SLSQP uses) ───


class _Differences:
    """Forward, central or complex-step differences inside the bounds."""

    def __init__(self, scheme: str, eps: float, rel_step: np.ndarray | None, lo: np.ndarray, hi: np.ndarray):
        self.scheme = scheme
        self.eps = eps
        self.rel_step = rel_step
        self.lo = lo
        self.hi = hi

    def _steps(self, x: np.ndarray) -> np.ndarray:
        if self.rel_step is not None:
            sign = np.where(x >= 0, 1.0, -1.0)
            h = np.broadcast_to(self.rel_step, x.shape) * sign * np.maximum(1.0, np.abs(x))
        else:
            # scipy's SLSQP steps by eps absolutely; scaled by max(1, |x|)
            # here (the same for |x| <= 1), or a variable of size 1e8 would
            # get a relative step of 1e-16 (HS054). Central differences
            # take the optimal ε^(1/3) unless eps was set.
            base = self.eps
            if self.scheme == "3-point" and self.eps == _EPS:
                base = np.finfo(float).eps ** (1 / 3)
            h = base * np.maximum(1.0, np.abs(x))
        if self.scheme == "cs":
            return np.full(x.shape, 1e-20)
        return h

    def jacobian(self, f: Callable[[np.ndarray], np.ndarray], x: np.ndarray, f0: np.ndarray) -> np.ndarray:
        """(m, n) Jacobian of the vector function f at x (f0 = f(x))."""
        n = x.size
        h = self._steps(x)
        out = np.empty((f0.size, n))
        for j in range(n):
            hj = h[j]
            if self.scheme == "cs":
                xc = x.astype(complex)
                xc[j] += 1j * hj
                out[:, j] = np.imag(np.asarray(f(xc), dtype=complex).reshape(-1)) / hj
                continue
            up_ok = x[j] + abs(hj) <= self.hi[j]
            down_ok = x[j] - abs(hj) >= self.lo[j]
            hj = abs(hj)
            if self.scheme == "3-point" and up_ok and down_ok:
                xp = x.copy()
                xm = x.copy()
                xp[j] += hj
                xm[j] -= hj
                out[:, j] = (f(xp) - f(xm)) / (2 * hj)
                continue
            step = hj if (up_ok or not down_ok) else -hj
            if not up_ok and not down_ok:
                # the box is narrower than the step: go to the farther bound
                room_up, room_down = self.hi[j] - x[j], x[j] - self.lo[j]
                step = room_up if room_up >= room_down else -room_down
                if step == 0:
                    out[:, j] = 0.0
                    continue
            xs = x.copy()
            xs[j] += step
            out[:, j] = (f(xs) - f0) / step
        return out


# ── constraints ─────────────────────────────────────────────────────────────


class _Rows:
    """One user constraint as rows of the stacked eq or ineq function."""

    def __init__(self, label: str, fun, jac, hess, size: int, select: np.ndarray, offset: np.ndarray, sign: np.ndarray):
        self.label = label
        self.fun = fun  # x -> (size,) raw values
        self.jac = jac  # x -> (size, n) raw Jacobian, or None (finite differences)
        self.hess = hess  # (x, v) -> (n, n) Hessian of v·fun, or "zero", or None
        self.size = size
        self.select = select  # which raw rows
        self.offset = offset  # value = sign * (raw - offset)
        self.sign = sign


def _split_bounds(lb: np.ndarray, ub: np.ndarray):
    """Equality and one-sided inequality rows of lb <= g(x) <= ub."""
    eq = np.flatnonzero(lb == ub)
    low = np.flatnonzero((lb != ub) & np.isfinite(lb))
    up = np.flatnonzero((lb != ub) & np.isfinite(ub))
    return eq, low, up


def _unsupported_options(label: str, con: Any, ignored: list[str]) -> None:
    """Constraint-object options the SQP cannot honour: warned about and listed."""
    if np.any(np.asarray(getattr(con, "keep_feasible", False))):
        _warn(f"{label}.keep_feasible: not honoured (iterates stay inside the bounds only)", ignored)
    if getattr(con, "finite_diff_jac_sparsity", None) is not None:
        _warn(f"{label}.finite_diff_jac_sparsity: ignored (dense differences are used)", ignored)
    if getattr(con, "finite_diff_rel_step", None) is not None:
        _warn(f"{label}.finite_diff_rel_step: ignored (options['finite_diff_rel_step'] applies)", ignored)


def _constraints(constraints: Any, x0: np.ndarray, n: int, ignored: list[str]):
    """(eq rows, ineq rows) from dicts, NonlinearConstraint and LinearConstraint objects."""
    if constraints is None:
        constraints = []
    elif isinstance(constraints, dict) or hasattr(constraints, "fun") or hasattr(constraints, "A"):
        constraints = [constraints]
    try:
        constraints = list(constraints)
    except TypeError:
        raise TypeError("constraints: must be a dict, a constraint object or a sequence of them") from None
    eq: list[_Rows] = []
    ineq: list[_Rows] = []
    for k, con in enumerate(constraints):
        label = f"constraints[{k}]"
        if isinstance(con, dict):
            kind = con.get("type")
            if not isinstance(kind, str) or kind.lower() not in ("eq", "ineq"):
                raise InvalidInputError(f"{label}.type: must be 'eq' or 'ineq', got {kind!r}")
            fun = con.get("fun")
            if not callable(fun):
                raise TypeError(f"{label}.fun: must be callable")
            cargs = con.get("args", ())
            cargs = tuple(cargs) if isinstance(cargs, (tuple, list)) else (cargs,)
            cjac = con.get("jac")
            if cjac is not None and not callable(cjac):
                raise TypeError(f"{label}.jac: must be callable or absent (finite differences)")
            unknown = set(con) - {"type", "fun", "jac", "args"}
            if unknown:
                raise InvalidInputError(f"{label}: unknown key(s) {sorted(unknown)} (known: type, fun, jac, args)")
            f = (lambda fun, a: lambda x: np.asarray(fun(x, *a)).reshape(-1))(fun, cargs)
            j = None if cjac is None else (lambda jac, a: lambda x: jac(x, *a))(cjac, cargs)
            size = np.asarray(fun(x0.copy(), *cargs)).size
            rows = np.arange(size)
            target = eq if kind.lower() == "eq" else ineq
            target.append(_Rows(f"{label}.fun", f, j, None, size, rows, np.zeros(size), np.ones(size)))
        elif hasattr(con, "A") and hasattr(con, "lb"):  # LinearConstraint
            _unsupported_options(label, con, ignored)
            A = con.A.toarray() if hasattr(con.A, "toarray") else np.atleast_2d(np.asarray(con.A, dtype=float))
            if A.shape[1] != n:
                raise SizeMismatchError(f"{label}.A: expected {n} columns, got shape {A.shape}")
            m = A.shape[0]
            lb = np.broadcast_to(np.asarray(con.lb, dtype=float), (m,))
            ub = np.broadcast_to(np.asarray(con.ub, dtype=float), (m,))
            _add_two_sided(label, eq, ineq, lambda x, A=A: A @ x, lambda x, A=A: A, "zero", m, lb, ub)
        elif hasattr(con, "fun") and hasattr(con, "lb"):  # NonlinearConstraint
            _unsupported_options(label, con, ignored)
            if not callable(con.fun):
                raise TypeError(f"{label}.fun: must be callable")
            m = np.asarray(con.fun(x0.copy())).size
            lb = np.broadcast_to(np.asarray(con.lb, dtype=float), (m,))
            ub = np.broadcast_to(np.asarray(con.ub, dtype=float), (m,))
            cjac = con.jac if callable(getattr(con, "jac", None)) else None
            chess = con.hess if callable(getattr(con, "hess", None)) else None
            _add_two_sided(
                label, eq, ineq, lambda x, f=con.fun: np.asarray(f(x)).reshape(-1), cjac, chess, m, lb, ub
            )
        else:
            raise TypeError(
                f"{label}: must be a dict with 'type' and 'fun', a NonlinearConstraint or a LinearConstraint"
            )
    return eq, ineq


def _add_two_sided(label, eq, ineq, fun, jac, hess, m, lb, ub):
    lb = np.array(lb, dtype=float)
    ub = np.array(ub, dtype=float)
    if np.any(np.isnan(lb)) or np.any(np.isnan(ub)) or np.any(lb > ub):
        raise InvalidInputError(f"{label}: lb and ub must be numbers with lb <= ub")
    e, low, up = _split_bounds(lb, ub)
    if e.size:
        eq.append(_Rows(f"{label}.fun", fun, jac, hess, m, e, lb[e], np.ones(e.size)))
    sel = np.concatenate([low, up])
    if sel.size:
        off = np.concatenate([lb[low], ub[up]])
        sign = np.concatenate([np.ones(low.size), -np.ones(up.size)])
        ineq.append(_Rows(f"{label}.fun", fun, jac, hess, m, sel, off, sign))


# ── the solve ───────────────────────────────────────────────────────────────


def minimize(
    fun: Callable[..., Any],
    x0: Any,
    args: Sequence[Any] = (),
    method: str | None = None,
    jac: Any = None,
    hess: Any = None,
    hessp: Callable[..., Any] | None = None,
    bounds: Any = None,
    constraints: Any = (),
    tol: float | None = None,
    callback: Callable[..., Any] | None = None,
    options: dict | None = None,
) -> OptimizeResult:
    """Minimise ``fun`` subject to bounds and constraints by SQP (see the module docs)."""
    if not callable(fun):
        raise TypeError("fun: must be callable")
    if callable(args):
        raise TypeError(
            "args: must be a tuple of extra arguments (scipy's order is minimize(fun, x0, args, method, jac, ...)); "
            "pass the gradient as jac="
        )
    args = args if isinstance(args, tuple) else (tuple(args) if isinstance(args, list) else (args,))
    if method is not None:
        if not isinstance(method, str) or method.lower() not in _METHODS:
            raise InvalidInputError(
                f"method: {method!r} is not a constrained gradient method this solver replaces "
                f"(use None, 'SLSQP' or 'trust-constr')"
            )
    if callback is not None and not callable(callback):
        raise TypeError("callback: must be callable or None")
    if hessp is not None and not callable(hessp):
        raise TypeError("hessp: must be callable or None")
    try:
        x0 = np.asarray(x0)
    except (TypeError, ValueError):
        raise TypeError("x0: must be an array of numbers") from None
    if np.iscomplexobj(x0) or x0.dtype.kind not in "biuf":
        raise TypeError(f"x0: must be an array of real numbers, got dtype {x0.dtype}")
    x0 = np.array(x0, dtype=float).reshape(-1) if x0.ndim <= 1 else x0
    if x0.ndim != 1:
        raise SizeMismatchError(f"x0: must be one-dimensional, got shape {x0.shape}")
    if x0.size == 0:
        raise SizeMismatchError("x0: must not be empty")
    if not np.all(np.isfinite(x0)):
        raise NonFiniteError("x0: values must be finite")
    n = x0.size
    opts = _options(options, tol)
    lo, hi = _bounds(bounds, n)
    x0 = np.clip(x0, lo, hi)
    counts = {"nfev": 0, "njev": 0}

    # ── objective and gradient ──────────────────────────────────────────────
    if jac is True:
        last = {"x": None, "f": None, "g": None}

        def fun_and_grad(x):
            if last["x"] is None or not np.array_equal(last["x"], x):
                counts["nfev"] += 1
                out = fun(x, *args)
                try:
                    fv, gv = out
                except (TypeError, ValueError):
                    raise TypeError("fun: with jac=True must return (f, gradient)") from None
                last.update(x=x.copy(), f=fv, g=gv)
            return last["f"], last["g"]

        raw_f = lambda x: fun_and_grad(x)[0]  # noqa: E731
        user_grad = lambda x: fun_and_grad(x)[1]  # noqa: E731
    else:

        def raw_f(x):
            counts["nfev"] += 1
            return fun(x, *args)

        user_grad = None
        if callable(jac):

            def user_grad(x):
                counts["njev"] += 1
                return jac(x, *args)

        elif not (jac is None or jac is False or jac in _FD_METHODS):
            raise TypeError(f"jac: must be callable, True, False, None or one of {_FD_METHODS}, got {jac!r}")

    def f(x):
        v = np.asarray(raw_f(x))
        if v.size != 1 or v.dtype.kind not in "biufc":
            raise InvalidInputError(f"fun: must return a scalar, got shape {v.shape}")
        return float(np.real(v.reshape(())))

    scheme = jac if isinstance(jac, str) else "2-point"
    diff = _Differences(scheme, opts["eps"], opts["finite_diff_rel_step"], lo, hi)
    f_cache = {"x": None, "f": None}

    def f_cached(x):
        if f_cache["x"] is None or not np.array_equal(f_cache["x"], x):
            f_cache.update(x=x.copy(), f=f(x))
        return f_cache["f"]

    def objective(x):
        v = f(x)
        f_cache.update(x=x.copy(), f=v)
        return v

    # iterations completed; whether derivatives at x0 have been evaluated
    done = {"nit": 0, "started": False}

    def finite(what: str, x: np.ndarray, v: np.ndarray) -> np.ndarray:
        if not np.all(np.isfinite(v)):
            # derivatives are evaluated at x0 and then at each accepted point,
            # just before its iteration completes
            nit = done["nit"] + 1 if done["started"] else 0
            raise _Stop(_NON_FINITE, f"{what}: non-finite value at an accepted point", x.copy(), nit)
        return v

    if user_grad is not None:

        def grad(x):
            g = finite("jac", x, _dense("jac", user_grad(x), (n,)))
            done["started"] = True
            return g

    else:

        def grad(x):
            if scheme == "cs":
                g = diff.jacobian(lambda z: np.asarray(raw_f(z), dtype=complex).reshape(1), x, np.zeros(1))
            else:
                g = diff.jacobian(lambda z: np.array([f(z)]), x, np.array([f_cached(x)]))
            g = finite("jac (finite differences)", x, g.reshape(n))
            done["started"] = True
            return g

    # ── constraints ─────────────────────────────────────────────────────────
    ignored: list[str] = []
    eq_rows, ineq_rows = _constraints(constraints, x0, n, ignored)
    cdiff = _Differences("2-point" if scheme == "cs" else scheme, opts["eps"], opts["finite_diff_rel_step"], lo, hi)

    nested = _Differences("2-point", np.finfo(float).eps ** (1 / 3), None, lo, hi)

    def stack(rows: list[_Rows]):
        m = sum(r.select.size for r in rows)
        if m == 0:
            return 0, None, None, None

        def raw_values(r: _Rows, x):
            v = np.asarray(r.fun(x))
            if v.dtype.kind not in "biuf":
                raise TypeError(f"{r.label}: must return real numbers")
            v = v.astype(float).reshape(-1)
            if v.size != r.size:
                raise SizeMismatchError(f"{r.label}: returned {v.size} values, expected {r.size}")
            return v

        def values(x):
            out = np.empty(m)
            row = 0
            for r in rows:
                v = raw_values(r, x)
                k = r.select.size
                out[row : row + k] = r.sign * (v[r.select] - r.offset)
                row += k
            return out

        def raw_jacobian(r: _Rows, x, d: _Differences = cdiff):
            if r.jac is None:
                return d.jacobian(lambda z: raw_values(r, z), x, raw_values(r, x))
            return _dense(r.label.replace(".fun", ".jac"), r.jac(x), (r.size, n))

        def jacobian(x):
            out = np.empty((m, n))
            row = 0
            for r in rows:
                jr = raw_jacobian(r, x)
                k = r.select.size
                out[row : row + k] = r.sign[:, None] * jr[r.select]
                row += k
            return finite("constraints jac", x, out)

        def weighted_hessian(x, lam):
            """∇²(Σ λ_i c_i) at x: the user's hess, zero, or differences of J(x)ᵀλ."""
            out = np.zeros((n, n))
            row = 0
            for r in rows:
                k = r.select.size
                v = np.zeros(r.size)
                np.add.at(v, r.select, r.sign * lam[row : row + k])
                row += k
                if not np.any(v) or r.hess == "zero":
                    continue
                if callable(r.hess):
                    out += _dense(r.label.replace(".fun", ".hess"), r.hess(x, v), (n, n))
                    continue
                # Differences of differences need the larger step ε^(1/3)
                # at both levels, or round-off swamps them.
                d = cdiff if r.jac is not None else nested
                jtv = lambda z, r=r, v=v, d=d: raw_jacobian(r, z, d).T @ v  # noqa: E731
                out += d.jacobian(jtv, x, jtv(x))
            return 0.5 * (out + out.T)

        return m, values, jacobian, weighted_hessian

    m_eq, eq_fun, eq_jac, eq_hess = stack(eq_rows)
    m_ineq, ineq_fun, ineq_jac, ineq_hess = stack(ineq_rows)

    # ── Hessian ─────────────────────────────────────────────────────────────
    is_strategy = hess is not None and hasattr(hess, "update") and hasattr(hess, "initialize")
    objective_hessian = None
    if opts["hess_lagrangian"]:
        if not callable(hess):
            raise TypeError("hess: options['hess_lagrangian'] needs a callable hess(x, lambda_eq, lambda_ineq)")
    elif callable(hess):
        objective_hessian = lambda x: _dense("hess", hess(x, *args), (n, n))  # noqa: E731
    elif hess in ("2-point", "3-point", "cs"):
        hdiff = _Differences("2-point" if hess == "cs" else hess, _EPS, None, lo, hi)
        objective_hessian = lambda x: hdiff.jacobian(grad, x, grad(x))  # noqa: E731
    elif hessp is not None:
        objective_hessian = lambda x: np.column_stack(  # noqa: E731
            [_dense("hessp", hessp(x, e, *args), (n,)) for e in np.eye(n)]
        )
    elif hess is not None and not is_strategy:
        raise TypeError(f"hess: must be callable, '2-point', '3-point', a HessianUpdateStrategy or None, got {hess!r}")

    h = None
    if opts["hess_lagrangian"]:

        def h(x, le, li):
            return _dense("hess", hess(x, le, li), (n, n))

    elif objective_hessian is not None:

        def h(x, le, li):
            out = objective_hessian(x)
            out = 0.5 * (out + out.T)
            if eq_hess is not None:
                out = out - eq_hess(x, np.asarray(le))
            if ineq_hess is not None:
                out = out - ineq_hess(x, np.asarray(li))
            return np.ascontiguousarray(out)

    # ── callback ────────────────────────────────────────────────────────────
    user_cb = None
    if callback is not None:
        try:
            params = set(inspect.signature(callback).parameters)
        except (TypeError, ValueError):
            params = set()
        wants_result = params == {"intermediate_result"}

        def user_cb(iteration, x, fx):
            try:
                if wants_result:
                    sp = sys.modules.get("scipy.optimize")
                    cls = sp.OptimizeResult if sp is not None else OptimizeResult
                    callback(intermediate_result=cls(x=np.copy(x), fun=fx))
                else:
                    callback(np.copy(x))
            except StopIteration:
                raise _Stop(_STOPPED, "`callback` raised `StopIteration`.", np.copy(x), iteration) from None

    def cb(iteration, x, fx):
        done["nit"] = iteration
        if user_cb is not None:
            user_cb(iteration, x, fx)

    # ── solve ───────────────────────────────────────────────────────────────
    stopped: _Stop | None = None
    try:
        # The solver works on z = x / D, D = max(1, |x0|): variables of very
        # different magnitudes (HS054: 1e-3 … 1e8) then have comparable
        # curvatures, which BFGS's identity start and the QP's accuracy
        # need. The user's functions always see x.
        if opts["scale_variables"]:
            D = np.maximum(1.0, np.abs(x0))
        else:
            D = np.ones(n)
        Dr = D[None, :]
        zf = lambda z: objective(D * z)  # noqa: E731
        zg = lambda z: D * grad(D * z)  # noqa: E731
        z_eq = None if eq_fun is None else (lambda z: eq_fun(D * z))
        z_eq_jac = None if eq_jac is None else (lambda z: eq_jac(D * z) * Dr)
        z_ineq = None if ineq_fun is None else (lambda z: ineq_fun(D * z))
        z_ineq_jac = None if ineq_jac is None else (lambda z: ineq_jac(D * z) * Dr)
        z_h = None if h is None else (lambda z, le, li: np.ascontiguousarray(D[:, None] * h(D * z, le, li) * Dr))
        z_cb = lambda it, z, fx: cb(it, D * z, fx)  # noqa: E731
        raw = _core._minimize(
            zf,
            zg,
            np.ascontiguousarray(x0 / D),
            [float(v) for v in lo / D],
            [float(v) for v in hi / D],
            m_eq,
            z_eq,
            z_eq_jac,
            m_ineq,
            z_ineq,
            z_ineq_jac,
            z_h,
            z_h is not None,
            opts["maxiter"],
            opts["ftol"],
            opts["feasibility_tol"],
            opts["time_limit"],
            opts["history"],
            z_cb,
            1,
            True,
            True,
            True,
        )
        # back to x: the point and the bound multipliers (μ_x = μ_z / D)
        raw["x"] = np.clip(D * np.asarray(raw["x"]), lo, hi)
        raw["multipliers"]["bounds"] = np.asarray(raw["multipliers"]["bounds"]) / D
    except _Stop as stop:
        stopped = stop
    if stopped is not None:
        x = stopped.x
        cv = [np.zeros(0)]
        if eq_fun is not None:
            cv.append(np.abs(eq_fun(x)))
        if ineq_fun is not None:
            cv.append(np.maximum(0.0, -ineq_fun(x)))
        cv.append(np.maximum(0.0, np.maximum(lo - x, x - hi)))
        raw = {
            "x": x,
            "fun": f_cached(x),
            "status": stopped.status,
            "status_name": "stopped_by_callback" if stopped.status == _STOPPED else "non_finite_derivative",
            "success": False,
            "message": stopped.message,
            "nit": stopped.iteration,
            "nqp": None,
            "maxcv": float(np.max(np.concatenate(cv))),
            "solve_time": None,
            "multipliers": {"eq": np.full(m_eq, np.nan), "ineq": np.full(m_ineq, np.nan), "bounds": np.full(n, np.nan)},
            "violated": [],
            "history": [],
        }
    res = OptimizeResult(raw)
    res["ignored"] = ignored
    res["nfev"] = counts["nfev"]
    res["njev"] = counts["njev"]
    try:
        res["jac"] = grad(np.asarray(res["x"]))
    except _Stop:
        res["jac"] = np.full(n, np.nan)
    res["nfev"] = counts["nfev"]
    res["njev"] = counts["njev"]
    if opts["disp"] and opts["iprint"] >= 1:
        print(f"{res['message']}    (Exit mode {res['status']})")
        print("            Current function value:", res["fun"])
        print("            Iterations:", res["nit"])
        print("            Function evaluations:", res["nfev"])
        print("            Gradient evaluations:", res["njev"])
    return res
