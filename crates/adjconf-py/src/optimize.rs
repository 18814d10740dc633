//! `adjconf._core._minimize`: the SQP solver behind
//! `adjconf.optimize.minimize`.
//!
//! The Python side (`python/adjconf/optimize.py`) turns scipy's conventions
//! (constraint dicts, `(lo, hi)` bound pairs with `None`) into the plain
//! arguments taken here: one callable per role returning float64 arrays of
//! the announced shapes. This layer only translates: it wraps the callables
//! as an [`adjconf::optim::Problem`], runs [`Sqp`], and returns a dict.
//!
//! The GIL stays held during the solve because every evaluation calls back
//! into Python. An exception raised by a callback is stored, the solve is
//! stopped through an [`adjconf::Error`], and the original exception is
//! re-raised to the caller unchanged.

use std::cell::RefCell;

use adjconf::optim::{ConstraintRef, HessianCorrection, Problem, Sqp, SqpSettings, SqpStatus};
use adjconf::Error;
use nalgebra::DMatrix;
use numpy::{PyArray1, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::errors::to_py_err;

/// The callables of one `minimize` call as a [`Problem`].
struct PyProblem<'py> {
    py: Python<'py>,
    n: usize,
    m_eq: usize,
    m_ineq: usize,
    lo: Vec<f64>,
    hi: Vec<f64>,
    fun: Bound<'py, PyAny>,
    jac: Bound<'py, PyAny>,
    eq_fun: Option<Bound<'py, PyAny>>,
    eq_jac: Option<Bound<'py, PyAny>>,
    ineq_fun: Option<Bound<'py, PyAny>>,
    ineq_jac: Option<Bound<'py, PyAny>>,
    hess: Option<Bound<'py, PyAny>>,
    hess_lagrangian: bool,
    /// Called as `callback(iteration, x, f)` after every iteration.
    callback: Option<Bound<'py, PyAny>>,
    /// The first exception raised by a callback.
    raised: RefCell<Option<PyErr>>,
}

impl<'py> PyProblem<'py> {
    /// Stores a Python exception and turns it into an error that stops the solve.
    fn fail(&self, what: &str, err: PyErr) -> Error {
        self.raised.borrow_mut().get_or_insert(err);
        Error::Solver {
            reason: format!("{what} raised a Python exception"),
        }
    }

    fn shape_error(&self, what: &str, expected: &str, got: &[usize]) -> Error {
        let err = to_py_err(Error::invalid(
            what,
            format!("expected an array of shape {expected}, got shape {got:?}"),
        ));
        self.fail(what, err)
    }

    fn call(
        &self,
        what: &str,
        f: &Bound<'py, PyAny>,
        x: &[f64],
    ) -> adjconf::Result<Bound<'py, PyAny>> {
        f.call1((PyArray1::from_slice(self.py, x),))
            .map_err(|e| self.fail(what, e))
    }

    fn vector(
        &self,
        what: &str,
        f: &Bound<'py, PyAny>,
        x: &[f64],
        out: &mut [f64],
    ) -> adjconf::Result<()> {
        let v = self.call(what, f, x)?;
        let arr: PyReadonlyArray1<f64> = v.extract().map_err(|e| self.fail(what, e))?;
        let arr = arr.as_array();
        if arr.len() != out.len() {
            return Err(self.shape_error(what, &format!("({},)", out.len()), arr.shape()));
        }
        for (o, a) in out.iter_mut().zip(arr.iter()) {
            *o = *a;
        }
        Ok(())
    }

    fn matrix(
        &self,
        what: &str,
        value: Bound<'py, PyAny>,
        out: &mut DMatrix<f64>,
    ) -> adjconf::Result<()> {
        let arr: PyReadonlyArray2<f64> = value.extract().map_err(|e| self.fail(what, e))?;
        let arr = arr.as_array();
        if arr.shape() != [out.nrows(), out.ncols()] {
            return Err(self.shape_error(
                what,
                &format!("({}, {})", out.nrows(), out.ncols()),
                arr.shape(),
            ));
        }
        for ((i, j), v) in arr.indexed_iter() {
            out[(i, j)] = *v;
        }
        Ok(())
    }
}

impl Problem for PyProblem<'_> {
    fn num_variables(&self) -> usize {
        self.n
    }
    fn num_equalities(&self) -> usize {
        self.m_eq
    }
    fn num_inequalities(&self) -> usize {
        self.m_ineq
    }
    fn bounds(&self, lo: &mut [f64], hi: &mut [f64]) {
        lo.copy_from_slice(&self.lo);
        hi.copy_from_slice(&self.hi);
    }
    fn objective(&self, x: &[f64]) -> adjconf::Result<f64> {
        let v = self.call("fun", &self.fun, x)?;
        v.extract::<f64>().map_err(|e| self.fail("fun", e))
    }
    fn gradient(&self, x: &[f64], g: &mut [f64]) -> adjconf::Result<()> {
        self.vector("jac", &self.jac, x, g)
    }
    fn equalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        match &self.eq_fun {
            Some(f) => self.vector("constraints (eq) fun", f, x, c),
            None => Ok(()),
        }
    }
    fn equality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> adjconf::Result<()> {
        match &self.eq_jac {
            Some(f) => self.matrix(
                "constraints (eq) jac",
                self.call("constraints (eq) jac", f, x)?,
                jac,
            ),
            None => Ok(()),
        }
    }
    fn inequalities(&self, x: &[f64], c: &mut [f64]) -> adjconf::Result<()> {
        match &self.ineq_fun {
            Some(f) => self.vector("constraints (ineq) fun", f, x, c),
            None => Ok(()),
        }
    }
    fn inequality_jacobian(&self, x: &[f64], jac: &mut DMatrix<f64>) -> adjconf::Result<()> {
        match &self.ineq_jac {
            Some(f) => self.matrix(
                "constraints (ineq) jac",
                self.call("constraints (ineq) jac", f, x)?,
                jac,
            ),
            None => Ok(()),
        }
    }
    fn lagrangian_hessian(
        &self,
        x: &[f64],
        le: &[f64],
        li: &[f64],
        h: &mut DMatrix<f64>,
    ) -> Option<adjconf::Result<()>> {
        let hess = self.hess.as_ref()?;
        let xa = PyArray1::from_slice(self.py, x);
        let value = if self.hess_lagrangian {
            hess.call1((
                xa,
                PyArray1::from_slice(self.py, le),
                PyArray1::from_slice(self.py, li),
            ))
        } else {
            hess.call1((xa,))
        };
        Some(match value {
            Ok(v) => self.matrix("hess", v, h),
            Err(e) => Err(self.fail("hess", e)),
        })
    }
    fn iteration_done(&self, iteration: usize, x: &[f64], objective: f64) -> adjconf::Result<()> {
        match &self.callback {
            Some(cb) => cb
                .call1((iteration, PyArray1::from_slice(self.py, x), objective))
                .map(|_| ())
                .map_err(|e| self.fail("callback", e)),
            None => Ok(()),
        }
    }
}

/// Status code, name and message of a solve. The codes are SLSQP's exit
/// modes where one means the same (0 success, 4 incompatible constraints,
/// 6 failed QP subproblem, 8 line search, 9 iteration limit); 10 (time limit)
/// has no SLSQP counterpart.
fn status_fields(status: &SqpStatus) -> (i32, &'static str, String) {
    match status {
        SqpStatus::Converged => (
            0,
            "converged",
            "Optimization terminated successfully".into(),
        ),
        SqpStatus::IterationLimit => (9, "iteration_limit", "Iteration limit reached".into()),
        SqpStatus::LocallyInfeasible { worst } => (
            4,
            "locally_infeasible",
            format!(
                "Inequality constraints incompatible: the problem appears locally infeasible, {} constraint(s) violated",
                worst.len()
            ),
        ),
        SqpStatus::StalledInfeasibility { worst } => (
            4,
            "stalled_infeasibility",
            format!(
                "Inequality constraints incompatible: the constraint violation stalled, {} constraint(s) violated",
                worst.len()
            ),
        ),
        SqpStatus::TimeLimit => (10, "time_limit", "Time limit reached".into()),
        SqpStatus::QpFailure { status } => (
            6,
            "qp_failure",
            format!("QP subproblem failed: Clarabel status {status}"),
        ),
        SqpStatus::LineSearchFailure => (
            8,
            "line_search_failure",
            "Positive directional derivative for linesearch: the merit function could not be decreased".into(),
        ),
    }
}

fn constraint_name(c: &ConstraintRef) -> (&'static str, usize) {
    match *c {
        ConstraintRef::Equality(i) => ("eq", i),
        ConstraintRef::Inequality(i) => ("ineq", i),
        ConstraintRef::LowerBound(i) => ("lower_bound", i),
        ConstraintRef::UpperBound(i) => ("upper_bound", i),
    }
}

/// Runs the SQP solver on Python callables; see `adjconf.optimize.minimize`.
#[pyfunction]
#[pyo3(signature = (fun, jac, x0, lo, hi, m_eq, eq_fun, eq_jac, m_ineq, ineq_fun, ineq_jac, hess, hess_lagrangian, max_iterations, tol, feasibility_tol, time_limit, record_history, callback=None, min_iterations=0, relative_termination=false, inertia_correcting=false, escape_saddles=false))]
fn _minimize<'py>(
    py: Python<'py>,
    fun: Bound<'py, PyAny>,
    jac: Bound<'py, PyAny>,
    x0: PyReadonlyArray1<'py, f64>,
    lo: Vec<f64>,
    hi: Vec<f64>,
    m_eq: usize,
    eq_fun: Option<Bound<'py, PyAny>>,
    eq_jac: Option<Bound<'py, PyAny>>,
    m_ineq: usize,
    ineq_fun: Option<Bound<'py, PyAny>>,
    ineq_jac: Option<Bound<'py, PyAny>>,
    hess: Option<Bound<'py, PyAny>>,
    hess_lagrangian: bool,
    max_iterations: usize,
    tol: f64,
    feasibility_tol: f64,
    time_limit: f64,
    record_history: bool,
    callback: Option<Bound<'py, PyAny>>,
    min_iterations: usize,
    relative_termination: bool,
    inertia_correcting: bool,
    escape_saddles: bool,
) -> PyResult<Bound<'py, PyDict>> {
    for (name, f) in [
        ("fun", Some(&fun)),
        ("jac", Some(&jac)),
        ("hess", hess.as_ref()),
        ("callback", callback.as_ref()),
    ] {
        if let Some(f) = f {
            if !f.is_callable() {
                return Err(PyTypeError::new_err(format!("{name}: must be callable")));
            }
        }
    }
    let x0 = x0
        .as_slice()
        .map_err(|_| to_py_err(Error::invalid("x0", "must be a contiguous array")))?
        .to_vec();
    let n = x0.len();
    adjconf::error::check_len("bounds", n, lo.len()).map_err(to_py_err)?;
    adjconf::error::check_len("bounds", n, hi.len()).map_err(to_py_err)?;
    let settings = SqpSettings {
        max_iterations,
        tol_stationarity: tol,
        tol_complementarity: tol,
        tol_feasibility: feasibility_tol,
        time_limit,
        record_history,
        min_iterations,
        relative_termination,
        hessian_correction: if inertia_correcting {
            HessianCorrection::InertiaCorrecting
        } else {
            HessianCorrection::UniformShift
        },
        escape_saddles,
        ..SqpSettings::default()
    };
    let sqp = Sqp::new(settings).map_err(to_py_err)?;
    let problem = PyProblem {
        py,
        n,
        m_eq,
        m_ineq,
        lo,
        hi,
        fun,
        jac,
        eq_fun,
        eq_jac,
        ineq_fun,
        ineq_jac,
        hess,
        hess_lagrangian,
        callback,
        raised: RefCell::new(None),
    };
    let outcome = sqp.solve(&problem, &x0);
    if let Some(err) = problem.raised.borrow_mut().take() {
        return Err(err);
    }
    let r = outcome.map_err(to_py_err)?;

    let out = PyDict::new(py);
    let (code, name, message) = status_fields(&r.status);
    out.set_item("x", PyArray1::from_slice(py, &r.x))?;
    out.set_item("fun", r.objective)?;
    out.set_item("status", code)?;
    out.set_item("status_name", name)?;
    out.set_item("success", r.status.is_converged())?;
    out.set_item("message", message)?;
    out.set_item("nit", r.iterations)?;
    out.set_item("nfev", r.evaluations.objective)?;
    out.set_item("njev", r.evaluations.gradient)?;
    out.set_item("nqp", r.evaluations.qp_solves)?;
    out.set_item("maxcv", r.max_violation)?;
    out.set_item("solve_time", r.solve_time.as_secs_f64())?;
    let multipliers = PyDict::new(py);
    multipliers.set_item("eq", PyArray1::from_slice(py, &r.multipliers.equalities))?;
    multipliers.set_item(
        "ineq",
        PyArray1::from_slice(py, &r.multipliers.inequalities),
    )?;
    multipliers.set_item("bounds", PyArray1::from_slice(py, &r.multipliers.bounds))?;
    out.set_item("multipliers", multipliers)?;
    let violated = PyList::empty(py);
    if let SqpStatus::LocallyInfeasible { worst } = &r.status {
        for (c, v) in worst {
            let (kind, index) = constraint_name(c);
            violated.append((kind, index, *v))?;
        }
    }
    out.set_item("violated", violated)?;
    let history = PyList::empty(py);
    for h in &r.history {
        let row = PyDict::new(py);
        row.set_item("iteration", h.iteration)?;
        row.set_item("fun", h.objective)?;
        row.set_item("infeasibility", h.infeasibility)?;
        row.set_item("stationarity", h.stationarity)?;
        row.set_item("alpha", h.alpha)?;
        row.set_item("rho", h.rho)?;
        history.append(row)?;
    }
    out.set_item("history", history)?;
    Ok(out)
}

/// Adds the optimisation functions to the `_core` module.
pub fn register(m: &Bound<PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(_minimize, m)?)
}
