//! The run's parallel plumbing: items on the pool with their panics caught, the per-thread
//! evaluators, and the turn of a cancellation into [`AnnealError::Cancelled`]. Nothing here
//! decides anything about the search; every result is used in item order.

use super::AnnealError;
use crate::eval::{Evaluation, Evaluator, is_cancelled};
use crate::model::Design;
use crate::optimize::chain::Analyser;
use crate::sync::{lock, panic_message};
use rayon::prelude::*;
use std::panic::{AssertUnwindSafe, catch_unwind, resume_unwind};
use std::sync::Mutex;

/// Runs `f` on every item in parallel; after every item has run, a panic becomes
/// [`ItemFailure::Panicked`] of the first item (in item order) that panicked, and otherwise a
/// cancelled item [`ItemFailure::Cancelled`].
pub(super) fn par_guarded<T: Send, R: Send>(
    pool: &rayon::ThreadPool,
    items: &mut [T],
    f: impl Fn(usize, &mut T) -> R + Sync,
) -> Result<Vec<R>, ItemFailure> {
    let results: Vec<Result<R, Box<dyn std::any::Any + Send>>> = pool.install(|| {
        items
            .par_iter_mut()
            .enumerate()
            .map(|(k, t)| catch_unwind(AssertUnwindSafe(|| f(k, t))))
            .collect()
    });
    let mut out = Vec::with_capacity(results.len());
    let mut cancelled = false;
    for (k, r) in results.into_iter().enumerate() {
        match r {
            Ok(x) => out.push(x),
            Err(p) if is_cancelled(p.as_ref()) => cancelled = true,
            Err(p) => return Err(ItemFailure::Panicked(k, panic_message(p.as_ref()))),
        }
    }
    if cancelled {
        return Err(ItemFailure::Cancelled);
    }
    Ok(out)
}

/// Runs `f`; a cancellation ([`super::AnnealOptions::cancel`]) becomes
/// `Err(AnnealError::Cancelled)`, a panic goes on unwinding.
pub(super) fn cancellable<R>(f: impl FnOnce() -> R) -> Result<R, AnnealError> {
    catch_unwind(AssertUnwindSafe(f)).map_err(|p| {
        if is_cancelled(p.as_ref()) {
            AnnealError::Cancelled
        } else {
            resume_unwind(p)
        }
    })
}

/// Why an item of [`par_guarded`] did not finish.
#[derive(Debug, PartialEq)]
pub(super) enum ItemFailure {
    /// Some item's analysis was cancelled.
    Cancelled,
    /// Item `.0` (the first in item order that panicked) panicked with message `.1`.
    Panicked(usize, String),
}

/// The evaluators of a pool, one per thread; each call uses the current thread's.
pub(super) struct OnThread<'a>(pub(super) &'a [Mutex<Evaluator>]);

impl OnThread<'_> {
    pub(super) fn with<R>(&self, f: impl FnOnce(&mut Evaluator) -> R) -> R {
        let k = rayon::current_thread_index().unwrap_or(0) % self.0.len().max(1);
        // A poisoned evaluator only means an earlier step panicked; its caches are exact.
        let mut e = lock(&self.0[k]);
        f(&mut e)
    }
}

impl Analyser for OnThread<'_> {
    fn evaluate(&mut self, design: &Design) -> Evaluation {
        self.with(|e| e.evaluate(design))
    }

    fn if_feasible(&mut self, design: &Design) -> Option<Evaluation> {
        self.with(|e| e.evaluate_if_feasible(design))
    }
}
