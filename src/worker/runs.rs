//! The run loop of the worker thread: a run from its start-up to its end, the restarts
//! between runs, and the opened archive shown paused before any run.

use super::commands::{Next, Worker};
use super::outbox::idle_snapshot;
use super::snapshots::{RunView, front_of, members_of};
use super::{ArchiveMember, Command, RunState, SNAPSHOT_INTERVAL};
use crate::model::{Design, Scenario, text};
use crate::optimize::effort;
use crate::optimize::store::DEFAULT_STORE_BYTES;
use crate::optimize::{AnnealError, AnnealOptions, Annealer, Phase, Store, hypervolume};
use crossbeam_channel::TryRecvError;
use std::sync::Arc;
use std::time::Instant;

/// The state of a run that is going: `Starting` while it draws its start-up samples.
fn live(a: &Annealer) -> RunState {
    if a.phase() == Phase::Sampling {
        RunState::Starting
    } else {
        RunState::Running
    }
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
            format!("{} {} ({verdict})", text::name(name), text::fixed(*r, 3))
        })
        .collect();
    format!(
        "no design can meet the requirements: the richest design's worst ratio is {}",
        parts.join(", ")
    )
}

impl Worker<'_> {
    /// Runs `scenario` from an empty store, then serves restarts until Stop.
    pub(super) fn main(self, scenario: Scenario) {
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
    pub(super) fn explore(mut self, scenario: Scenario, designs: Vec<Design>) {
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

    /// One run: start-up, annealing, then waiting for a command.
    fn run_once(&mut self, scenario: &Scenario, warm: &[Design], store: &mut Store) -> Next {
        let shared = Arc::new(scenario.clone());
        // The command that led here (a restart) is handled.
        self.cancel.clear();
        if warm.is_empty() {
            self.out
                .publish(idle_snapshot(Arc::clone(&shared), RunState::Starting));
        }
        let mut annealer = match self.start_run(scenario, warm, store, &shared) {
            Ok(a) => a,
            Err(next) => return next,
        };
        let mut view = RunView::new(shared);
        let s = view.snapshot(&annealer, live(&annealer));
        self.out.publish(s);
        let ended = self.anneal(&mut annealer, &mut view);
        // Keep the store, also while waiting, so a restart can use every design.
        *store = annealer.into_store();
        match ended {
            Some(next) => next,
            None => self.wait_idle(),
        }
    }

    /// The annealer of a run, warm-started from `warm` and the designs in `store`; when it
    /// cannot start, the store comes back and the command to serve next.
    fn start_run(
        &mut self,
        scenario: &Scenario,
        warm: &[Design],
        store: &mut Store,
        shared: &Arc<Scenario>,
    ) -> Result<Annealer, Next> {
        let taken = std::mem::replace(store, Store::new(scenario, 0));
        let mut scenario = scenario.clone();
        scenario.optimizer.inner_iterations =
            effort::inner_iterations(scenario.optimizer.effort, &scenario);
        let scenario = &scenario;
        let options = AnnealOptions {
            threads: self.options.threads,
            cancel: Some(self.cancel.clone()),
            ..AnnealOptions::new(self.options.seed, self.options.neighbourhood)
        };
        match Annealer::warm_started(scenario, options, warm, taken) {
            Ok(a) => Ok(a),
            Err(crate::optimize::StartError {
                error: e,
                store: kept,
            }) => {
                // The store comes back, so a later restart still sees every design.
                *store = *kept;
                let state = match e {
                    AnnealError::Cancelled => return Err(self.cancelled_start()),
                    AnnealError::Infeasible { .. } => {
                        RunState::Infeasible(infeasible_message(scenario, &e))
                    }
                    _ => RunState::Failed(e.to_string()),
                };
                self.out.publish(idle_snapshot(Arc::clone(shared), state));
                Err(self.wait_idle())
            }
        }
    }

    /// Steps the annealer, serving the commands between steps, until a command ends the run
    /// (the step it asks for) or the run ends by itself (`None`: finished or failed).
    fn anneal(&mut self, annealer: &mut Annealer, view: &mut RunView) -> Option<Next> {
        let mut last = Instant::now();
        let mut cancelled = false;
        loop {
            // After a cancelled step a command is on its way: wait for it.
            let command = if cancelled {
                self.commands.recv().map_err(|_| TryRecvError::Disconnected)
            } else {
                self.commands.try_recv()
            };
            cancelled = false;
            if let Some(next) = self.serve_command(command, annealer, view) {
                return Some(next);
            }
            let before = annealer.phase();
            let stepped = annealer.step();
            view.observe(annealer);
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
                let s = view.snapshot(annealer, state);
                self.out.publish(s);
                return None;
            }
            if last.elapsed() >= SNAPSHOT_INTERVAL || annealer.phase() != before {
                last = Instant::now();
                let s = view.snapshot(annealer, live(annealer));
                self.out.publish(s);
            }
        }
    }

    /// Serves the command received between two steps: the step it asks for when it ends the
    /// run, `None` to keep stepping (after a pause, once resumed).
    fn serve_command(
        &mut self,
        command: Result<Command, TryRecvError>,
        annealer: &Annealer,
        view: &mut RunView,
    ) -> Option<Next> {
        match command {
            Ok(Command::Pause) => {
                view.active += view.resumed.elapsed();
                let s = view.snapshot(annealer, RunState::Paused);
                self.out.publish(s);
                match self.wait_paused() {
                    Some(Next::Stop) => {
                        let s = view.snapshot(annealer, RunState::Finished);
                        self.out.publish(s);
                        Some(Next::Stop)
                    }
                    Some(next) => Some(next),
                    None => {
                        self.cancel.clear();
                        view.resumed = Instant::now();
                        let s = view.snapshot(annealer, live(annealer));
                        self.out.publish(s);
                        None
                    }
                }
            }
            Ok(Command::Resume) | Err(TryRecvError::Empty) => None,
            Ok(Command::Stop) | Err(TryRecvError::Disconnected) => {
                let s = view.snapshot(annealer, RunState::Finished);
                self.out.publish(s);
                Some(Next::Stop)
            }
            Ok(c @ (Command::Restart { .. } | Command::ColdRestart { .. })) => self.restart(c),
        }
    }
}
