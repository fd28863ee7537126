//! What a scenario file may say: the accepted range of every number and the limits of counts
//! and names. A new numeric key gets its range here, and validation (`validate.rs`) checks it.

/// The accepted range of a number in a scenario file (docs/spec.md §1): inside it every
/// quantity the covariance analysis computes is a finite number.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Range {
    /// The smallest accepted value.
    pub min: f64,
    /// The largest accepted value.
    pub max: f64,
}

impl Range {
    const fn new(min: f64, max: f64) -> Self {
        Self { min, max }
    }

    /// Whether `x` lies in the range (bounds included).
    pub fn contains(self, x: f64) -> bool {
        x >= self.min && x <= self.max
    }
}

/// `dynamics.dt`, in s.
pub const DT_RANGE: Range = Range::new(1e-6, 1e3);
/// `dynamics.accel_noise`.
pub const ACCEL_NOISE_RANGE: Range = Range::new(1e-12, 1e6);
/// The variances of the state: `initial_variance` and requirement entries.
pub const VARIANCE_RANGE: Range = Range::new(1e-12, 1e12);
/// A sensor's `reference_variance`: its lower bound keeps the spread between the covariance of a
/// state no measurement observes (up to about 1e5) and the smallest measurement variance within
/// what the evaluator resolves in float64 (docs/model.md#precision).
pub const MEASUREMENT_VARIANCE_RANGE: Range = Range::new(1e-9, 1e12);
/// Every entry of `state` and `estimate` (m, m/s, m/s^2), in magnitude.
pub const STATE_RANGE: Range = Range::new(-1e7, 1e7);
/// `heading`, in rad.
pub const HEADING_RANGE: Range = Range::new(-1e3, 1e3);
/// Every cost entry.
pub const COST_RANGE: Range = Range::new(0.0, 1e12);
/// `[analysis] min_separation`, in m.
pub const SEPARATION_RANGE: Range = Range::new(0.0, 1e6);
/// A sensor's `max_range`, in m (above 0).
pub const RANGE_LIMIT_RANGE: Range = Range::new(0.0, 1e7);
/// `[analysis] warn_separation`, in m.
pub const WARN_SEPARATION_RANGE: Range = Range::new(0.0, 1e6);
/// The largest number of UAVs a scenario may have (UAV sets are 64-bit masks).
pub const MAX_AGENTS: usize = 64;
/// Names longer than this many characters are accepted with a warning.
pub const LONG_NAME: usize = 64;
/// Largest number of cost descents.
pub const MAX_DESCENTS: usize = 10_000;
/// Largest population size of `nsga2`.
pub const MAX_POPULATION: usize = 100_000;
/// Largest number of annealing chains.
pub const MAX_CHAINS: usize = 4096;
