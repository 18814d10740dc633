//! Python objects as scenario values (`adjconf::scenario::values::Value`),
//! so that DH rows and plan options are parsed by the scenario file's own
//! schema and checks: Python and TOML accept and reject the same inputs
//! with the same key names.

use crate::errors::to_py_err;
use adjconf::scenario::values::{Table, Value};
use adjconf::Error;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

/// Converts `obj` (numbers, strings, bools, lists, tuples, dicts with str
/// keys, numpy arrays and scalars) into a value; `what` names it in errors.
/// `None` is rejected as a TOML file has no null: leave the key out.
pub fn to_value(what: &str, obj: &Bound<'_, PyAny>) -> PyResult<Value> {
    let unsupported = |kind: &str| {
        to_py_err(Error::Parse {
            what: what.into(),
            reason: format!(
                "{kind} is not a value of the schema (give numbers, strings, bools, lists or dicts)"
            ),
        })
    };
    // bool before int: a Python bool is an int.
    if let Ok(b) = obj.downcast::<PyBool>() {
        return Ok(Value::Boolean(b.is_true()));
    }
    if obj.is_instance_of::<PyInt>() {
        return obj.extract::<i64>().map(Value::Integer).map_err(|_| {
            to_py_err(Error::Parse {
                what: what.into(),
                reason: format!("{obj} is out of the 64-bit integer range"),
            })
        });
    }
    if let Ok(f) = obj.downcast::<PyFloat>() {
        return Ok(Value::Float(f.value()));
    }
    if let Ok(s) = obj.downcast::<PyString>() {
        return Ok(Value::String(s.extract::<String>()?));
    }
    if let Ok(d) = obj.downcast::<PyDict>() {
        return table(what, d).map(Value::Table);
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        let mut items = Vec::new();
        for (i, item) in obj.try_iter()?.enumerate() {
            items.push(to_value(&format!("{what}[{i}]"), &item?)?);
        }
        return Ok(Value::Array(items));
    }
    if obj.is_none() {
        return Err(unsupported("None"));
    }
    // numpy arrays and scalars: their `tolist()` gives the Python values.
    let numpy = obj
        .get_type()
        .module()
        .is_ok_and(|m| m.extract::<String>().is_ok_and(|m| m == "numpy"));
    if numpy && obj.hasattr("tolist")? {
        let plain = obj.call_method0("tolist")?;
        return to_value(what, &plain);
    }
    let kind = obj
        .get_type()
        .name()
        .map(|n| format!("a {n}"))
        .unwrap_or_else(|_| "this object".into());
    Err(unsupported(&kind))
}

/// Converts a dict with str keys into a table; `what` names it in errors.
pub fn table(what: &str, d: &Bound<'_, PyDict>) -> PyResult<Table> {
    let mut out = Table::new();
    for (key, value) in d.iter() {
        let key: String = key.extract().map_err(|_| {
            to_py_err(Error::Parse {
                what: what.into(),
                reason: format!("key {key} is not a str"),
            })
        })?;
        let name = if what.is_empty() {
            key.clone()
        } else {
            format!("{what}.{key}")
        };
        out.insert(key, to_value(&name, &value)?);
    }
    Ok(out)
}
