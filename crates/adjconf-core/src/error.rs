//! The one error type of adjconf.
//!
//! Every public entry point validates its inputs and returns [`Error`] with
//! structured fields that name the offending argument or key, never a panic
//! or a silent NaN. The Python bindings map each variant to an exception
//! class of `adjconf.errors`.

use thiserror::Error as ThisError;

/// Everything that can go wrong in adjconf.
#[non_exhaustive]
#[derive(Debug, Clone, PartialEq, ThisError)]
pub enum Error {
    /// An array or list has the wrong length.
    #[error("{what}: expected length {expected}, got {got}")]
    SizeMismatch {
        /// The argument or field, e.g. `"q"` or `"robot.tau_max"`.
        what: String,
        /// The length it must have.
        expected: usize,
        /// The length it has.
        got: usize,
    },
    /// A number that must be finite is NaN or infinite.
    #[error("{what}: value must be finite, got {value}")]
    NonFinite {
        /// The argument or field.
        what: String,
        /// The offending value.
        value: f64,
    },
    /// A value is out of its allowed domain (negative mass, zero radius, …).
    #[error("{what}: {reason}")]
    InvalidValue {
        /// The argument or field.
        what: String,
        /// Why the value is rejected.
        reason: String,
    },
    /// A name (link, point, joint, preset, obstacle kind) is not known.
    #[error("{what}: unknown name '{name}'{hint}")]
    UnknownName {
        /// What kind of name it is, e.g. `"link"`.
        what: String,
        /// The name given.
        name: String,
        /// Extra text, e.g. the names that exist (starts with `"; "`).
        hint: String,
    },
    /// A robot description (URDF, DH table) cannot be turned into a model.
    #[error("robot description: {reason}")]
    Model {
        /// Why the description is rejected.
        reason: String,
    },
    /// A file cannot be read or parsed (scenario, URDF).
    #[error("{what}: {reason}")]
    Parse {
        /// The file or key.
        what: String,
        /// The parser's message.
        reason: String,
    },
    /// A problem has no solution (unreachable target, pose that cannot be held, …).
    #[error("infeasible: {what}: {reason}")]
    Infeasible {
        /// What cannot be satisfied.
        what: String,
        /// By how much or why.
        reason: String,
    },
    /// A numerical solver failed in a way the caller cannot fix by changing input.
    #[error("solver: {reason}")]
    Solver {
        /// What happened.
        reason: String,
    },
    /// The caller cancelled a long call through its [`crate::cancel::Cancel`]
    /// token (in Python: Ctrl-C).
    #[error("{what}: cancelled")]
    Cancelled {
        /// The call that stopped, e.g. `"plan"`.
        what: String,
    },
}

/// `Result` with adjconf's [`Error`].
pub type Result<T> = std::result::Result<T, Error>;

impl Error {
    /// Shorthand for [`Error::InvalidValue`].
    pub fn invalid(what: impl Into<String>, reason: impl Into<String>) -> Self {
        Error::InvalidValue {
            what: what.into(),
            reason: reason.into(),
        }
    }
}

/// Checks that `got == expected`, naming `what` otherwise.
pub fn check_len(what: &str, expected: usize, got: usize) -> Result<()> {
    if expected == got {
        Ok(())
    } else {
        Err(Error::SizeMismatch {
            what: what.to_string(),
            expected,
            got,
        })
    }
}

/// Checks that every value of `values` is finite, naming `what[i]` otherwise.
pub fn check_finite(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(i) => Err(Error::NonFinite {
            what: format!("{what}[{i}]"),
            value: values[i],
        }),
    }
}

/// Checks that `values` has length `expected` and only finite entries.
pub fn check_vector(what: &str, expected: usize, values: &[f64]) -> Result<()> {
    check_len(what, expected, values.len())?;
    check_finite(what, values)
}

/// Checks that `value` is finite and `≥ 0`, naming it `what`.
pub fn check_nonnegative(what: &str, value: f64) -> Result<()> {
    if value.is_finite() && value >= 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            what,
            format!("must be finite and >= 0, got {value}"),
        ))
    }
}

/// Checks that `value` is finite and `> 0`, naming it `what`.
pub fn check_positive(what: &str, value: f64) -> Result<()> {
    if value.is_finite() && value > 0.0 {
        Ok(())
    } else {
        Err(Error::invalid(
            what,
            format!("must be finite and > 0, got {value}"),
        ))
    }
}

/// Checks that every value of `values` is finite and `> 0`, naming
/// `what[i]` otherwise.
pub fn check_each_positive(what: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !(v.is_finite() && *v > 0.0)) {
        None => Ok(()),
        Some(i) => check_positive(&format!("{what}[{i}]"), values[i]),
    }
}

/// Checks that a size `value` lies in `[min, max]`, naming `what`; `why`
/// says what the upper limit protects (memory, run time), so that the user
/// knows whether to lower the value or split the work.
///
/// Sizes are checked with this before anything is allocated from them.
pub fn check_count(what: &str, value: usize, min: usize, max: usize, why: &str) -> Result<()> {
    if value < min {
        Err(Error::invalid(
            what,
            format!("must be >= {min}, got {value}"),
        ))
    } else if value > max {
        Err(Error::invalid(
            what,
            format!("must be <= {max}, got {value} ({why})"),
        ))
    } else {
        Ok(())
    }
}
