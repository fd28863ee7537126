//! Encoding, neighbourhood, archive, hypervolume and the annealer (docs/spec.md §6). No I/O.
//!
//! - [`encoding`]: the genome and its decoding (with the hardware mask);
//! - [`neighbourhood`]: the paper's operator and coopnav's default `Adaptive` one;
//! - [`archive`]: the Pareto archive (feasible, non-dominated, one per objective vector);
//! - [`hypervolume`](mod@hypervolume): exact 3-objective hypervolume;
//! - [`reference_point`](mod@reference_point): the hypervolume's reference point;
//! - [`annealer`]: the run, by stage and strategy (one chain, several chains, `nsga2`);
//! - [`chain`]: one chain as a value; [`genetic`]: the `nsga2` population;
//! - [`evaluation`]: baselines in parallel (one-chain runs);
//! - [`exact`]: exact search, the proven front of a small scenario;
//! - [`descent`]: cost descents of the sensor configuration (multi-chain start-up);
//! - [`lean_hosts`]: the lean fusion topologies of the richest SC, where lean descents start;
//! - [`non_cooperative`]: the designs where every UAV navigates on its own GNSS alone;
//! - [`polish`]: the topology polish that ends a multi-chain annealing run;
//! - [`runners_up`]: per SC, the best feasible designs met (the polish's next best SCs);
//! - [`checkpoint`]: a run's resumable state as data;
//! - [`effort`]: how many candidates a run's schedule tries;
//! - [`convergence`]: whether a run's front was still growing when it ended;
//! - [`structured`]: the structured start designs of large swarms;
//! - [`store`]: every evaluated design, compactly, to recompute fronts for edited scenarios.

pub mod annealer;
pub mod archive;
pub mod chain;
pub mod checkpoint;
pub mod convergence;
pub mod descent;
pub mod effort;
pub mod encoding;
pub mod evaluation;
pub mod exact;
pub mod genetic;
pub mod hypervolume;
pub mod lean_hosts;
pub mod neighbourhood;
pub mod non_cooperative;
pub mod polish;
pub mod reference_point;
pub mod runners_up;
pub mod store;
pub mod structured;

pub use annealer::{AnnealError, AnnealOptions, Annealer, Phase, Progress, StartError, Stats};
pub use archive::{Archive, Insertion};
pub use chain::Chain;
pub use encoding::Encoding;
pub use hypervolume::hypervolume;
pub use reference_point::reference_point;
pub use store::{Store, StoreError};

use crate::eval::Evaluation;
use crate::model::Design;

/// An evaluated design with the genome it came from.
#[derive(Debug, Clone, PartialEq)]
pub struct Solution {
    /// The genome (for archive members: as proposed, masked genes included).
    pub genome: Vec<u8>,
    /// The decoded design.
    pub design: Design,
    pub evaluation: Evaluation,
}
