//! The optimizer on its own thread: commands in, archive snapshots out (crossbeam-channel).
//!
//! CONTRACT (types are fixed; the body of `spawn` is being built): the worker never waits for
//! the reader; snapshots are rate-limited to about 20 per second plus one on every state change;
//! an error or panic inside the worker reaches the reader as `RunState::Failed`.

use crate::eval::{CancelFlag, Evaluation, Evaluator};
use crate::model::{Design, Neighbourhood, Scenario};
use crate::optimize::archive::Archive;
use crate::optimize::store::DEFAULT_STORE_BYTES;
use crate::optimize::{
    AnnealError, AnnealOptions, Annealer, Phase, Solution, Store, hypervolume, reference_point,
};
use crate::sync::panic_message;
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
    /// During the topology polish that ends an annealing run: (analyses done, at most).
    pub polish: Option<(u64, u64)>,
    /// Covariance analyses so far in this run.
    pub evaluated: u64,
    /// The analyses the run plans ([`Annealer::total_candidates`]: the schedule's candidates,
    /// whose first levels the start-up's descents and the polish take the place of), so that
    /// `evaluated / planned` is how far the whole run has come; 0 before a run exists.
    pub planned: u64,
    /// Accepted moves / candidates, over the run.
    pub acceptance_rate: f64,
    /// Feasible candidates / candidates, over the run.
    pub feasible_rate: f64,
    /// Archive insertions so far.
    pub insertions: u64,
    pub hypervolume: f64,
    /// The hypervolume reference point (sensor cost, communication, computation).
    pub reference_point: [f64; 3],
    /// Evaluations per second over the last 2 s of running; 0 while paused, finished or in
    /// the first half second of work.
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
    /// Restart from nothing with `seed` (and keep that seed for later runs): an empty store,
    /// no warm start, so the run is the one `coopnav run --seed` makes on `scenario`.
    ColdRestart {
        scenario: Scenario,
        seed: u64,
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
    commands: Sender<Command>,
    /// Set by [`WorkerHandle::send`] for a command that interrupts the run, so that the
    /// analyses of the step in progress stop at their next epoch.
    cancel: CancelFlag,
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

fn idle_snapshot(scenario: Arc<Scenario>, state: RunState) -> Snapshot {
    Snapshot {
        reference_point: reference_point(&scenario),
        scenario,
        archive: Arc::new(Vec::new()),
        temperature: 0.0,
        step: 0,
        total_steps: 0,
        polish: None,
        evaluated: 0,
        planned: 0,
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
    /// The same run again (its start was cancelled by a pause, then resumed).
    Again,
    Restart(Box<Scenario>, Vec<Design>),
    Cold(Box<Scenario>),
}

impl Worker<'_> {
    /// The next step a restart command asks for (the seed of a cold restart is kept).
    fn restart(&mut self, command: Command) -> Option<Next> {
        match command {
            Command::Restart {
                scenario,
                warm_start,
            } => Some(Next::Restart(Box::new(scenario), warm_start)),
            Command::ColdRestart { scenario, seed } => {
                self.options.seed = seed;
                Some(Next::Cold(Box::new(scenario)))
            }
            _ => None,
        }
    }
}

/// The thread's state between runs.
struct Worker<'a> {
    out: &'a mut Outbox,
    commands: Receiver<Command>,
    options: WorkerOptions,
    /// Set by the handle before a command that interrupts the run; cleared here when a run
    /// starts or resumes.
    cancel: CancelFlag,
}

/// How far back the evaluation rate looks.
const RATE_WINDOW: Duration = Duration::from_secs(2);
/// The least stretch of work the rate is computed over (0 until then).
const RATE_MIN_SPAN: Duration = Duration::from_millis(500);

/// Evaluations per second over the last [`RATE_WINDOW`] of running (not paused) time: samples
/// of the evaluation counter, dropped on pause so that start-up and warm-start evaluations and
/// pauses never enter the rate.
#[derive(Debug, Default)]
struct RateWindow {
    samples: std::collections::VecDeque<(Instant, u64)>,
}

impl RateWindow {
    /// Records the counter at `at` (running) or forgets everything (paused, finished); the
    /// rate, 0 until [`RATE_MIN_SPAN`] of work is covered.
    fn sample(&mut self, at: Instant, evaluations: u64, running: bool) -> f64 {
        if !running {
            self.samples.clear();
            return 0.0;
        }
        self.samples.push_back((at, evaluations));
        while self.samples.len() > 2
            && self
                .samples
                .get(1)
                .is_some_and(|&(t, _)| at.duration_since(t) >= RATE_WINDOW)
        {
            self.samples.pop_front();
        }
        match (self.samples.front(), self.samples.back()) {
            (Some(&(t0, e0)), Some(&(t1, e1))) if t1.duration_since(t0) >= RATE_MIN_SPAN => {
                e1.saturating_sub(e0) as f64 / t1.duration_since(t0).as_secs_f64()
            }
            _ => 0.0,
        }
    }
}

/// One run's bookkeeping for snapshots.
struct RunView {
    rate: RateWindow,
    scenario: Arc<Scenario>,
    archive: Arc<Vec<ArchiveMember>>,
    archive_key: (u64, usize),
    hypervolume: f64,
    reference_point: [f64; 3],
    active: Duration,
    resumed: Instant,
}

/// Why a run cannot start: for unmeetable requirements the baselines by name (the richest
/// design's worst ratio in each), otherwise the error itself.
fn infeasible_message(scenario: &Scenario, e: &AnnealError) -> String {
    let AnnealError::Infeasible { worst_ratio } = e else {
        return e.to_string();
    };
    let parts: Vec<String> = worst_ratio
        .iter()
        .enumerate()
        .map(|(b, r)| {
            let name = scenario.baselines.get(b).map_or("?", |x| x.name.as_str());
            let verdict = if *r > 1.0 { "missed" } else { "met" };
            format!("{name} {r:.3} ({verdict})")
        })
        .collect();
    format!(
        "no design can meet the requirements: the richest design's worst ratio is {}",
        parts.join(", ")
    )
}

/// The feasible, mutually non-dominated part of `designs` evaluated under `scenario`, in
/// their order.
fn front_of(scenario: &Scenario, designs: &[Design]) -> Vec<ArchiveMember> {
    let mut evaluator = Evaluator::new(scenario);
    let mut archive: Archive<usize> = Archive::new();
    let evaluated: Vec<Evaluation> = designs.iter().map(|d| evaluator.evaluate(d)).collect();
    for (k, e) in evaluated.iter().enumerate() {
        archive.insert(e.objectives(), e.feasible(), k);
    }
    let mut kept: Vec<usize> = archive.members().iter().map(|m| m.item).collect();
    kept.sort_unstable();
    kept.into_iter()
        .map(|k| ArchiveMember {
            design: designs[k].clone(),
            evaluation: evaluated[k].clone(),
        })
        .collect()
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
            rate: RateWindow::default(),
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
        // The start-up analyses too (its samples and descents are a third of a run at N = 20).
        let going = matches!(state, RunState::Running | RunState::Starting);
        let elapsed = self.elapsed(going);
        let evals_per_sec = self.rate.sample(Instant::now(), stats.evaluations, going);
        Snapshot {
            scenario: Arc::clone(&self.scenario),
            archive: Arc::clone(&self.archive),
            temperature: a.temperature(),
            step: a.level(),
            total_steps: a.total_levels(),
            polish: (a.phase() == Phase::Polishing).then(|| {
                let p = a.progress();
                (p.polish_analyses, p.polish_budget)
            }),
            evaluated: stats.evaluations,
            planned: a.total_candidates(),
            acceptance_rate: stats.acceptance_rate(),
            feasible_rate: stats.feasible_rate(),
            insertions: stats.insertions,
            hypervolume: self.hypervolume,
            reference_point: self.reference_point,
            evals_per_sec,
            elapsed,
            state,
        }
    }
}

impl Worker<'_> {
    fn main(self, scenario: Scenario) {
        let store = Store::new(&scenario, DEFAULT_STORE_BYTES);
        self.serve(scenario, Vec::new(), store);
    }

    /// Runs, then serves restarts until Stop.
    fn serve(mut self, scenario: Scenario, warm: Vec<Design>, store: Store) {
        let (mut scenario, mut warm, mut store) = (scenario, warm, store);
        let mut next = self.run_once(&scenario, &warm, &mut store);
        loop {
            next = match next {
                Next::Stop => return,
                Next::Again => self.run_once(&scenario, &warm, &mut store),
                Next::Cold(fresh) => {
                    store = Store::new(&fresh, DEFAULT_STORE_BYTES);
                    warm = Vec::new();
                    scenario = *fresh;
                    self.run_once(&scenario, &warm, &mut store)
                }
                Next::Restart(edited, designs) => {
                    // The restart command is handled: from here on a new one cancels.
                    self.cancel.clear();
                    if store.retarget(&edited).is_err() {
                        store = Store::new(&edited, DEFAULT_STORE_BYTES);
                    }
                    match store.front_cancellable(&self.cancel) {
                        Some(front) => {
                            self.publish_front(
                                Arc::new((*edited).clone()),
                                members_of(&front),
                                RunState::Starting,
                            );
                            warm = front.into_iter().map(|s| s.design).collect();
                            warm.extend(designs);
                            scenario = *edited;
                            self.run_once(&scenario, &warm, &mut store)
                        }
                        // Stopped while the front was evaluated: a resume does it again.
                        None => match self.cancelled_start() {
                            Next::Again => Next::Restart(edited, designs),
                            other => other,
                        },
                    }
                }
            };
        }
    }

    /// A snapshot in `state` that shows `members` (a front) and their hypervolume.
    fn publish_front(
        &mut self,
        scenario: Arc<Scenario>,
        members: Vec<ArchiveMember>,
        state: RunState,
    ) {
        let mut first = idle_snapshot(scenario, state);
        first.hypervolume = hypervolume(
            &members
                .iter()
                .map(|m| m.evaluation.objectives())
                .collect::<Vec<_>>(),
            first.reference_point,
        );
        first.archive = Arc::new(members);
        self.out.publish(first);
    }

    /// Shows `designs` (an opened archive) evaluated under `scenario`, paused; Resume or a
    /// Restart continues warm from them, ColdRestart starts afresh.
    fn explore(mut self, scenario: Scenario, designs: Vec<Design>) {
        let members = front_of(&scenario, &designs);
        self.publish_front(Arc::new(scenario.clone()), members, RunState::Paused);
        let store = Store::new(&scenario, DEFAULT_STORE_BYTES);
        loop {
            match self.commands.recv() {
                Ok(Command::Stop) | Err(_) => return,
                Ok(Command::Pause) => {}
                Ok(Command::Resume) => return self.serve(scenario, designs, store),
                Ok(c) => match self.restart(c) {
                    Some(Next::Restart(edited, mut warm)) => {
                        warm.extend(designs);
                        return self.serve(*edited, warm, store);
                    }
                    Some(Next::Cold(fresh)) => {
                        let store = Store::new(&fresh, DEFAULT_STORE_BYTES);
                        return self.serve(*fresh, Vec::new(), store);
                    }
                    _ => {}
                },
            }
        }
    }

    /// Waits for a command that starts something new (after a finished or impossible run).
    fn wait_idle(&mut self) -> Next {
        loop {
            match self.commands.recv() {
                Ok(Command::Stop) | Err(_) => return Next::Stop,
                Ok(Command::Pause | Command::Resume) => {}
                Ok(c) => {
                    if let Some(next) = self.restart(c) {
                        return next;
                    }
                }
            }
        }
    }

    /// One run: start-up, annealing, then waiting for a command.
    fn run_once(&mut self, scenario: &Scenario, warm: &[Design], store: &mut Store) -> Next {
        let shared = Arc::new(scenario.clone());
        // The command that led here (a restart) is handled.
        self.cancel.clear();
        if warm.is_empty() {
            self.out
                .publish(idle_snapshot(Arc::clone(&shared), RunState::Starting));
        }
        let taken = std::mem::replace(store, Store::new(scenario, 0));
        let options = AnnealOptions {
            threads: self.options.threads,
            cancel: Some(self.cancel.clone()),
            ..AnnealOptions::new(self.options.seed, self.options.neighbourhood)
        };
        let mut annealer = match Annealer::warm_started(scenario, options, warm, taken) {
            Ok(a) => a,
            Err(crate::optimize::StartError {
                error: e,
                store: kept,
            }) => {
                // The store comes back, so a later restart still sees every design.
                *store = *kept;
                let state = match e {
                    AnnealError::Cancelled => return self.cancelled_start(),
                    AnnealError::Infeasible { .. } => {
                        RunState::Infeasible(infeasible_message(scenario, &e))
                    }
                    _ => RunState::Failed(e.to_string()),
                };
                self.out.publish(idle_snapshot(Arc::clone(&shared), state));
                return self.wait_idle();
            }
        };
        let mut view = RunView::new(shared);
        let s = view.snapshot(&annealer, live(&annealer));
        self.out.publish(s);
        let mut last = Instant::now();
        let mut cancelled = false;
        let next = loop {
            // After a cancelled step a command is on its way: wait for it.
            let command = if cancelled {
                self.commands.recv().map_err(|_| TryRecvError::Disconnected)
            } else {
                self.commands.try_recv()
            };
            cancelled = false;
            match command {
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
                            self.cancel.clear();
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
                Ok(c @ (Command::Restart { .. } | Command::ColdRestart { .. })) => {
                    if let Some(next) = self.restart(c) {
                        break next;
                    }
                }
                Err(TryRecvError::Empty) => {}
            }
            let before = annealer.phase();
            let stepped = annealer.step();
            if matches!(stepped, Err(AnnealError::Cancelled)) {
                cancelled = true;
                continue;
            }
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

    /// A command cancelled the start of a run (the front a restart shows, the check of the
    /// requirements or the warm start): Stop and restarts are served at once; a pause shows
    /// what was shown before as paused, and Resume then starts the same run again.
    fn cancelled_start(&mut self) -> Next {
        let shown = |out: &mut Outbox, state| {
            let mut s = out.last.clone();
            s.state = state;
            s.evals_per_sec = 0.0;
            out.publish(s);
        };
        loop {
            match self.commands.recv() {
                Ok(Command::Stop) | Err(_) => {
                    shown(self.out, RunState::Finished);
                    return Next::Stop;
                }
                Ok(Command::Resume) => return Next::Again,
                Ok(Command::Pause) => {
                    shown(self.out, RunState::Paused);
                    return match self.wait_paused() {
                        // The run's own first snapshot says Starting, sent after it has
                        // cleared the flag: a command sent after that one cancels again.
                        None => Next::Again,
                        Some(Next::Stop) => {
                            shown(self.out, RunState::Finished);
                            Next::Stop
                        }
                        Some(next) => next,
                    };
                }
                Ok(c) => {
                    if let Some(next) = self.restart(c) {
                        return next;
                    }
                }
            }
        }
    }

    /// Blocks while paused: `None` on Resume, the next step on Stop or Restart.
    fn wait_paused(&mut self) -> Option<Next> {
        loop {
            match self.commands.recv() {
                Ok(Command::Resume) => return None,
                Ok(Command::Pause) => {}
                Ok(Command::Stop) | Err(_) => return Some(Next::Stop),
                Ok(c) => {
                    if let Some(next) = self.restart(c) {
                        return Some(next);
                    }
                }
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
    fn the_rate_covers_only_running_time_in_its_window() {
        let t0 = Instant::now();
        let at = |ms: u64| t0 + Duration::from_millis(ms);
        let mut w = RateWindow::default();
        // Warm-start work before the first sample is not counted.
        assert_eq!(w.sample(at(0), 50_000, true), 0.0);
        assert_eq!(w.sample(at(250), 50_250, true), 0.0, "under half a second");
        assert_eq!(w.sample(at(1000), 51_000, true), 1000.0);
        // After 2 s the window slides: 3000 evaluations from 1.0 s to 4.0 s.
        w.sample(at(3000), 53_000, true);
        assert_eq!(w.sample(at(4000), 57_000, true), 6000.0 / 3.0);
        assert_eq!(w.sample(at(4500), 57_000, false), 0.0, "paused");
        assert_eq!(
            w.sample(at(9000), 57_000, true),
            0.0,
            "the pause is forgotten"
        );
        assert_eq!(w.sample(at(10_000), 58_000, true), 1000.0);
    }

    fn opt_2uav() -> Scenario {
        let path =
            std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/opt-2uav.toml");
        Scenario::load(&path).unwrap()
    }

    /// Snapshots until one in a state `done` accepts (within a minute).
    fn until(h: &WorkerHandle, done: impl Fn(&RunState) -> bool) -> Snapshot {
        loop {
            let s = h
                .snapshots
                .recv_timeout(Duration::from_secs(60))
                .expect("a snapshot within a minute");
            if done(&s.state) {
                return s;
            }
        }
    }

    fn objectives(archive: &[ArchiveMember]) -> Vec<[u64; 3]> {
        let mut v: Vec<[u64; 3]> = archive
            .iter()
            .map(|m| m.evaluation.objectives().map(f64::to_bits))
            .collect();
        v.sort_unstable();
        v
    }

    #[test]
    fn a_cold_restart_is_the_headless_run_with_its_seed() {
        let sc = opt_2uav();
        let mut headless =
            Annealer::new(&sc, AnnealOptions::new(5, Neighbourhood::Adaptive)).unwrap();
        while headless.step().unwrap() {}
        let items: Vec<Solution> = headless
            .archive()
            .members()
            .iter()
            .map(|m| m.item.clone())
            .collect();
        let want = objectives(&members_of(&items));
        let options = WorkerOptions {
            seed: 3,
            neighbourhood: Neighbourhood::Adaptive,
            threads: 0,
        };
        let h = spawn(sc.clone(), options);
        until(&h, |s| *s == RunState::Finished);
        // Warm continue twice, then cold with seed 5, twice: the same archive both times.
        for _ in 0..2 {
            assert!(h.send(Command::Restart {
                scenario: sc.clone(),
                warm_start: Vec::new(),
            }));
            // The previous Finished was taken and the idle worker sends nothing: the next
            // Finished is the new run's.
            until(&h, |s| *s == RunState::Finished);
        }
        for _ in 0..2 {
            assert!(h.send(Command::ColdRestart {
                scenario: sc.clone(),
                seed: 5,
            }));
            let s = until(&h, |s| *s == RunState::Finished);
            assert_eq!(objectives(&s.archive), want);
        }
        assert!(h.send(Command::Stop));
        h.thread.unwrap().join().unwrap();
    }

    #[test]
    fn an_opened_archive_waits_paused_then_continues_warm() {
        let sc = opt_2uav();
        let rich = Design::richest(&sc);
        let mut poor = rich.clone();
        poor.sc.gnss = vec![0; sc.n()];
        poor.apply_hardware_mask();
        let options = WorkerOptions {
            seed: 3,
            neighbourhood: Neighbourhood::Adaptive,
            threads: 0,
        };
        let h = spawn_paused(sc.clone(), options, vec![rich.clone(), poor]);
        let first = h.snapshots.recv_timeout(Duration::from_secs(60)).unwrap();
        assert_eq!(first.state, RunState::Paused);
        // Only the feasible design is kept, evaluated under the scenario.
        let mut evaluator = Evaluator::new(&sc);
        let e = evaluator.evaluate(&rich);
        assert!(e.feasible());
        assert!(
            first
                .archive
                .iter()
                .any(|m| m.design == rich && m.evaluation == e)
        );
        assert!(first.archive.iter().all(|m| m.evaluation.feasible()));
        assert!(first.hypervolume > 0.0 || first.archive.len() == 1);
        assert!(h.send(Command::Resume));
        let s = until(&h, |s| *s == RunState::Finished);
        assert!(!s.archive.is_empty());
        assert!(h.send(Command::Stop));
        h.thread.unwrap().join().unwrap();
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
