//! numpy in and out: one state of shape `(n,)` or a batch of shape `(N, n)`.

use crate::errors::to_py_err;
use adjconf::Error;
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{AllowTypeChange, IntoPyArray, PyArrayDyn, PyArrayLikeDyn};
use pyo3::prelude::*;

/// States read from Python: `count` rows of `n` numbers, contiguous.
pub struct States {
    /// Row-major values.
    pub values: Vec<f64>,
    /// Number of states.
    pub count: usize,
    /// `true` when the input was a batch `(N, n)`, `false` for one state `(n,)`.
    pub batched: bool,
}

impl States {
    /// State `k`.
    pub fn row(&self, k: usize, n: usize) -> &[f64] {
        &self.values[k * n..(k + 1) * n]
    }
}

/// An array-like argument of numbers (lists, tuples, any numeric numpy array).
pub type ArrayArg<'py> = PyArrayLikeDyn<'py, f64, AllowTypeChange>;

/// Converts a Python object (list, tuple, numpy array of numbers) into an
/// array, raising `TypeError` that names `what` when it is not numeric.
pub fn as_array<'py>(what: &str, obj: &Bound<'py, PyAny>) -> PyResult<ArrayArg<'py>> {
    obj.extract::<ArrayArg<'py>>().map_err(|e| {
        pyo3::exceptions::PyTypeError::new_err(format!("{what}: must be an array of numbers ({e})"))
    })
}

/// Reads `arg` as one state `(n,)` or a batch `(N, n)`, naming `what` in errors.
pub fn read_states(what: &str, arg: &ArrayArg<'_>, n: usize) -> PyResult<States> {
    let view = arg.as_array();
    let shape = view.shape().to_vec();
    let (count, batched) = match shape.as_slice() {
        [len] if *len == n => (1, false),
        [count, len] if *len == n => (*count, true),
        _ => {
            return Err(to_py_err(Error::invalid(
                what,
                format!("must have shape ({n},) or (N, {n}), got {shape:?}"),
            )))
        }
    };
    let values: Vec<f64> = view.iter().copied().collect();
    if let Some(i) = values.iter().position(|v| !v.is_finite()) {
        let at = if batched {
            format!("{what}[{}, {}]", i / n, i % n)
        } else {
            format!("{what}[{i}]")
        };
        return Err(to_py_err(Error::NonFinite {
            what: at,
            value: values[i],
        }));
    }
    Ok(States {
        values,
        count,
        batched,
    })
}

/// Reads a vector of exactly `n` finite numbers.
pub fn read_vector(what: &str, arg: &ArrayArg<'_>, n: usize) -> PyResult<Vec<f64>> {
    let s = read_states(what, arg, n)?;
    if s.batched {
        return Err(to_py_err(Error::invalid(
            what,
            format!("must have shape ({n},)"),
        )));
    }
    Ok(s.values)
}

/// Checks that two inputs are both single states or batches of one size.
pub fn check_same_batch(a: &States, b: &States, what: &str) -> PyResult<()> {
    if a.batched != b.batched || a.count != b.count {
        return Err(to_py_err(Error::invalid(
            what,
            format!(
                "must match q's shape (q has {} state(s){})",
                a.count,
                if a.batched { ", batched" } else { "" }
            ),
        )));
    }
    Ok(())
}

/// Builds the output array: shape `item` for one state, `(N, *item)` for a batch.
pub fn output<'py>(
    py: Python<'py>,
    states: &States,
    item: &[usize],
    values: Vec<f64>,
) -> Bound<'py, PyArrayDyn<f64>> {
    let mut shape = Vec::with_capacity(item.len() + 1);
    if states.batched {
        shape.push(states.count);
    }
    shape.extend_from_slice(item);
    // The length is computed from the same shape, so this cannot fail.
    ArrayD::from_shape_vec(IxDyn(&shape), values)
        .expect("output length matches its shape")
        .into_pyarray(py)
}
