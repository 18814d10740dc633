//! Python bindings of adjconf: a thin translation layer (numpy in and out,
//! the GIL released for long calls, one error-to-exception mapping).

use pyo3::prelude::*;

mod arrays;
mod cancel;
mod cmspace;
mod errors;
mod optimize;
mod planning;
mod robot;
mod scenario;
mod values;

/// The compiled core of the `adjconf` Python package.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    robot::register(m)?;
    optimize::register(m)?;
    planning::register(m)?;
    scenario::register(m)?;
    cmspace::register(m)?;
    Ok(())
}
