//! numpy in and out: one state of shape `(n,)` or a batch of shape `(N, n)`.

use crate::errors::to_py_err;
use adjconf::Error;
use numpy::ndarray::{ArrayD, IxDyn};
use numpy::{
    AllowTypeChange, IntoPyArray, PyArrayDescrMethods, PyArrayDyn, PyArrayLikeDyn, PyUntypedArray,
    PyUntypedArrayMethods,
};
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
/// array, raising `TypeError` that names `what` when it is not an array of
/// real numbers: numpy would cast complex numbers (dropping the imaginary
/// part), numeric strings and booleans without a word.
pub fn as_array<'py>(what: &str, obj: &Bound<'py, PyAny>) -> PyResult<ArrayArg<'py>> {
    let type_error = |detail: String| {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}: must be an array of real numbers ({detail})"
        ))
    };
    let array = match obj.downcast::<PyUntypedArray>() {
        Ok(a) => a.clone(),
        Err(_) => {
            let converted = obj
                .py()
                .import("numpy")?
                .call_method1("asarray", (obj,))
                .map_err(|e| type_error(e.to_string()))?;
            converted
                .downcast_into::<PyUntypedArray>()
                .map_err(|e| type_error(e.to_string()))?
        }
    };
    let dtype = array.dtype();
    if !matches!(dtype.kind(), b'i' | b'u' | b'f') {
        return Err(type_error(format!("got dtype {dtype}")));
    }
    array
        .as_any()
        .extract::<ArrayArg<'py>>()
        .map_err(|e| type_error(e.to_string()))
}

/// Most numbers one call returns (8e8 bytes): a larger batch would need
/// gigabytes at once; split it.
pub const MAX_OUTPUT_VALUES: usize = 100_000_000;

/// Checks that `count` results of `item` numbers each stay within
/// [`MAX_OUTPUT_VALUES`], naming the input `what`, before allocating them.
pub fn check_output_size(what: &str, count: usize, item: usize) -> PyResult<()> {
    match count.checked_mul(item) {
        Some(total) if total <= MAX_OUTPUT_VALUES => Ok(()),
        _ => Err(to_py_err(Error::invalid(
            what,
            format!(
                "{count} states of {item} result values each exceed the {MAX_OUTPUT_VALUES} values one call returns (memory): split the batch"
            ),
        ))),
    }
}

/// Reads `arg` as one state `(n,)` or a batch `(N, n)`, naming `what` in errors.
pub fn read_states(what: &str, arg: &ArrayArg<'_>, n: usize) -> PyResult<States> {
    let view = arg.as_array();
    let shape = view.shape().to_vec();
    let (count, batched) = match shape.as_slice() {
        [len] if *len == n => (1, false),
        [count, len] if *len == n => (*count, true),
        [len] => {
            return Err(to_py_err(Error::SizeMismatch {
                what: what.into(),
                expected: n,
                got: *len,
            }))
        }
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

/// Reads a size argument (a Python or numpy integer) as a `usize`: a
/// negative value or one beyond `usize` is an `InvalidInputError` naming
/// `what` (pyo3 alone raises a bare `OverflowError`); a float, string or
/// bool is a `TypeError`.
pub fn read_count(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<usize> {
    let not_integer = || {
        pyo3::exceptions::PyTypeError::new_err(format!(
            "{what}: must be an integer, got {}",
            obj.get_type()
                .name()
                .map(|n| n.to_string())
                .unwrap_or_default()
        ))
    };
    if obj.is_instance_of::<pyo3::types::PyBool>() {
        return Err(not_integer());
    }
    // `__index__` is what makes an object an integer (int, numpy integers).
    let index = obj.call_method0("__index__").map_err(|_| not_integer())?;
    match index.extract::<i64>() {
        Ok(v) => usize::try_from(v)
            .map_err(|_| to_py_err(Error::invalid(what, format!("must be >= 0, got {v}")))),
        Err(_) => Err(to_py_err(Error::invalid(
            what,
            format!("{index} is out of range"),
        ))),
    }
}
