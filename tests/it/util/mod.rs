//! Helpers shared by the integration tests: running the built binary ([`cli`]), the scenarios
//! they start from ([`scenarios`]), random designs and the comparison of their numbers
//! ([`designs`]). A helper two test modules need goes here, in the file of its kind.

pub mod archives;
pub mod cli;
pub mod designs;
pub mod scenarios;

pub use designs::{random_design, rel, rng};
pub use scenarios::{
    SMALL, SmallScenario, paper_design, short_paper, small_scenario, with_noise_scaled,
};

use coopnav::model::Design;
use coopnav::optimize::Annealer;

/// A run's archive: each member's design and objectives, in member order.
pub fn archive_points(a: &Annealer) -> Vec<(Design, [f64; 3])> {
    a.archive()
        .members()
        .iter()
        .map(|m| (m.item.design.clone(), m.objectives))
        .collect()
}
