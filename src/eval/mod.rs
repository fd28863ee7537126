//! Pure functions of (Scenario, Design): measurements and filters, the covariance analysis
//! (local + interaction), the objectives and the architecture class. No I/O.
//!
//! The rooms:
//! - [`structure`]: a design's measurements and filters per baseline, and the costs; a new
//!   sensor type starts here (a [`structure::MeasurementKind`]) and gets its Jacobian rows in
//!   [`dynamics`] (the motion model and the nominal trajectory);
//! - [`evaluator`]: the [`Evaluator`] that the optimizer, the CLI and the explorer call, the
//!   production analysis with its caches, early exits and counters;
//! - [`reference`](mod@reference): the plain dense analysis it is checked against (and that
//!   the Monte Carlo validation compares with);
//! - `kernels`: the linear algebra of the evaluator, one file per kernel;
//! - [`risk`]: the flight-risk flag, the UAVs whose chain to a GNSS fix the filters may not
//!   linearise fairly from the prior (no number of the analysis depends on it);
//! - [`cancel`]: stopping an analysis in progress.
//!
//! This file holds the results ([`Evaluation`], [`BaselineEvaluation`]) and the ratio that
//! both analyses share.

pub mod cancel;
pub mod dynamics;
pub mod evaluator;
mod kernels;
pub mod reference;
pub mod risk;
pub mod structure;

pub use cancel::{CancelFlag, is_cancelled};
pub use evaluator::{Evaluator, EvaluatorStats};
pub use structure::{Architecture, BaselineStructure, baseline_structure};

use crate::model::{Criterion, Design, Scenario};
use nalgebra::Matrix6;

/// The result of one baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct BaselineEvaluation {
    pub architecture: Architecture,
    pub communication_cost: u64,
    pub computation_complexity: u64,
    /// Largest ratio over all UAVs and epochs of the settle window.
    pub worst_ratio: f64,
    /// Per UAV, its largest ratio over the window.
    pub uav_ratio: Vec<f64>,
    /// Per UAV, the largest of each of the six variances over the window.
    pub worst_variance: Vec<[f64; 6]>,
}

impl BaselineEvaluation {
    /// The result of a baseline of structure `st` from its per-UAV worst ratios and
    /// variances; the worst ratio is their largest.
    pub fn from_worst(
        st: &BaselineStructure,
        uav_ratio: Vec<f64>,
        worst_variance: Vec<[f64; 6]>,
    ) -> Self {
        Self {
            architecture: st.architecture,
            communication_cost: st.communication_cost,
            computation_complexity: st.computation_complexity,
            worst_ratio: uav_ratio.iter().copied().fold(f64::NEG_INFINITY, worst),
            uav_ratio,
            worst_variance,
        }
    }

    /// The requirement is met: worst_ratio is a finite number <= 1. A NaN or infinite ratio
    /// (a covariance that overflowed or is not a number) never meets it.
    pub fn feasible(&self) -> bool {
        self.worst_ratio.is_finite() && self.worst_ratio <= 1.0
    }
}

/// The result of a design: the three objectives and every baseline.
#[derive(Debug, Clone, PartialEq)]
pub struct Evaluation {
    pub sensor_cost: f64,
    /// Weight-averaged over baselines (normalised weights).
    pub communication_cost: f64,
    /// Weight-averaged over baselines (normalised weights).
    pub computation_complexity: f64,
    pub baselines: Vec<BaselineEvaluation>,
}

impl Evaluation {
    /// Every baseline's requirement is met and the three objectives are finite numbers.
    pub fn feasible(&self) -> bool {
        self.objectives().iter().all(|x| x.is_finite())
            && self.baselines.iter().all(BaselineEvaluation::feasible)
    }

    /// (sensor cost, communication cost, computation complexity).
    pub fn objectives(&self) -> [f64; 3] {
        [
            self.sensor_cost,
            self.communication_cost,
            self.computation_complexity,
        ]
    }

    /// Combines per-baseline results with the normalised `weights`.
    pub fn from_baselines(
        sensor_cost: f64,
        baselines: Vec<BaselineEvaluation>,
        weights: &[f64],
    ) -> Self {
        let communication_cost = baselines
            .iter()
            .zip(weights)
            .map(|(b, w)| w * b.communication_cost as f64)
            .sum();
        let computation_complexity = baselines
            .iter()
            .zip(weights)
            .map(|(b, w)| w * b.computation_complexity as f64)
            .sum();
        Evaluation {
            sensor_cost,
            communication_cost,
            computation_complexity,
            baselines,
        }
    }
}

/// The larger of two numbers, NaN when either is NaN (`f64::max` would drop the NaN, and a
/// window maximum over epochs with a NaN covariance would then look finite).
pub fn worst(a: f64, b: f64) -> f64 {
    if a.is_nan() || b.is_nan() {
        f64::NAN
    } else {
        a.max(b)
    }
}

/// A variance as the ratios see it: NaN when it is negative, which no covariance can be (the
/// analysis lost its precision, e.g. on a time step near overflow), so it never passes.
pub fn checked_variance(v: f64) -> f64 {
    if v < 0.0 { f64::NAN } else { v }
}

/// The ratio of a covariance block to the requirement (docs/spec.md §4). NaN when the block holds
/// a NaN or a negative variance, +inf when it holds an infinity: none ever meets a requirement.
pub fn ratio(p: &Matrix6<f64>, requirement: &[f64; 6], criterion: Criterion) -> f64 {
    let diagonal = (0..6)
        .map(|d| checked_variance(p[(d, d)]) / requirement[d])
        .fold(f64::NEG_INFINITY, worst);
    match criterion {
        Criterion::Diagonal => diagonal,
        Criterion::Loewner => {
            let mut m = *p;
            for r in 0..6 {
                for c in 0..6 {
                    m[(r, c)] /= (requirement[r] * requirement[c]).sqrt();
                }
            }
            loewner_ratio(&m)
        }
    }
}

/// lambda_max of a whitened symmetric 6x6 block: NaN when an entry is NaN or a diagonal entry
/// is negative, +inf when an entry is infinite, and never below the largest diagonal entry
/// (lambda_max >= every diagonal entry of a symmetric matrix, so the guard changes nothing
/// where the eigenvalue solver is accurate, and catches it where it is not, e.g. on entries
/// near overflow).
pub fn loewner_ratio(m: &Matrix6<f64>) -> f64 {
    if m.iter().any(|x| x.is_nan()) || (0..6).any(|d| m[(d, d)] < 0.0) {
        return f64::NAN;
    }
    if m.iter().any(|x| x.is_infinite()) {
        return f64::INFINITY;
    }
    let diagonal = (0..6).map(|d| m[(d, d)]).fold(f64::NEG_INFINITY, f64::max);
    let lambda = m.symmetric_eigenvalues().max();
    worst(lambda, diagonal)
}

/// The pseudo-inverse of a symmetric S that rounding left not positive definite: with
/// S = V diag(l) V^T, the sum of v v^T / l over the eigenvalues l above `m * epsilon` times the
/// largest (the others are rounding, and their directions carry no information that float64
/// resolves). Both analysis paths use it for the interaction update when the Cholesky of S
/// fails, so that they agree.
pub fn pseudo_inverse(s: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
    let m = s.nrows();
    let eig = s.clone().symmetric_eigen();
    let largest = eig.eigenvalues.iter().fold(0.0f64, |a, &l| a.max(l));
    let tol = m as f64 * f64::EPSILON * largest;
    let mut out = nalgebra::DMatrix::zeros(m, m);
    for (i, &l) in eig.eigenvalues.iter().enumerate() {
        if l > tol {
            let v = eig.eigenvectors.column(i);
            out += v * v.transpose() / l;
        }
    }
    out
}

/// Evaluates a design with the plain reference analysis (slow; for tests and checks).
pub fn evaluate_reference(scenario: &Scenario, design: &Design) -> Evaluation {
    let baselines = scenario
        .baselines
        .iter()
        .zip(&design.topologies)
        .enumerate()
        .map(|(index, (b, t))| {
            let (first, last) = scenario.window(index);
            let st = baseline_structure(scenario, &design.sc, t);
            let history = reference::covariance_history(scenario, &st);
            let n = scenario.n();
            let mut uav_ratio = vec![f64::NEG_INFINITY; n];
            let mut worst_variance = vec![[f64::NEG_INFINITY; 6]; n];
            let requirement = scenario.analysed_requirement(index);
            for blocks in &history[first - 1..last] {
                for (i, p) in blocks.iter().enumerate() {
                    uav_ratio[i] = worst(uav_ratio[i], ratio(p, &requirement, b.criterion));
                    for d in 0..6 {
                        worst_variance[i][d] = worst(worst_variance[i][d], p[(d, d)]);
                    }
                }
            }
            BaselineEvaluation::from_worst(&st, uav_ratio, worst_variance)
        })
        .collect();
    Evaluation::from_baselines(
        design.sc.cost(scenario),
        baselines,
        &scenario.normalized_weights(),
    )
}
