//! The optimizer on its own thread: commands in, archive snapshots out (crossbeam-channel).
//!
//! CONTRACT (types are fixed; the body of `spawn` is being built): the worker never waits for
//! the reader; snapshots are rate-limited to about 20 per second plus one on every state change;
//! an error or panic inside the worker reaches the reader as `RunState::Failed`.

use crate::eval::Evaluation;
use crate::model::{Design, Neighbourhood, Scenario};
use crate::optimize::annealer::panic_message;
use crate::optimize::store::DEFAULT_STORE_BYTES;
use crate::optimize::{
    AnnealOptions, Annealer, Phase, Solution, Store, check_satisfiable, hypervolume,
    reference_point,
};
use crossbeam_channel::{Receiver, Sender, TryRecvError, TrySendError};
use std::panic::{AssertUnwindSafe, catch_unwind};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// One archived design with its evaluation.
#[derive(Debug, Clone, PartialEq)]
pub struct ArchiveMember {
    pub design: Design,
    pub evaluation: Evaluation,
}

/// What the worker is doing.
#[derive(Debug, Clone, PartialEq)]
pub enum RunState {
    /// Checking the requirements, then drawing the start-up samples (feasible designs for the
    /// energy normalisation).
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
    /// Annealing threads (0: every core); never changes the archive.
    pub threads: usize,
}

/// The caller's side of a running worker.
#[derive(Debug)]
pub struct WorkerHandle {
    pub snapshots: Receiver<Snapshot>,
    pub commands: Sender<Command>,
    pub thread: Option<std::thread::JoinHandle<()>>,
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
    let (snap_tx, snapshots) = crossbeam_channel::bounded(1);
    let (commands, cmd_rx) = crossbeam_channel::unbounded();
    let spare_tx = snap_tx.clone();
    let mut outbox = Outbox {
        tx: snap_tx,
        drain: snapshots.clone(),
        last: idle_snapshot(Arc::new(scenario.clone()), RunState::Starting),
    };
    let fallback = outbox.last.clone();
    let spawned = std::thread::Builder::new()
        .name("coopnav-optimizer".to_string())
        .spawn(move || {
            guarded(&mut outbox, |out| {
                Worker {
                    out,
                    commands: cmd_rx,
                    options,
                }
                .main(scenario);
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
        thread,
    }
}

/// Runs `body`; a panic inside it is sent as a `RunState::Failed` snapshot.
fn guarded(out: &mut Outbox, body: impl FnOnce(&mut Outbox)) {
    let result = catch_unwind(AssertUnwindSafe(|| body(out)));
    if let Err(payload) = result {
        let msg = panic_message(payload);
        out.fail(format!("the optimizer panicked: {msg}"));
    }
}

fn idle_snapshot(scenario: Arc<Scenario>, state: RunState) -> Snapshot {
    Snapshot {
        reference_point: reference_point(&scenario),
        scenario,
        archive: Arc::new(Vec::new()),
        temperature: 0.0,
        step: 0,
        total_steps: 0,
        evaluated: 0,
        acceptance_rate: 0.0,
        feasible_rate: 0.0,
        insertions: 0,
        hypervolume: 0.0,
        evals_per_sec: 0.0,
        elapsed: Duration::ZERO,
        state,
    }
}

/// The sending side: replaces an unread snapshot instead of waiting.
struct Outbox {
    tx: Sender<Snapshot>,
    drain: Receiver<Snapshot>,
    last: Snapshot,
}

impl Outbox {
    fn publish(&mut self, snapshot: Snapshot) {
        self.last = snapshot.clone();
        if let Err(TrySendError::Full(s)) = self.tx.try_send(snapshot) {
            let _ = self.drain.try_recv();
            let _ = self.tx.try_send(s);
        }
    }

    fn fail(&mut self, message: String) {
        let mut s = self.last.clone();
        s.state = RunState::Failed(message);
        self.publish(s);
    }
}

/// The state of a run that is going: `Starting` while it draws its start-up samples.
fn live(a: &Annealer) -> RunState {
    if a.phase() == Phase::Sampling {
        RunState::Starting
    } else {
        RunState::Running
    }
}

/// What a command asks of the run loop.
enum Next {
    Stop,
    Restart(Box<Scenario>, Vec<Design>),
}

/// The thread's state between runs.
struct Worker<'a> {
    out: &'a mut Outbox,
    commands: Receiver<Command>,
    options: WorkerOptions,
}

/// One run's bookkeeping for snapshots.
struct RunView {
    scenario: Arc<Scenario>,
    archive: Arc<Vec<ArchiveMember>>,
    archive_key: (u64, usize),
    hypervolume: f64,
    reference_point: [f64; 3],
    active: Duration,
    resumed: Instant,
}

fn members_of(solutions: &[Solution]) -> Vec<ArchiveMember> {
    solutions
        .iter()
        .map(|s| ArchiveMember {
            design: s.design.clone(),
            evaluation: s.evaluation.clone(),
        })
        .collect()
}

impl RunView {
    fn new(scenario: Arc<Scenario>) -> Self {
        Self {
            reference_point: reference_point(&scenario),
            scenario,
            archive: Arc::new(Vec::new()),
            archive_key: (u64::MAX, usize::MAX),
            hypervolume: 0.0,
            active: Duration::ZERO,
            resumed: Instant::now(),
        }
    }

    fn elapsed(&self, running: bool) -> Duration {
        if running {
            self.active + self.resumed.elapsed()
        } else {
            self.active
        }
    }

    fn snapshot(&mut self, a: &Annealer, state: RunState) -> Snapshot {
        let stats = a.stats();
        let key = (stats.insertions, a.archive().len());
        if key != self.archive_key {
            let items: Vec<Solution> = a
                .archive()
                .members()
                .iter()
                .map(|m| m.item.clone())
                .collect();
            self.archive = Arc::new(members_of(&items));
            self.hypervolume = a.hypervolume();
            self.archive_key = key;
        }
        let elapsed = self.elapsed(matches!(state, RunState::Running | RunState::Starting));
        Snapshot {
            scenario: Arc::clone(&self.scenario),
            archive: Arc::clone(&self.archive),
            temperature: a.temperature(),
            step: a.level(),
            total_steps: a.total_levels(),
            evaluated: stats.evaluations,
            acceptance_rate: stats.acceptance_rate(),
            feasible_rate: stats.feasible_rate(),
            insertions: stats.insertions,
            hypervolume: self.hypervolume,
            reference_point: self.reference_point,
            evals_per_sec: stats.evaluations as f64 / elapsed.as_secs_f64().max(1e-9),
            elapsed,
            state,
        }
    }
}

impl Worker<'_> {
    fn main(mut self, scenario: Scenario) {
        let mut store = Store::new(&scenario, DEFAULT_STORE_BYTES);
        let mut scenario = scenario;
        let mut warm: Vec<Design> = Vec::new();
        loop {
            let next = self.run_once(&scenario, &warm, &mut store);
            match next {
                Next::Stop => return,
                Next::Restart(edited, designs) => {
                    if store.retarget(&edited).is_err() {
                        store = Store::new(&edited, DEFAULT_STORE_BYTES);
                    }
                    let front = store.front();
                    let shared = Arc::new((*edited).clone());
                    let mut first = idle_snapshot(Arc::clone(&shared), RunState::Starting);
                    first.hypervolume = hypervolume(
                        &front
                            .iter()
                            .map(|s| s.evaluation.objectives())
                            .collect::<Vec<_>>(),
                        first.reference_point,
                    );
                    first.archive = Arc::new(members_of(&front));
                    self.out.publish(first);
                    warm = front.into_iter().map(|s| s.design).collect();
                    warm.extend(designs);
                    scenario = *edited;
                }
            }
        }
    }

    /// Waits for a command that starts something new (after a finished or impossible run).
    fn wait_idle(&mut self) -> Next {
        loop {
            match self.commands.recv() {
                Ok(Command::Stop) | Err(_) => return Next::Stop,
                Ok(Command::Restart {
                    scenario,
                    warm_start,
                }) => return Next::Restart(Box::new(scenario), warm_start),
                Ok(Command::Pause | Command::Resume) => {}
            }
        }
    }

    /// One run: start-up, annealing, then waiting for a command.
    fn run_once(&mut self, scenario: &Scenario, warm: &[Design], store: &mut Store) -> Next {
        let shared = Arc::new(scenario.clone());
        if warm.is_empty() {
            self.out
                .publish(idle_snapshot(Arc::clone(&shared), RunState::Starting));
        }
        if let Err(e) = check_satisfiable(scenario) {
            self.out.publish(idle_snapshot(
                Arc::clone(&shared),
                RunState::Infeasible(e.to_string()),
            ));
            return self.wait_idle();
        }
        let taken = std::mem::replace(store, Store::new(scenario, 0));
        let options = AnnealOptions {
            threads: self.options.threads,
            ..AnnealOptions::new(self.options.seed, self.options.neighbourhood)
        };
        let mut annealer = match Annealer::warm_started(scenario, options, warm, taken) {
            Ok(a) => a,
            Err(e) => {
                *store = Store::new(scenario, DEFAULT_STORE_BYTES);
                self.out.publish(idle_snapshot(
                    Arc::clone(&shared),
                    RunState::Infeasible(e.to_string()),
                ));
                return self.wait_idle();
            }
        };
        let mut view = RunView::new(shared);
        let s = view.snapshot(&annealer, live(&annealer));
        self.out.publish(s);
        let mut last = Instant::now();
        let next = loop {
            match self.commands.try_recv() {
                Ok(Command::Pause) => {
                    view.active += view.resumed.elapsed();
                    let s = view.snapshot(&annealer, RunState::Paused);
                    self.out.publish(s);
                    match self.wait_paused() {
                        Some(Next::Stop) => {
                            let s = view.snapshot(&annealer, RunState::Finished);
                            self.out.publish(s);
                            break Next::Stop;
                        }
                        Some(next) => break next,
                        None => {
                            view.resumed = Instant::now();
                            let s = view.snapshot(&annealer, live(&annealer));
                            self.out.publish(s);
                        }
                    }
                }
                Ok(Command::Resume) => {}
                Ok(Command::Stop) | Err(TryRecvError::Disconnected) => {
                    let s = view.snapshot(&annealer, RunState::Finished);
                    self.out.publish(s);
                    break Next::Stop;
                }
                Ok(Command::Restart {
                    scenario,
                    warm_start,
                }) => break Next::Restart(Box::new(scenario), warm_start),
                Err(TryRecvError::Empty) => {}
            }
            let before = annealer.phase();
            let stepped = annealer.step();
            if !matches!(stepped, Ok(true)) {
                view.active += view.resumed.elapsed();
                let state = match stepped {
                    Err(e) => RunState::Failed(e.to_string()),
                    Ok(_) => RunState::Finished,
                };
                let s = view.snapshot(&annealer, state);
                self.out.publish(s);
                // Keep the store while waiting, so a restart can use every design.
                *store = annealer.into_store();
                return self.wait_idle();
            }
            if last.elapsed() >= SNAPSHOT_INTERVAL || annealer.phase() != before {
                last = Instant::now();
                let s = view.snapshot(&annealer, live(&annealer));
                self.out.publish(s);
            }
        };
        *store = annealer.into_store();
        next
    }

    /// Blocks while paused: `None` on Resume, the next step on Stop or Restart.
    fn wait_paused(&mut self) -> Option<Next> {
        loop {
            match self.commands.recv() {
                Ok(Command::Resume) => return None,
                Ok(Command::Pause) => {}
                Ok(Command::Stop) | Err(_) => return Some(Next::Stop),
                Ok(Command::Restart {
                    scenario,
                    warm_start,
                }) => return Some(Next::Restart(Box::new(scenario), warm_start)),
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_panic_becomes_a_failed_snapshot() {
        let (tx, rx) = crossbeam_channel::bounded(1);
        let mut out = Outbox {
            tx,
            drain: rx.clone(),
            last: idle_snapshot(Arc::new(Scenario::paper()), RunState::Starting),
        };
        guarded(&mut out, |_| panic!("boom"));
        match rx.try_recv() {
            Ok(s) => assert_eq!(
                s.state,
                RunState::Failed("the optimizer panicked: boom".to_string())
            ),
            Err(e) => panic!("no snapshot: {e}"),
        }
    }

    #[test]
    fn a_full_channel_keeps_the_latest_snapshot() {
        let (tx, rx) = crossbeam_channel::bounded(1);
        let base = idle_snapshot(Arc::new(Scenario::paper()), RunState::Starting);
        let mut out = Outbox {
            tx,
            drain: rx.clone(),
            last: base.clone(),
        };
        out.publish(base.clone());
        let mut later = base;
        later.state = RunState::Finished;
        out.publish(later);
        assert_eq!(rx.len(), 1);
        assert!(matches!(
            rx.try_recv().map(|s| s.state),
            Ok(RunState::Finished)
        ));
    }
}
