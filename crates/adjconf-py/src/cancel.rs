//! Long calls from Python: Ctrl-C honoured while the work runs with the GIL
//! released, and a Rust panic turned into an `adjconf.errors.InternalError`
//! instead of reaching the user as `PanicException`.
//!
//! [`run_cancellable`] runs the work on a scoped worker thread while the
//! calling thread polls Python's signal handlers every [`POLL`]; on Ctrl-C
//! it sets the [`Cancel`] token that the core polls between units of work,
//! waits for the worker to stop (milliseconds) and raises the
//! `KeyboardInterrupt`. [`guarded`] is the same panic boundary for short
//! calls that run on the calling thread.

use crate::errors::to_py_err;
use adjconf::cancel::Cancel;
use pyo3::prelude::*;
use std::panic::{catch_unwind, AssertUnwindSafe};
use std::time::Duration;

/// How often the calling thread looks for Ctrl-C while the work runs: well
/// under the one second a user waits before pressing it again.
const POLL: Duration = Duration::from_millis(50);

/// The text of a panic payload (`&str` or `String`, as `panic!` makes them).
fn panic_text(payload: &(dyn std::any::Any + Send)) -> String {
    payload
        .downcast_ref::<&str>()
        .map(|s| s.to_string())
        .or_else(|| payload.downcast_ref::<String>().cloned())
        .unwrap_or_else(|| "unknown panic".into())
}

/// `adjconf.errors.InternalError` for a panic inside `what`.
pub fn internal_error(py: Python<'_>, what: &str, text: &str) -> PyErr {
    let message = format!(
        "{what}: internal error (a defect in adjconf, please report it with the call that caused it): {text}"
    );
    match py
        .import("adjconf.errors")
        .and_then(|m| m.getattr("InternalError"))
        .and_then(|cls| cls.call1((message.clone(),)))
    {
        Ok(exc) => PyErr::from_value(exc),
        Err(_) => pyo3::exceptions::PyRuntimeError::new_err(message),
    }
}

/// Runs `work` on the calling thread, GIL held; a panic becomes an
/// `InternalError` naming `what`.
pub fn guarded<T>(py: Python<'_>, what: &str, work: impl FnOnce() -> PyResult<T>) -> PyResult<T> {
    match catch_unwind(AssertUnwindSafe(work)) {
        Ok(r) => r,
        Err(payload) => Err(internal_error(py, what, &panic_text(&*payload))),
    }
}

/// Runs `work` with the GIL released on a worker thread, polling for
/// Ctrl-C meanwhile (see the module docs). Core errors map to
/// `adjconf.errors`; a cancellation caused by Ctrl-C raises the
/// `KeyboardInterrupt` itself (one set through the Rust API becomes
/// `CancelledError`); a panic becomes `InternalError` naming `what`.
pub fn run_cancellable<T: Send>(
    py: Python<'_>,
    what: &str,
    work: impl FnOnce(&Cancel) -> adjconf::Result<T> + Send,
) -> PyResult<T> {
    let cancel = Cancel::new();
    let caller = std::thread::current();
    let (outcome, interrupt) = py.detach(|| {
        std::thread::scope(|scope| {
            let worker = scope.spawn(|| {
                let r = catch_unwind(AssertUnwindSafe(|| work(&cancel)));
                caller.unpark();
                r
            });
            let mut interrupt: Option<PyErr> = None;
            while !worker.is_finished() {
                std::thread::park_timeout(POLL);
                if interrupt.is_none() && !worker.is_finished() {
                    if let Err(e) = Python::attach(|py| py.check_signals()) {
                        interrupt = Some(e);
                        cancel.cancel();
                    }
                }
            }
            // The worker catches its own panics, so joining cannot fail.
            let outcome = worker.join().unwrap_or_else(Err);
            (outcome, interrupt)
        })
    });
    match (outcome, interrupt) {
        (_, Some(interrupt)) => Err(interrupt),
        (Ok(r), None) => r.map_err(to_py_err),
        (Err(payload), None) => Err(internal_error(py, what, &panic_text(&*payload))),
    }
}
