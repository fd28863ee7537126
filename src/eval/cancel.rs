//! Cancelling an analysis in progress. A shell (a signal handler, the explorer's pause) sets a
//! shared [`CancelFlag`]; an [`Evaluator`](super::Evaluator) that holds the flag looks at it
//! once per epoch and, when it is set, abandons the analysis by unwinding with [`Cancelled`]
//! (without the panic hook, so nothing is printed). Nothing half-computed is kept: the
//! evaluator's caches receive only finished results. Whoever runs the analysis catches the
//! unwind ([`is_cancelled`] tells it from a real panic) and drops the work it was part of; the
//! annealer does so per step, so a run is left as it was before the step and can go on.

use std::any::Any;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// A flag shared between the thread that asks for cancellation and the analyses it cancels.
#[derive(Debug, Clone, Default)]
pub struct CancelFlag(Arc<AtomicBool>);

impl CancelFlag {
    /// A flag that is not set.
    pub fn new() -> Self {
        Self::default()
    }

    /// The flag as an `Arc`, for a signal handler to set (`signal_hook::flag::register`).
    pub fn shared(&self) -> Arc<AtomicBool> {
        Arc::clone(&self.0)
    }

    /// Asks every analysis that holds the flag to stop.
    pub fn set(&self) {
        self.0.store(true, Ordering::SeqCst);
    }

    /// Lets analyses run again.
    pub fn clear(&self) {
        self.0.store(false, Ordering::SeqCst);
    }

    /// Whether cancellation was asked for.
    pub fn is_set(&self) -> bool {
        self.0.load(Ordering::Relaxed)
    }

    /// Unwinds with [`Cancelled`] when the flag is set.
    pub fn check(&self) {
        if self.is_set() {
            cancel();
        }
    }
}

/// Two flags are equal when they are the same flag.
impl PartialEq for CancelFlag {
    fn eq(&self, other: &Self) -> bool {
        Arc::ptr_eq(&self.0, &other.0)
    }
}

impl Eq for CancelFlag {}

pub use crate::sync::Cancelled;

#[cold]
fn cancel() -> ! {
    std::panic::resume_unwind(Box::new(Cancelled))
}

/// Whether a caught unwind payload is a cancellation rather than a panic.
pub fn is_cancelled(payload: &(dyn Any + Send)) -> bool {
    payload.is::<Cancelled>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::panic::catch_unwind;

    #[test]
    fn a_set_flag_unwinds_with_cancelled_and_a_clear_one_does_not() {
        let flag = CancelFlag::new();
        assert!(catch_unwind(|| flag.check()).is_ok());
        flag.set();
        let payload = catch_unwind(|| flag.check()).expect_err("a set flag unwinds");
        assert!(is_cancelled(payload.as_ref()));
        flag.clear();
        assert!(catch_unwind(|| flag.check()).is_ok());
        let other = catch_unwind(|| panic!("a real panic")).expect_err("it panics");
        assert!(!is_cancelled(other.as_ref()));
    }

    #[test]
    fn clones_share_the_flag() {
        let a = CancelFlag::new();
        let b = a.clone();
        b.set();
        assert!(a.is_set());
        assert_eq!(a, b);
        assert_ne!(a, CancelFlag::new());
    }
}
