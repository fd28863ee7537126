//! Pure functions of (Scenario, Design): measurements and filters, the covariance analysis
//! (local + interaction), the objectives and the architecture class. No I/O.

pub mod dynamics;
pub mod fast;
pub mod reference;
pub mod structure;

pub use fast::Evaluator;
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
    /// The requirement is met (worst_ratio <= 1).
    pub fn feasible(&self) -> bool {
        self.worst_ratio <= 1.0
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
    /// Every baseline's requirement is met.
    pub fn feasible(&self) -> bool {
        self.baselines.iter().all(BaselineEvaluation::feasible)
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

/// The ratio of a covariance block to the requirement (MODEL.md §4).
pub fn ratio(p: &Matrix6<f64>, requirement: &[f64; 6], criterion: Criterion) -> f64 {
    match criterion {
        Criterion::Diagonal => (0..6)
            .map(|d| p[(d, d)] / requirement[d])
            .fold(f64::NEG_INFINITY, f64::max),
        Criterion::Loewner => {
            let mut m = *p;
            for r in 0..6 {
                for c in 0..6 {
                    m[(r, c)] /= (requirement[r] * requirement[c]).sqrt();
                }
            }
            m.symmetric_eigenvalues().max()
        }
    }
}

/// Evaluates a design with the plain reference analysis (slow; for tests and checks).
pub fn evaluate_reference(scenario: &Scenario, design: &Design) -> Evaluation {
    let settle = scenario.dynamics.settle_steps;
    let baselines = scenario
        .baselines
        .iter()
        .zip(&design.topologies)
        .map(|(b, t)| {
            let st = baseline_structure(scenario, &design.sc, t);
            let history = reference::covariance_history(scenario, &st);
            let n = scenario.n();
            let mut uav_ratio = vec![f64::NEG_INFINITY; n];
            let mut worst_variance = vec![[f64::NEG_INFINITY; 6]; n];
            for blocks in &history[settle - 1..] {
                for (i, p) in blocks.iter().enumerate() {
                    uav_ratio[i] = uav_ratio[i].max(ratio(p, &b.requirement, b.criterion));
                    for d in 0..6 {
                        worst_variance[i][d] = worst_variance[i][d].max(p[(d, d)]);
                    }
                }
            }
            BaselineEvaluation {
                architecture: st.architecture,
                communication_cost: st.communication_cost,
                computation_complexity: st.computation_complexity,
                worst_ratio: uav_ratio.iter().copied().fold(f64::NEG_INFINITY, f64::max),
                uav_ratio,
                worst_variance,
            }
        })
        .collect();
    Evaluation::from_baselines(
        design.sc.cost(scenario),
        baselines,
        &scenario.normalized_weights(),
    )
}
