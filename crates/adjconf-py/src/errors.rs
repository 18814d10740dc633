//! The one mapping from [`adjconf::Error`] to Python exceptions (the classes
//! of `adjconf.errors`).

use adjconf::Error;
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// The `adjconf.errors` class name for an error.
fn class_name(e: &Error) -> &'static str {
    match e {
        Error::SizeMismatch { .. } => "SizeMismatchError",
        Error::NonFinite { .. } => "NonFiniteError",
        Error::InvalidValue { .. } => "InvalidInputError",
        Error::UnknownName { .. } => "UnknownNameError",
        Error::Model { .. } => "ModelError",
        Error::Parse { .. } => "ParseError",
        Error::Infeasible { .. } => "InfeasibleError",
        Error::Solver { .. } => "SolverError",
        Error::Cancelled { .. } => "CancelledError",
        _ => "AdjconfError",
    }
}

/// Converts a core error into the matching `adjconf.errors` exception.
pub fn to_py_err(e: Error) -> PyErr {
    let message = e.to_string();
    Python::attach(|py| {
        let made = py
            .import("adjconf.errors")
            .and_then(|m| m.getattr(class_name(&e)))
            .and_then(|cls| cls.call1((message.clone(),)));
        match made {
            Ok(exc) => PyErr::from_value(exc),
            // The package is always importable next to its core; fall back anyway.
            Err(_) => PyValueError::new_err(message),
        }
    })
}

/// `Result<T, adjconf::Error>` → `PyResult<T>`.
pub trait IntoPyResult<T> {
    /// Maps the error with [`to_py_err`].
    fn py(self) -> PyResult<T>;
}

impl<T> IntoPyResult<T> for adjconf::Result<T> {
    fn py(self) -> PyResult<T> {
        self.map_err(to_py_err)
    }
}
