//! Monte Carlo validation of a design: fly the scenario many times with process and
//! sensor noise, run each baseline's real filters, and compare what they achieve with what the
//! covariance analysis (docs/spec.md §4) predicts.
//!
//! Per run and baseline, the true state of every UAV starts at its `state` and follows
//! x_k = F x_{k-1} + g (u_{k-1} + w) per axis, w ~ N(0, q), where the command u is the
//! formation-keeping law of [`control`] on the UAV's own reported estimate (known to the
//! filter, which adds g u to its prediction), or zero with [`Truth::OpenLoop`]. Every physical
//! measurement the baseline switches
//! on is read once per epoch from the true positions with its own noise (GNSS: x and y each with
//! variance reference/L; UWB range; bearing atan2(dy, dx) - heading of the observer), and that
//! one reading goes to every filter that fuses it. Every filter is an EKF started at its UAVs'
//! `estimate` with covariance `initial_variance * I` and linearised at its own estimates. Each
//! epoch it propagates its local estimate, fuses its local measurements (stacked), then its
//! interaction measurements with the other filters' local posterior estimates and covariances
//! (joint blocks within a foreign filter, zero between filters); that last result is what it
//! reports, and it is not propagated. An update whose innovations are implausible (beyond
//! [`RELINEARISE_SIGMAS`] predicted standard deviations) is relinearised at its own result
//! (the iterated EKF, [`Update::Iterated`], the default); [`Update::Ekf`] never relinearises.
//! Relative measurements between UAVs closer than
//! [`MIN_SEPARATION`](crate::eval::dynamics::MIN_SEPARATION) (true or estimated positions) are
//! skipped; with the scenario's opt-in `[analysis] min_separation` the filters also skip those
//! whose UAVs are closer than it in the flight plan (as the analysis) or in their estimates.
//!
//! # Statistics (the settle window, epochs `settle_steps..=horizon_steps`)
//!
//! With N runs and E window epochs, for UAV i with reported error e (estimate minus truth):
//! - the sample error covariance is the second moment averaged over runs and window epochs,
//!   C = (1 / NE) sum e e^T (not mean-subtracted, so a bias counts as error); the predicted
//!   covariance is the covariance analysis averaged over the same epochs, P = (1 / E) sum P_k.
//!   In the scenarios at hand both are nearly constant over the window.
//! - RMS position error sqrt(C_px + C_py) next to the predicted sqrt(P_px + P_py) (2-D, radial)
//!   and the filters' own reported standard deviation (reported variances averaged over runs and
//!   window epochs); the same for velocity. The covariance analysis linearises on the nominal,
//!   noise-free trajectory; in open loop the simulated UAVs drift away from it under process
//!   noise, so with relative measurements (whose information depends on the geometry) the
//!   filters' own covariance, not the prediction, is what their errors should match.
//! - [`FlightDeviation`]: how far the true flight left the nominal trajectory the analysis
//!   linearises on: per UAV the RMS and largest |p - p_nom|, per pair of UAVs the RMS and
//!   largest deviation of their distance and of the bearing of the higher-index UAV seen from
//!   the lower one (geometric, wrapped), over all runs and window epochs.
//! - `excess` = lambda_max(W (C - P) W), W = Req^(-1/2): how far, in units of the requirement,
//!   the simulated error exceeds the prediction in its worst direction (<= 0 up to sampling
//!   noise when the prediction is right or pessimistic).
//! - NEES: at every window epoch the 6-state NEES with the filter's own reported covariance,
//!   averaged over the N runs. Runs are independent, so N * NEES_k ~ chi-square(6N) for a
//!   consistent filter, and the two-sided 95% bounds are the chi-square(6N) 2.5% and 97.5%
//!   quantiles divided by N. Epochs are correlated, so no bound is claimed for a sum over
//!   epochs: the report gives the fraction of window epochs whose run-average lies inside the
//!   bounds (about 0.95 for a consistent filter) and above the upper bound, the largest one,
//!   and the window mean. The window mean has a smaller spread than one epoch's average, so
//!   testing it against the N-run bounds is conservative: a UAV is `consistent` when its window
//!   mean NEES is not above the upper bound, a filter when all its UAVs are.
//! - `sample_ratio` = the baseline's criterion applied to C against the requirement; the
//!   requirement holds in simulation when it is <= 1 for every UAV. `predicted_ratio` is the
//!   covariance analysis' worst ratio over the window (what `coopnav evaluate` reports);
//!   `predicted_mean_ratio` the criterion applied to P, the like-for-like prediction of
//!   `sample_ratio`.
//!
//! Deterministic for a seed whatever the number of threads: every run has its own ChaCha8
//! generator seeded from (seed, baseline, run), runs are spread over the rayon pool in chunks
//! of [`CHUNK`] and their results added to the statistics in run order (memory does not grow
//! with the number of runs).

pub mod control;
mod flights;
mod front;
mod intervals;
mod nominal;
mod run;
mod stats;
mod sums;

pub use control::{Controller, ControllerError, LqrWeights, Truth};
pub use front::{BaselineVerdict, DesignVerdict, validate_front};
pub use intervals::{
    Interval, REPLICATES, RunSummary, Verdict, acceleration, jackknife, replicates,
};
pub use run::{MAX_ITERATIONS, RELINEARISE_SIGMAS, Update};
pub use stats::{chi_square_quantile, nees_bounds};

use crate::eval::Architecture;
use crate::model::{Design, Scenario};
use flights::{Counter, validate_counted};
use serde::Serialize;
use std::sync::atomic::AtomicBool;

/// Runs flown in parallel before their results are added to the statistics (in run order).
pub const CHUNK: usize = 64;

/// How to fly a Monte Carlo validation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Settings {
    /// Runs per baseline: all of them, or the first batch when `max_runs` is set.
    pub runs: usize,
    /// `Some(cap)`: after the first `runs`, fly more batches of the baselines whose verdict is
    /// undecided (each doubling the runs flown, at most to `cap`) until every verdict of the
    /// design is decided or the cap is reached. `None`: exactly `runs`.
    pub max_runs: Option<usize>,
    /// The seed the runs are drawn from.
    pub seed: u64,
    /// The truth model.
    pub truth: Truth,
    /// Opt-in gate (m): the filters fuse no relative measurement between UAVs whose
    /// estimates are closer than this. 0 (the default) keeps the analysed filters
    /// (docs/spec.md §3), which skip only below
    /// [`MIN_SEPARATION`](crate::eval::dynamics::MIN_SEPARATION).
    pub min_separation: f64,
    /// How the filters apply an update ([`Update::Iterated`] by default).
    pub update: Update,
}

impl Settings {
    /// `runs` runs from `seed`, formation keeping with the default LQR gain.
    pub fn new(scenario: &Scenario, runs: usize, seed: u64) -> Settings {
        Settings {
            runs,
            max_runs: None,
            seed,
            truth: Truth::formation_keeping(scenario.dynamics.dt),
            min_separation: 0.0,
            update: Update::Iterated,
        }
    }
}

pub use crate::sync::Cancelled;

/// A validation with the truth model flown and the flight's deviations from the nominal
/// trajectory.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Validation {
    /// The truth model flown.
    pub truth: Truth,
    /// The filters' relative-measurement gate, m (see [`Settings::min_separation`]).
    pub min_separation: f64,
    /// How the filters applied their updates.
    pub update: Update,
    /// The filters' validation.
    pub report: SimulationReport,
    /// One entry per baseline, in the scenario's order.
    pub flight: Vec<FlightDeviation>,
}

/// How far the true flights of one baseline left the nominal trajectory, over all runs and
/// window epochs.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FlightDeviation {
    /// Per UAV, |true position - nominal position|, m.
    pub uavs: Vec<Deviation>,
    /// Per unordered pair of UAVs.
    pub pairs: Vec<PairDeviation>,
}

/// The RMS and the largest absolute value of a deviation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Deviation {
    /// Root mean square.
    pub rms: f64,
    /// Largest absolute value.
    pub max: f64,
}

/// The deviations of one pair of UAVs from their nominal geometry.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PairDeviation {
    /// The lower-index UAV (0-based; shown 1-based).
    pub a: usize,
    /// The higher-index UAV (0-based).
    pub b: usize,
    /// Nominal distance, averaged over the window, m.
    pub nominal_distance: f64,
    /// True distance minus nominal, m.
    pub distance: Deviation,
    /// Bearing of b from a (atan2 of the true relative position, no heading) minus nominal,
    /// wrapped to (-pi, pi], rad.
    pub bearing: Deviation,
}

/// The validation of a design: every baseline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SimulationReport {
    /// Monte Carlo runs per baseline (the most any baseline flew, with `max_runs`).
    pub runs: usize,
    /// The seed the runs were drawn from.
    pub seed: u64,
    /// First epoch of the window (settle_steps).
    pub first_epoch: usize,
    /// Last epoch of the window (horizon_steps).
    pub last_epoch: usize,
    /// Lower 95% bound of the run-averaged 6-state NEES at one epoch.
    pub nees_lower: f64,
    /// Upper 95% bound of the run-averaged 6-state NEES at one epoch.
    pub nees_upper: f64,
    /// One entry per baseline, in the scenario's order.
    pub baselines: Vec<BaselineValidation>,
    /// The 95 % bootstrap interval of the worst simulated ratio over baselines and UAVs.
    pub worst_ratio_interval: Interval,
    /// The design's verdict: that of `worst_ratio_interval`.
    pub verdict: Verdict,
}

impl SimulationReport {
    /// Every filter of every baseline is consistent.
    pub fn consistent(&self) -> bool {
        self.baselines.iter().all(|b| b.consistent)
    }
}

/// The validation of one baseline.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct BaselineValidation {
    /// The baseline's name.
    pub name: String,
    /// Its architecture class.
    #[serde(serialize_with = "architecture_name")]
    pub architecture: Architecture,
    /// One entry per UAV.
    pub uavs: Vec<UavValidation>,
    /// One entry per filter, by host.
    pub filters: Vec<FilterValidation>,
    /// Every filter is consistent.
    pub consistent: bool,
    /// The requirement holds for the simulated errors (every `sample_ratio` <= 1).
    pub requirement_met: bool,
    /// The requirement holds in the covariance analysis (every `predicted_ratio` <= 1).
    pub predicted_requirement_met: bool,
    /// The epochs (first, last) of this baseline's statistics when it has a `window`
    /// (otherwise the report's `first_epoch..=last_epoch`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub window: Option<(usize, usize)>,
    /// The runs this baseline flew.
    pub runs: usize,
    /// The 95% bounds of the run-averaged NEES at one epoch for `runs` runs.
    pub nees_lower: f64,
    /// Upper bound, as `nees_lower`.
    pub nees_upper: f64,
    /// The 95 % bootstrap interval of the worst `sample_ratio` over the UAVs.
    pub ratio_interval: Interval,
    /// The phase's verdict: that of `ratio_interval`.
    pub verdict: Verdict,
}

/// The consistency of one filter.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct FilterValidation {
    /// The UAV it runs on (0-based; shown 1-based).
    pub host: usize,
    /// The UAVs it estimates (0-based).
    pub members: Vec<usize>,
    /// It fuses interaction measurements.
    pub interaction: bool,
    /// The window-mean NEES of every UAV it estimates is not above the upper bound.
    pub consistent: bool,
}

/// The statistics of one UAV over the settle window (see the module documentation).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct UavValidation {
    /// RMS 2-D position error, m.
    pub rms_position: f64,
    /// Predicted 2-D position standard deviation, m.
    pub predicted_position_std: f64,
    /// The filters' own reported 2-D position standard deviation (root of the reported
    /// variance averaged over runs and window epochs), m.
    pub filter_position_std: f64,
    /// RMS 2-D velocity error, m/s.
    pub rms_velocity: f64,
    /// Predicted 2-D velocity standard deviation, m/s.
    pub predicted_velocity_std: f64,
    /// The filters' own reported 2-D velocity standard deviation, m/s.
    pub filter_velocity_std: f64,
    /// lambda_max(W (C - P) W) with W = Req^(-1/2).
    pub excess: f64,
    /// Window mean of the run-averaged NEES.
    pub nees_mean: f64,
    /// Largest run-averaged NEES over the window.
    pub nees_max: f64,
    /// Fraction of window epochs whose run-averaged NEES is inside the bounds.
    pub nees_inside: f64,
    /// Fraction of window epochs whose run-averaged NEES is above the upper bound.
    pub nees_above: f64,
    /// The run-averaged NEES at every window epoch.
    pub nees_by_epoch: Vec<f64>,
    /// `nees_mean` is not above the upper bound.
    pub consistent: bool,
    /// The criterion applied to the sample covariance C.
    pub sample_ratio: f64,
    /// The covariance analysis' worst ratio over the window.
    pub predicted_ratio: f64,
    /// The 95 % bootstrap interval of `sample_ratio` (runs resampled).
    pub ratio_interval: Interval,
    /// The 95 % bootstrap interval of `nees_mean` (runs resampled).
    pub nees_interval: Interval,
    /// The criterion applied to the predicted covariance averaged over the window epochs:
    /// what `sample_ratio` estimates when the prediction is right (`predicted_ratio` is the
    /// worst epoch, which is at least this).
    pub predicted_mean_ratio: f64,
}

fn architecture_name<S: serde::Serializer>(a: &Architecture, s: S) -> Result<S::Ok, S::Error> {
    s.serialize_str(a.name())
}

/// Runs `runs` Monte Carlo flights of every baseline of `design`, formation keeping with the
/// default controller, and validates its filters. `progress(done, total)` is called (from
/// worker threads, in no particular order) after each run; `total` = runs x baselines. Pure
/// apart from the callback; uses the current rayon pool. With `runs = 0` every statistic is
/// NaN.
pub fn simulate(
    scenario: &Scenario,
    design: &Design,
    runs: usize,
    seed: u64,
    progress: &(dyn Fn(usize, usize) + Sync),
) -> SimulationReport {
    let settings = Settings::new(scenario, runs, seed);
    let never = AtomicBool::new(false);
    match validate(scenario, design, &settings, progress, &never) {
        Ok(v) => v.report,
        Err(Cancelled) => unreachable!("the cancel flag is never set"),
    }
}

/// Flies `settings.runs` Monte Carlo runs (then, with `settings.max_runs`, batches until
/// decided) of every baseline of `design` with `settings.truth`, validates its filters and
/// measures the flight's deviations from the nominal trajectory. `progress(done, total)` as
/// for [`simulate`] (`total` grows by each further batch). When `cancel` becomes true the
/// remaining runs are skipped and the result is `Err(Cancelled)`.
pub fn validate(
    scenario: &Scenario,
    design: &Design,
    settings: &Settings,
    progress: &(dyn Fn(usize, usize) + Sync),
    cancel: &AtomicBool,
) -> Result<Validation, Cancelled> {
    let counter = Counter::new(settings.runs * scenario.baselines.len(), progress);
    validate_counted(scenario, design, settings, &counter, cancel)
}

/// The seed of run `run` of baseline `baseline` (SplitMix64 finalizers chained, so nearby
/// inputs give unrelated streams).
fn run_seed(seed: u64, baseline: usize, run: usize) -> u64 {
    splitmix(splitmix(splitmix(seed) ^ baseline as u64) ^ run as u64)
}

fn splitmix(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_seeds_differ() {
        let mut seen = std::collections::HashSet::new();
        for b in 0..3 {
            for r in 0..100 {
                assert!(seen.insert(run_seed(1, b, r)));
            }
        }
        assert_ne!(run_seed(1, 0, 0), run_seed(2, 0, 0));
    }
}
