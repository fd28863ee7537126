//! Exact search: the proven Pareto front of a small scenario (2–4 UAVs), with counts that
//! certify it (docs/model.md#exact-search). No I/O.
//!
//! - `space`: the size of the design space and the physical sensor configurations (SCs);
//! - `phase`: one phase of one SC, a branch and bound over the fusion sets of every host
//!   assignment, giving the phase's exact 2-D (communication, computation) front;
//! - `bound`: the relaxation of an SC (weighted sums of its phases' pairs);
//! - `search`: the driver (raised SCs, then the others by cost, in batches; parts);
//! - `counts`: what each rule removed, with the identities they satisfy;
//! - `state`: the state between two batches, from which a search continues (checkpoints).

mod bound;
mod counts;
mod phase;
mod search;
mod space;
mod state;
#[cfg(test)]
mod tests;

pub use counts::{Counts, PhaseCounts};
pub use phase::PROOF_MARGIN;
pub use search::{ExactError, ExactFront, ExactOptions, Session, check, exact_front};
pub use space::{MAX_PHASE_GENOMES, ScCounts, SpaceSize};
pub use state::{ExactState, FrontMember};
