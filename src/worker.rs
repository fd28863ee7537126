//! The optimizer on its own thread: commands in, archive snapshots out (crossbeam-channel).
//!
//! CONTRACT (types are fixed; the body of `spawn` is being built): the worker never waits for
//! the reader; snapshots are rate-limited to about 20 per second plus one on every state change;
//! an error or panic inside the worker reaches the reader as `RunState::Failed`.

use crate::eval::Evaluation;
use crate::model::{Design, Neighbourhood, Scenario};
use crossbeam_channel::{Receiver, Sender};
use std::sync::Arc;
use std::time::Duration;

/// One archived design with its evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct ArchiveMember {
    pub design: Design,
    pub evaluation: Evaluation,
}

/// What the worker is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// Looking for initial feasible designs and the energy normalisation.
    Starting,
    Running,
    Paused,
    /// The schedule ended (T < min_temperature) or Stop was received.
    Finished,
    /// The requirements cannot be met: the message says how far the richest design is.
    Infeasible(String),
    /// An error or panic in the worker.
    Failed(String),
}

/// A picture of the run, cheap to clone.
#[derive(Debug, Clone)]
pub struct Snapshot {
    /// The scenario the run uses (after any restart with edited requirements and weights).
    pub scenario: Arc<Scenario>,
    /// The archive: feasible, mutually non-dominated designs.
    pub archive: Arc<Vec<ArchiveMember>>,
    pub temperature: f64,
    /// Temperature level reached, of `total_steps`.
    pub step: usize,
    pub total_steps: usize,
    /// Candidates evaluated so far in this run.
    pub evaluated: u64,
    /// Accepted moves / candidates, over the run.
    pub acceptance_rate: f64,
    /// Feasible candidates / candidates, over the run.
    pub feasible_rate: f64,
    /// Archive insertions so far.
    pub insertions: u64,
    pub hypervolume: f64,
    /// The hypervolume reference point (sensor cost, communication, computation).
    pub reference_point: [f64; 3],
    pub evals_per_sec: f64,
    pub elapsed: Duration,
    pub state: RunState,
}

/// Commands to the worker.
// Commands are rare; a boxed scenario would only complicate the callers.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Command {
    Pause,
    Resume,
    /// End the run and the thread.
    Stop,
    /// Restart with an edited scenario (requirements and weights). The worker first sends the
    /// front of every design evaluated so far under the new scenario, then anneals again,
    /// warm-started from that front and from `warm_start`.
    Restart {
        scenario: Scenario,
        warm_start: Vec<Design>,
    },
}

/// How to run.
#[derive(Debug, Clone)]
pub struct WorkerOptions {
    pub seed: u64,
    pub neighbourhood: Neighbourhood,
}

/// The caller's side of a running worker.
#[derive(Debug)]
pub struct WorkerHandle {
    pub snapshots: Receiver<Snapshot>,
    pub commands: Sender<Command>,
    pub thread: Option<std::thread::JoinHandle<()>>,
}
