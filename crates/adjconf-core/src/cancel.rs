//! Cancelling a long call from another thread.
//!
//! A [`Cancel`] token is a shared flag: the caller keeps a clone and calls
//! [`Cancel::cancel`]; the long call polls [`Cancel::check`] between units
//! of work (planning attempts, trajectory samples, TOPP grid points) and
//! stops with [`Error::Cancelled`]. A unit of work is at most a few
//! milliseconds, so a call stops well within a second. The Python bindings
//! set the flag when Ctrl-C arrives.

use crate::error::{Error, Result};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;

/// A cancellation flag shared between a long call and its caller.
#[derive(Debug, Clone, Default)]
pub struct Cancel {
    flag: Arc<AtomicBool>,
}

/// Two tokens are equal when they share one flag (clones of each other),
/// so that settings holding a token can still be compared.
impl PartialEq for Cancel {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.flag, &other.flag)
    }
}

impl Cancel {
    /// A token that is not cancelled.
    pub fn new() -> Self {
        Self::default()
    }

    /// Asks every call holding this token (or a clone) to stop.
    pub fn cancel(&self) {
        self.flag.store(true, Ordering::Relaxed);
    }

    /// Whether [`Cancel::cancel`] was called.
    pub fn is_cancelled(&self) -> bool {
        self.flag.load(Ordering::Relaxed)
    }

    /// `Err(Error::Cancelled)` naming `what` once cancelled.
    pub fn check(&self, what: &str) -> Result<()> {
        if self.is_cancelled() {
            Err(Error::Cancelled { what: what.into() })
        } else {
            Ok(())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clones_share_the_flag() {
        let a = Cancel::new();
        let b = a.clone();
        assert!(a.check("x").is_ok());
        b.cancel();
        assert!(a.is_cancelled());
        assert_eq!(
            a.check("plan"),
            Err(Error::Cancelled {
                what: "plan".into()
            })
        );
    }
}
