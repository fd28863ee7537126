//! The optimizer on its own thread: commands in, archive snapshots out (crossbeam-channel).
//!
//! The worker never waits for the reader; snapshots are rate-limited to about 20 per second
//! plus one on every state change; an error or panic inside the worker reaches the reader as
//! [`RunState::Failed`].
//!
//! Rooms: this facade holds the types the explorer and tests use and starts the thread;
//! `runs` is the run loop (start-up, stepping, restarts), `commands` the waits between
//! runs and what a command asks for, `snapshots` what a snapshot shows, and `outbox` the
//! sending side of the channel. A new command is a [`Command`] variant, served in
//! `commands.rs` (between runs) and in `runs.rs` (between steps).

mod commands;
mod outbox;
mod runs;
mod snapshots;
#[cfg(test)]
mod tests;

use crate::eval::{CancelFlag, Evaluation};
use crate::model::{Design, Neighbourhood, Scenario};
use crate::sync::panic_message;
use commands::Worker;
use crossbeam_channel::{Receiver, Sender};
use outbox::{Outbox, idle_snapshot};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::time::Duration;

/// One archived design with its evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct ArchiveMember {
    /// The design.
    pub design: Design,
    /// Its evaluation under the run's scenario.
    pub evaluation: Evaluation,
}

/// What the worker is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// Checking the requirements, then drawing the start-up samples (feasible designs for the
    /// energy normalisation).
    Starting,
    /// Annealing (or breeding), the polish included.
    Running,
    /// Waiting for `Resume`, a restart or `Stop`.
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
    /// The annealing temperature.
    pub temperature: f64,
    /// Temperature level reached, of `total_steps`.
    pub step: usize,
    /// Temperature levels of the schedule.
    pub total_steps: usize,
    /// During the topology polish that ends an annealing run: (analyses done, at most).
    pub polish: Option<(u64, u64)>,
    /// Covariance analyses so far in this run.
    pub evaluated: u64,
    /// The analyses the run plans ([`total_candidates`]: the schedule's candidates, whose
    /// first levels the start-up's descents and the polish take the place of), so that
    /// `evaluated / planned` is how far the whole run has come; 0 before a run exists.
    ///
    /// [`total_candidates`]: crate::optimize::Annealer::total_candidates
    pub planned: u64,
    /// Accepted moves / candidates, over the run.
    pub acceptance_rate: f64,
    /// Feasible candidates / candidates, over the run.
    pub feasible_rate: f64,
    /// Archive insertions so far.
    pub insertions: u64,
    /// The archive's hypervolume at [`Snapshot::reference_point`].
    pub hypervolume: f64,
    /// The hypervolume reference point (sensor cost, communication, computation).
    pub reference_point: [f64; 3],
    /// Evaluations per second over the last 2 s of running; 0 while paused, finished or in
    /// the first half second of work.
    pub evals_per_sec: f64,
    /// Running time of the run, pauses left out.
    pub elapsed: Duration,
    /// What the worker is doing.
    pub state: RunState,
    /// The run's effort (its name) and the candidates per level it gives the schedule.
    pub effort: (String, usize),
    /// Once the run has finished: whether its front was still improving.
    pub convergence: Option<crate::optimize::convergence::Verdict>,
}

/// Commands to the worker.
// Commands are rare; a boxed scenario would only complicate the callers.
#[allow(clippy::large_enum_variant)]
#[derive(Debug, Clone)]
pub enum Command {
    /// Pause the run (the step in progress is cancelled and done again on resume).
    Pause,
    /// Continue a paused run, or an opened archive warm from its designs.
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
    /// Restart from nothing with `seed` (and keep that seed for later runs): an empty store,
    /// no warm start, so the run is the one `coopnav run --seed` makes on `scenario`.
    ColdRestart { scenario: Scenario, seed: u64 },
}

/// How to run.
#[derive(Debug, Clone)]
pub struct WorkerOptions {
    /// The random seed (a cold restart replaces it).
    pub seed: u64,
    /// The neighbourhood operator.
    pub neighbourhood: Neighbourhood,
    /// Annealing threads (0: every core); never changes the archive.
    pub threads: usize,
}

/// The caller's side of a running worker.
#[derive(Debug)]
pub struct WorkerHandle {
    /// The latest snapshot, when there is a new one.
    pub snapshots: Receiver<Snapshot>,
    commands: Sender<Command>,
    /// Set by [`WorkerHandle::send`] for a command that interrupts the run, so that the
    /// analyses of the step in progress stop at their next epoch.
    cancel: CancelFlag,
    /// The worker thread (`None` when it could not be started).
    pub thread: Option<std::thread::JoinHandle<()>>,
}

impl WorkerHandle {
    /// Sends `command`. Every command but `Resume` first cancels the step in progress (the run
    /// is left as it was before that step), so that it is answered within about one epoch of
    /// one analysis, not one whole step. `false` when the worker has ended.
    pub fn send(&self, command: Command) -> bool {
        if !matches!(command, Command::Resume) {
            self.cancel.set();
        }
        self.commands.send(command).is_ok()
    }
}

/// Smallest interval between two progress snapshots (state changes are sent at once).
const SNAPSHOT_INTERVAL: Duration = Duration::from_millis(50);

/// Starts the optimizer on its own thread. The first snapshot has state `Starting`; the run
/// then goes `Running` → `Finished` (or `Infeasible`), after which the thread waits for a
/// `Restart` or `Stop`. Dropping the handle's `commands` sender also ends the thread.
///
/// Snapshots go through a channel of capacity 1; when the reader has not taken the previous
/// one, it is replaced by the newer one, so the worker never waits and the reader always finds
/// the latest state. The random stream does not depend on timing or on how snapshots are read.
pub fn spawn(scenario: Scenario, options: WorkerOptions) -> WorkerHandle {
    start(scenario, options, None)
}

/// Starts the worker on an opened archive: the first snapshot is `Paused` and holds `designs`
/// evaluated under `scenario` (their feasible, non-dominated part). `Resume` or `Restart`
/// continues warm from them; `ColdRestart` starts afresh.
pub fn spawn_paused(
    scenario: Scenario,
    options: WorkerOptions,
    designs: Vec<Design>,
) -> WorkerHandle {
    start(scenario, options, Some(designs))
}

fn start(scenario: Scenario, options: WorkerOptions, opened: Option<Vec<Design>>) -> WorkerHandle {
    let (snap_tx, snapshots) = crossbeam_channel::bounded(1);
    let (commands, cmd_rx) = crossbeam_channel::unbounded();
    let spare_tx = snap_tx.clone();
    let mut outbox = Outbox {
        tx: snap_tx,
        drain: snapshots.clone(),
        last: idle_snapshot(Arc::new(scenario.clone()), RunState::Starting),
    };
    let fallback = outbox.last.clone();
    let cancel = CancelFlag::new();
    let worker_cancel = cancel.clone();
    let spawned = std::thread::Builder::new()
        .name("coopnav-optimizer".to_string())
        .spawn(move || {
            guarded(&mut outbox, |out| {
                let worker = Worker {
                    out,
                    commands: cmd_rx,
                    options,
                    cancel: worker_cancel,
                };
                match opened {
                    None => worker.main(scenario),
                    Some(designs) => worker.explore(scenario, designs),
                }
            });
        });
    let thread = match spawned {
        Ok(t) => Some(t),
        Err(e) => {
            let mut out = Outbox {
                tx: spare_tx,
                drain: snapshots.clone(),
                last: fallback,
            };
            out.fail(format!("cannot start the optimizer thread: {e}"));
            None
        }
    };
    WorkerHandle {
        snapshots,
        commands,
        cancel,
        thread,
    }
}

/// Runs `body`; a panic inside it is sent as a `RunState::Failed` snapshot.
fn guarded(out: &mut Outbox, body: impl FnOnce(&mut Outbox)) {
    let result = catch_unwind(AssertUnwindSafe(|| body(out)));
    if let Err(payload) = result {
        let msg = panic_message(payload.as_ref());
        out.fail(format!("the optimizer panicked: {msg}"));
    }
}
