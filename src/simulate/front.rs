//! Validation of many designs at once (a whole front): one compact verdict per design, in
//! parallel, with a progress callback and a cancel flag, for the CLI and the explorer.

use super::flights::{Counter, validate_counted};
use super::{Cancelled, Interval, Settings, SimulationReport, Verdict};
use crate::model::{Design, Scenario};
use rayon::prelude::*;
use serde::Serialize;
use std::sync::atomic::AtomicBool;

/// The Monte Carlo verdict on one baseline of a design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineVerdict {
    /// The baseline's name.
    pub name: String,
    /// The covariance analysis' worst ratio over UAVs and window epochs.
    pub predicted_ratio: f64,
    /// The criterion applied to the simulated error second moment, worst UAV.
    pub simulated_ratio: f64,
    /// `simulated_ratio <= 1`.
    pub requirement_met: bool,
    /// Every filter is consistent.
    pub consistent: bool,
    /// The runs it flew.
    pub runs: usize,
    /// The 95 % bootstrap interval of `simulated_ratio`.
    pub ratio_interval: Interval,
    /// `met`, `missed` or `undecided` by `ratio_interval`.
    pub verdict: Verdict,
    /// The criterion applied to the window-mean predicted covariance, worst UAV: the
    /// prediction of `simulated_ratio` itself (`predicted_ratio` is the worst epoch).
    pub predicted_mean_ratio: f64,
}

/// The Monte Carlo verdict on a design.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct DesignVerdict {
    /// One entry per baseline, in the scenario's order.
    pub baselines: Vec<BaselineVerdict>,
    /// Largest `predicted_ratio` over the baselines.
    pub predicted_worst_ratio: f64,
    /// Largest `simulated_ratio` over the baselines.
    pub simulated_worst_ratio: f64,
    /// Every baseline's requirement holds in simulation.
    pub requirement_met: bool,
    /// Every filter of every baseline is consistent.
    pub consistent: bool,
    /// The most runs a baseline flew.
    pub runs: usize,
    /// The 95 % bootstrap interval of `simulated_worst_ratio`.
    pub worst_ratio_interval: Interval,
    /// `met`, `missed` or `undecided` by `worst_ratio_interval`.
    pub verdict: Verdict,
}

impl From<&SimulationReport> for DesignVerdict {
    fn from(r: &SimulationReport) -> Self {
        let worst = |f: &dyn Fn(&super::UavValidation) -> f64, b: &super::BaselineValidation| {
            b.uavs.iter().map(f).fold(f64::NEG_INFINITY, f64::max)
        };
        let baselines: Vec<BaselineVerdict> = r
            .baselines
            .iter()
            .map(|b| BaselineVerdict {
                name: b.name.clone(),
                predicted_ratio: worst(&|u| u.predicted_ratio, b),
                simulated_ratio: worst(&|u| u.sample_ratio, b),
                requirement_met: b.requirement_met,
                consistent: b.consistent,
                runs: b.runs,
                ratio_interval: b.ratio_interval,
                verdict: b.verdict,
                predicted_mean_ratio: worst(&|u| u.predicted_mean_ratio, b),
            })
            .collect();
        let max = |f: &dyn Fn(&BaselineVerdict) -> f64| {
            baselines.iter().map(f).fold(f64::NEG_INFINITY, f64::max)
        };
        DesignVerdict {
            predicted_worst_ratio: max(&|b| b.predicted_ratio),
            simulated_worst_ratio: max(&|b| b.simulated_ratio),
            requirement_met: baselines.iter().all(|b| b.requirement_met),
            consistent: baselines.iter().all(|b| b.consistent),
            runs: r.runs,
            worst_ratio_interval: r.worst_ratio_interval,
            verdict: r.verdict,
            baselines,
        }
    }
}

/// Validates every design of `designs` with `settings` (designs in parallel on the current
/// rayon pool, each flown as by [`super::validate`]) and returns one verdict per design, in
/// order. `progress(done, total)` is called after each run from worker threads, `total` =
/// designs x baselines x runs, grown by every further batch (`settings.max_runs`). When
/// `cancel` becomes true the remaining runs are skipped and the result is `Err(Cancelled)`.
/// Every design draws the same run seeds, so the verdicts are the same whatever the number of
/// threads, and equal to validating each design alone.
pub fn validate_front(
    scenario: &Scenario,
    designs: &[Design],
    settings: &Settings,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<Vec<DesignVerdict>, Cancelled> {
    let total = designs.len() * scenario.baselines.len() * settings.runs;
    let counter = Counter::new(total, progress);
    designs
        .par_iter()
        .map(|d| {
            validate_counted(scenario, d, settings, &counter, cancel)
                .map(|v| DesignVerdict::from(&v.report))
        })
        .collect()
}
