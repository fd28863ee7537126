//! Monte Carlo verdicts in the explorer: remembered per design for the scenario they were flown
//! on (from `m` or from `v`), and the state of the background validation of a whole front (`v`).

use crate::model::Design;
use crate::simulate::DesignVerdict;
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

/// The Monte Carlo verdict of every design validated so far, keyed by the design itself (so a
/// verdict survives archive snapshots that reorder or renumber the designs). Valid for one
/// scenario: the explorer clears it when the scenario changes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Verdicts(HashMap<Design, DesignVerdict>);

impl Verdicts {
    /// The verdict on `design`, if it was validated.
    pub fn get(&self, design: &Design) -> Option<&DesignVerdict> {
        self.0.get(design)
    }

    /// Remembers the verdict on `design` (a newer one replaces an older one).
    pub fn insert(&mut self, design: Design, verdict: DesignVerdict) {
        self.0.insert(design, verdict);
    }

    /// Forgets every verdict.
    pub fn clear(&mut self) {
        self.0.clear();
    }

    /// How many designs have a verdict.
    pub fn len(&self) -> usize {
        self.0.len()
    }

    /// No design has a verdict.
    pub fn is_empty(&self) -> bool {
        self.0.is_empty()
    }
}

/// A validation of a front running in the background.
#[derive(Debug, Clone)]
pub struct FrontRun {
    /// Tells its events from those of an earlier, cancelled validation.
    pub generation: u64,
    /// Designs in this validation (those of the front without a verdict when it started).
    pub designs: usize,
    /// Designs of this validation whose verdict has arrived.
    pub validated: usize,
    /// Monte Carlo runs done, over every design and baseline.
    pub done: usize,
    /// Monte Carlo runs in all.
    pub total: usize,
    /// Set to stop the validation thread.
    pub cancel: Arc<AtomicBool>,
}

impl FrontRun {
    /// Asks the validation thread to stop after the run it is flying.
    pub fn cancel(&self) {
        self.cancel.store(true, Ordering::Relaxed);
    }

    /// Whole percent of the runs done.
    pub fn percent(&self) -> usize {
        (self.done * 100).checked_div(self.total).unwrap_or(0)
    }
}

/// The state of `v`, the background validation of the whole front.
#[derive(Debug, Clone, Default)]
pub enum FrontValidation {
    /// Nothing running.
    #[default]
    Idle,
    /// A validation is running.
    Running(FrontRun),
}

impl FrontValidation {
    /// The running validation, if any.
    pub fn running(&self) -> Option<&FrontRun> {
        match self {
            FrontValidation::Idle => None,
            FrontValidation::Running(r) => Some(r),
        }
    }

    /// Cancels a running validation (its thread stops; late events are ignored) and goes idle;
    /// true when one was running.
    pub fn stop(&mut self) -> bool {
        match std::mem::take(self) {
            FrontValidation::Idle => false,
            FrontValidation::Running(r) => {
                r.cancel();
                true
            }
        }
    }
}
